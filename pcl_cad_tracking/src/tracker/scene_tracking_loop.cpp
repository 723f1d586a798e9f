#include <pcl/cad_tracking/renderer/depth_renderer.h>
#include <pcl/cad_tracking/tracker/scene_tracking_loop.h>

#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

namespace pcl {
namespace cad_tracking {

CallableObjectRelocalization::CallableObjectRelocalization(Search search, const ObjectSearchTriggers& triggers)
    : search_(std::move(search))
    , triggers_(triggers)
{
  if (!search_)
    throw std::invalid_argument("CallableObjectRelocalization: the function is empty");
  if (triggers_.backoff_frames < 1)
    throw std::invalid_argument("CallableObjectRelocalization: backoff_frames must be at least 1");
}

struct SceneTrackingLoop::Impl
{
  Impl(FrameSource& frame_source, MultiObjectTracker& scene_tracker)
      : source(frame_source)
      , tracker(scene_tracker)
  {}

  /** Renders every object at the pose this frame ended with; one without a pose is placed behind the camera, where
   * it owns no pixel (the renderer draws a fixed set of models). */
  void renderFinalPoses()
  {
    if (!final_renderer) {
      final_renderer = std::make_unique<DepthRenderer>(DepthRendererBackend::SOFTWARE);
      final_renderer->setIntrinsics(tracker.intrinsics());
      std::vector<TriangleMesh> meshes;
      for (std::size_t k = 0; k < tracker.numObjects(); ++k)
        meshes.push_back(tracker.object(k).model);
      final_renderer->setModels(meshes);
      placed.resize(tracker.numObjects());
    }
    for (std::size_t k = 0; k < tracker.numObjects(); ++k)
      placed[k] = tracker.hasPose(k) ? tracker.pose(k) : Eigen::Isometry3d(Eigen::Translation3d(0.0, 0.0, -1e3));
    final_renderer->render(placed, final_depth, final_ids);
  }

  /** The frame with every pixel taken out that an object other than `object`, tracked on this frame, owns. */
  void maskExplainedPixels(const DepthFrame& raw_depth, std::size_t object, const std::vector<TrackingReport>& reports)
  {
    unexplained = raw_depth;
    const std::vector<std::uint16_t>& ids = tracker.lastRenderedIds().id;
    const std::size_t plane_id = tracker.supportPlaneId();
    for (std::size_t i = 0; i < ids.size() && i < unexplained.depth_m.size(); ++i) {
      const std::uint16_t owner = ids[i];
      if (owner != ObjectIdImage::kNone && owner != object && owner != plane_id && owner < reports.size() &&
          reports[owner].state != TrackingState::lost)
        unexplained.depth_m[i] = std::numeric_limits<float>::quiet_NaN();
    }
  }

  FrameSource& source;
  MultiObjectTracker& tracker;
  ObjectRelocalizationPolicy* relocalization = nullptr;
  bool render_final_poses = false;
  int max_frames = -1;
  std::vector<SceneTrackingObserver*> observers;

  std::unique_ptr<DepthRenderer> final_renderer;
  std::vector<Eigen::Isometry3d> placed;
  DepthFrame final_depth;
  ObjectIdImage final_ids;
  DepthFrame unexplained;
};

SceneTrackingLoop::SceneTrackingLoop(FrameSource& source, MultiObjectTracker& tracker)
    : impl_(new Impl(source, tracker))
{}

SceneTrackingLoop::~SceneTrackingLoop() = default;

void
SceneTrackingLoop::setRelocalization(ObjectRelocalizationPolicy* policy)
{
  impl_->relocalization = policy;
}

void
SceneTrackingLoop::setRenderFinalPoses(bool render)
{
  impl_->render_final_poses = render;
}

void
SceneTrackingLoop::setMaxFrames(int max_frames)
{
  impl_->max_frames = max_frames;
}

void
SceneTrackingLoop::addObserver(SceneTrackingObserver& observer)
{
  impl_->observers.push_back(&observer);
}

SceneLoopResult
SceneTrackingLoop::run()
{
  Impl& d = *impl_;
  const CameraIntrinsics source_intrinsics = d.source.intrinsics();
  const CameraIntrinsics& intrinsics = d.tracker.intrinsics();
  if (source_intrinsics.width != intrinsics.width || source_intrinsics.height != intrinsics.height)
    throw std::invalid_argument("SceneTrackingLoop: the tracker's intrinsics are " + std::to_string(intrinsics.width) +
                                " x " + std::to_string(intrinsics.height) + ", source " + d.source.name() + "'s " +
                                std::to_string(source_intrinsics.width) + " x " +
                                std::to_string(source_intrinsics.height));
  const ObjectSearchTriggers triggers =
      d.relocalization != nullptr ? d.relocalization->triggers() : ObjectSearchTriggers();
  if (triggers.backoff_frames < 1)
    throw std::invalid_argument("SceneTrackingLoop: the relocalization's backoff_frames must be at least 1");

  for (SceneTrackingObserver* observer : d.observers)
    observer->onStart(d.source, d.tracker);

  const std::size_t num_objects = d.tracker.numObjects();
  SceneLoopResult result;
  SequenceFrame frame;
  std::vector<TrackingReport> reports(num_objects); // reused: their buffers keep their capacity
  std::vector<ObjectSearchRecord> searches(num_objects);
  // Per object: frames since its last search that found nothing; it starts as if the backoff had passed.
  std::vector<int> frames_since_search(num_objects, triggers.backoff_frames);
  while (d.max_frames < 0 || result.num_frames < d.max_frames) {
    if (!d.source.next(frame)) {
      result.end = LoopEnd::source_ended;
      result.end_reason = d.source.endReason();
      break;
    }
    SceneLoopFrame loop_frame;
    loop_frame.frame = &frame;
    loop_frame.tracker = &d.tracker;
    loop_frame.reports = &reports;
    loop_frame.searches = &searches;
    loop_frame.track_ms = std::nan("");
    for (ObjectSearchRecord& record : searches)
      record = ObjectSearchRecord();
    if (!frame.readable()) {
      // Every object keeps its pose over a frame that could not be read, and is lost on it.
      for (TrackingReport& report : reports) {
        report = TrackingReport();
        report.failure_reason = "frame not readable: " + frame.read_error;
      }
    } else {
      const auto start = std::chrono::steady_clock::now();
      d.tracker.track(frame.depth, reports);
      loop_frame.track_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
      for (std::size_t k = 0; k < num_objects && d.relocalization != nullptr; ++k) {
        ++frames_since_search[k];
        const bool wanted = d.tracker.hasPose(k) ? triggers.relocalize_lost && reports[k].state == TrackingState::lost
                                                 : triggers.start_without_pose;
        if (!wanted || frames_since_search[k] < triggers.backoff_frames)
          continue;
        d.maskExplainedPixels(frame.depth, k, reports);
        ObjectSearchRecord& record = searches[k];
        record.searched = true;
        record.outcome = d.relocalization->search(k, d.unexplained);
        frames_since_search[k] = 0;
        if (record.outcome.camera_from_object && record.outcome.camera_from_object->matrix().allFinite()) {
          d.tracker.resetUnconfirmed(k, *record.outcome.camera_from_object);
          record.found = true;
          frames_since_search[k] = triggers.backoff_frames; // found: a later loss is searched for at once
        }
      }
      if (d.render_final_poses) {
        d.renderFinalPoses();
        loop_frame.final_depth = &d.final_depth;
        loop_frame.final_ids = &d.final_ids;
      }
    }
    SceneLoopRequests requests;
    for (SceneTrackingObserver* observer : d.observers)
      observer->onFrame(loop_frame, requests);
    for (const auto& [object, camera_from_object] : requests.resets)
      d.tracker.reset(object, camera_from_object);
    ++result.num_frames;
  }
  if (d.max_frames >= 0 && result.num_frames >= d.max_frames)
    result.end = LoopEnd::max_frames;
  for (SceneTrackingObserver* observer : d.observers)
    observer->onEnd(result);
  return result;
}

} // namespace cad_tracking
} // namespace pcl
