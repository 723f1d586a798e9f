#include <pcl/cad_tracking/initialization/object_relocalization.h>

#include <stdexcept>
#include <string>

namespace pcl {
namespace cad_tracking {

GlobalPoseSearchObjectRelocalization::GlobalPoseSearchObjectRelocalization(
    const std::vector<MultiObjectTracker::Object>& objects, const CameraIntrinsics& intrinsics,
    const TrackerOptions& tracker_options, const ObjectSearchTriggers& triggers,
    const GlobalPoseSearchOptions& search_options)
    : objects_(objects)
    , intrinsics_(intrinsics)
    , tracker_options_(tracker_options)
    , triggers_(triggers)
    , search_options_(search_options)
    , searches_(objects.size())
{
  if (objects_.empty())
    throw std::invalid_argument("GlobalPoseSearchObjectRelocalization: no objects");
  if (triggers_.backoff_frames < 1)
    throw std::invalid_argument("GlobalPoseSearchObjectRelocalization: backoff_frames must be at least 1");
  intrinsics_.validate();
  tracker_options_.renderer_backend = DepthRendererBackend::SOFTWARE;
}

GlobalPoseSearchObjectRelocalization::~GlobalPoseSearchObjectRelocalization() = default;

ObjectSearchTriggers
GlobalPoseSearchObjectRelocalization::triggers() const
{
  return triggers_;
}

ObjectSearchOutcome
GlobalPoseSearchObjectRelocalization::search(std::size_t object, const DepthFrame& unexplained_depth)
{
  if (object >= objects_.size())
    throw std::out_of_range("GlobalPoseSearchObjectRelocalization: object " + std::to_string(object) + " of " +
                            std::to_string(objects_.size()));
  if (!searches_[object]) {
    try {
      searches_[object] =
          std::make_unique<GlobalPoseSearch>(objects_[object].model, intrinsics_, tracker_options_, search_options_);
    } catch (const std::invalid_argument& error) {
      throw std::invalid_argument("object " + objects_[object].name +
                                  ": this model cannot serve the global pose search: " + error.what());
    }
  }
  last_result_ = searches_[object]->search(unexplained_depth);
  ObjectSearchOutcome outcome;
  if (last_result_.found)
    outcome.camera_from_object = last_result_.camera_from_model;
  outcome.time_ms = last_result_.time_ms;
  outcome.failure_reason = last_result_.failure_reason;
  return outcome;
}

const GlobalPoseSearchResult&
GlobalPoseSearchObjectRelocalization::lastResult() const
{
  return last_result_;
}

} // namespace cad_tracking
} // namespace pcl
