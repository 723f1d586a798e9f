#pragma once

#include <pcl/cad_tracking/camera/camera_intrinsics.h>
#include <pcl/cad_tracking/initialization/global_pose_search.h>
#include <pcl/cad_tracking/tracker/multi_object_tracker.h>
#include <pcl/cad_tracking/tracker/scene_tracking_loop.h>

#include <cstddef>
#include <memory>
#include <vector>

namespace pcl {
namespace cad_tracking {

/** \brief GlobalPoseSearch as SceneTrackingLoop's per-object start and recovery: one search per object, over that
 * object's model, built the first time the object is searched for (its offline views cost a fraction of a second to
 * render, and an object given a pose may never need them). The searches render with the software renderer, whatever
 * the tracker's backend: they need no display. */
class GlobalPoseSearchObjectRelocalization : public ObjectRelocalizationPolicy
{
public:
  /** \param objects the scene's objects, indexed as the MultiObjectTracker's
   * \throws std::invalid_argument for no objects, invalid intrinsics, or a triggers.backoff_frames below 1 */
  GlobalPoseSearchObjectRelocalization(const std::vector<MultiObjectTracker::Object>& objects,
                                       const CameraIntrinsics& intrinsics, const TrackerOptions& tracker_options,
                                       const ObjectSearchTriggers& triggers = {},
                                       const GlobalPoseSearchOptions& search_options = {});
  ~GlobalPoseSearchObjectRelocalization() override;

  ObjectSearchTriggers triggers() const override;

  /** \throws std::out_of_range for an index beyond the objects; std::invalid_argument, naming the object, where its
   *  model cannot serve a GlobalPoseSearch (GlobalPoseSearch's constructor refused it) */
  ObjectSearchOutcome search(std::size_t object, const DepthFrame& unexplained_depth) override;

  /** \brief The last search()'s full result (attempts, verification figures). */
  const GlobalPoseSearchResult& lastResult() const;

private:
  std::vector<MultiObjectTracker::Object> objects_;
  CameraIntrinsics intrinsics_;
  TrackerOptions tracker_options_;
  ObjectSearchTriggers triggers_;
  GlobalPoseSearchOptions search_options_;
  std::vector<std::unique_ptr<GlobalPoseSearch>> searches_;
  GlobalPoseSearchResult last_result_;
};

} // namespace cad_tracking
} // namespace pcl
