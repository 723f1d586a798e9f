#pragma once

#include <pcl/cad_tracking/depth/depth_frame.h>
#include <pcl/cad_tracking/depth/frame_source.h>
#include <pcl/cad_tracking/depth/object_id_image.h>
#include <pcl/cad_tracking/tracker/depth_tracker.h>
#include <pcl/cad_tracking/tracker/multi_object_tracker.h>
#include <pcl/cad_tracking/tracker/tracking_loop.h>

#include <Eigen/Geometry>

#include <cstddef>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace pcl {
namespace cad_tracking {

/** \brief When SceneTrackingLoop searches for one object of the scene. */
struct ObjectSearchTriggers
{
  /** Search for an object that has no pose (never given one, or cleared): the automatic start of each object. */
  bool start_without_pose = true;
  /** Also search for an object lost on a frame. Off by default: an object held in the scene
   * (MultiObjectTracker::setHoldLostObjectsInTheScene()) comes back by itself when it reappears, and a search finds
   * look-alikes (docs/ACCURACY.md: on objects3 the 8 cm cube was found on the crossing box). */
  bool relocalize_lost = false;
  /** Frames between two searches for an object the last search did not find (at least 1): a search costs up to its
   * time budget, and an object out of view would otherwise cost one every frame. At 30 Hz, 5 is a sixth of a
   * second. */
  int backoff_frames = 5;
};

/** \brief What one search for an object gave. */
struct ObjectSearchOutcome
{
  /** camera_from_object where the search found the object, else std::nullopt. */
  std::optional<Eigen::Isometry3d> camera_from_object;
  double time_ms = 0.0;       ///< the search's own time
  std::string failure_reason; ///< why nothing was found, when nothing was
};

/** \brief How SceneTrackingLoop starts and recovers one object of a scene without ground truth: asked, on the frames
 * its triggers() name, for the object's pose in the frame with every pixel of the other objects tracked on it
 * masked out (what no tracked object explains). initialization/ holds the GlobalPoseSearch one
 * (GlobalPoseSearchObjectRelocalization); CallableObjectRelocalization wraps any function. */
class ObjectRelocalizationPolicy
{
public:
  virtual ~ObjectRelocalizationPolicy() = default;

  virtual ObjectSearchTriggers triggers() const = 0;

  /** \brief Searches for object `object` (MultiObjectTracker's index) in `unexplained_depth`. A pose found is put on
   * probation (MultiObjectTracker::resetUnconfirmed()) and tracked from the next frame on.
   * \throws std::invalid_argument where the object's model cannot be searched for at all (the loop's run() then
   *         ends with it) */
  virtual ObjectSearchOutcome search(std::size_t object, const DepthFrame& unexplained_depth) = 0;
};

/** \brief An ObjectRelocalizationPolicy that calls a function. */
class CallableObjectRelocalization : public ObjectRelocalizationPolicy
{
public:
  using Search = std::function<ObjectSearchOutcome(std::size_t, const DepthFrame&)>;

  /** \throws std::invalid_argument for an empty function or a backoff below 1 frame */
  explicit CallableObjectRelocalization(Search search, const ObjectSearchTriggers& triggers = {});

  ObjectSearchTriggers triggers() const override
  {
    return triggers_;
  }

  ObjectSearchOutcome search(std::size_t object, const DepthFrame& unexplained_depth) override
  {
    return search_(object, unexplained_depth);
  }

private:
  Search search_;
  ObjectSearchTriggers triggers_;
};

/** \brief What SceneTrackingLoop did for one object on one frame besides tracking it. */
struct ObjectSearchRecord
{
  bool searched = false; ///< the policy was asked on this frame
  bool found = false;    ///< and found a pose, put on probation from the next frame on
  ObjectSearchOutcome outcome;
};

/** \brief What SceneTrackingLoop hands its observers for one frame. Everything refers to the loop's own buffers and
 * is valid during onFrame() only. */
struct SceneLoopFrame
{
  /** The frame as the source gave it (read once per frame); depth empty and read_error set when it was unreadable. */
  const SequenceFrame* frame = nullptr;
  /** The tracker, after this frame's tracking and searches: its poses (MultiObjectTracker::pose(), hasPose()), its
   * support plane and its joint render of the frame (at the poses the frame started from). */
  const MultiObjectTracker* tracker = nullptr;
  /** Each object's report of this frame (indexed as the tracker's objects): for an unreadable frame, lost with the
   * read error as the reason. A search that found an object leaves its report as tracking gave it (lost, or no
   * pose): the pose found is tracked from the next frame. */
  const std::vector<TrackingReport>* reports = nullptr;
  /** Per object: whether it was searched for on this frame, and what the search gave. */
  const std::vector<ObjectSearchRecord>* searches = nullptr;
  /** The tracker's track() on this frame, milliseconds; NaN for an unreadable frame. */
  double track_ms = 0.0;
  /** The objects rendered jointly at the poses this frame ended with (the tracker's own render is at those it
   * started from), once for all observers, with ids MultiObjectTracker's indices (no support plane): null unless
   * SceneTrackingLoop::setRenderFinalPoses() asked for it, and for an unreadable frame. */
  const DepthFrame* final_depth = nullptr;
  const ObjectIdImage* final_ids = nullptr;

  /** \brief The number of objects. */
  std::size_t numObjects() const
  {
    return reports != nullptr ? reports->size() : 0;
  }
};

/** \brief What an observer may ask of SceneTrackingLoop after a frame. */
struct SceneLoopRequests
{
  /** Reset these objects to these poses before the next frame (e.g. an evaluation's reset to the ground truth);
   * several requests for one object: the last one is taken. */
  std::vector<std::pair<std::size_t, Eigen::Isometry3d>> resets;
};

/** \brief Why SceneTrackingLoop::run() ended, and what it did. */
struct SceneLoopResult
{
  int num_frames = 0; ///< frames read from the source and handed to the observers
  LoopEnd end = LoopEnd::source_ended;
  std::string end_reason; ///< FrameSource::endReason() when end is source_ended, else empty
};

/** \brief Something that watches a run of SceneTrackingLoop: an evaluation, an overlay writer, a viewer, a progress
 * display. Called in the order added; an exception thrown by one ends the run and leaves run(). */
class SceneTrackingObserver
{
public:
  virtual ~SceneTrackingObserver() = default;

  /** \brief Before the first frame. */
  virtual void onStart(const FrameSource& source, const MultiObjectTracker& tracker)
  {
    (void)source;
    (void)tracker;
  }

  /** \brief After each frame was tracked and the objects it wanted searched for. */
  virtual void onFrame(const SceneLoopFrame& frame, SceneLoopRequests& requests) = 0;

  /** \brief After the last frame. */
  virtual void onEnd(const SceneLoopResult& result)
  {
    (void)result;
  }
};

/** \brief The tracking loop of a scene of objects: source -> MultiObjectTracker -> per-object search -> observers,
 * frame after frame; TrackingLoop's shape for several objects.
 *
 * Per frame: read it once; track every object in it (one render, one raw preprocessing, MultiObjectTracker); an
 * unreadable frame is a lost frame for every object, each keeping its pose, and the run goes on. Then, where the
 * policy's triggers say (an object without a pose, or lost on this frame), search for the object on the pixels that
 * no object tracked on this frame explains: the other objects' own pixels (MultiObjectTracker::lastRenderedIds())
 * are taken out unless they were lost on it; the support plane's pixels stay (within a few centimetres of the table
 * are the lowest parts of the objects searched for: taking them out kept the castle of objects3 from ever being
 * found, docs/ACCURACY.md). A pose found is put on probation (MultiObjectTracker::resetUnconfirmed(): searches find
 * look-alikes) and tracked from the next frame on; the others' frame is not tracked again for it. An object not
 * found is searched for again after ObjectSearchTriggers::backoff_frames, one found and lost later at once. Then,
 * when asked, the objects are rendered at their final poses once for all observers; each observer gets the frame;
 * resets they ask for are applied.
 *
 * The loop knows nothing of ground truth, metrics or windows: those are observers. Not thread-safe; the source,
 * tracker, policy and observers must outlive run(). */
class SceneTrackingLoop
{
public:
  SceneTrackingLoop(FrameSource& source, MultiObjectTracker& tracker);
  ~SceneTrackingLoop();
  SceneTrackingLoop(const SceneTrackingLoop&) = delete;
  SceneTrackingLoop& operator=(const SceneTrackingLoop&) = delete;

  /** \brief The per-object start and recovery, or nullptr (the default) for none: an object without a pose then
   * stays lost, and a lost one lost until its own pixels track it again. */
  void setRelocalization(ObjectRelocalizationPolicy* policy);

  /** \brief Render the objects at the poses each frame ended with for the observers (SceneLoopFrame::final_depth),
   * with a software renderer of the loop's own: what overlays and a viewer draw. Off by default (it costs a render
   * per frame). An observer may turn it off during the run (a viewer closed), from the next frame on. */
  void setRenderFinalPoses(bool render);

  /** \brief Processes at most `max_frames` frames; negative (the default): until the source ends. */
  void setMaxFrames(int max_frames);

  /** \brief Adds an observer (not owned), called after those added before it. */
  void addObserver(SceneTrackingObserver& observer);

  /** \brief Runs from the tracker's poses as they are (set them with MultiObjectTracker::reset() or leave them to
   * the policy) to the end of the source or max frames.
   * \throws std::invalid_argument for a source of another image size than the tracker's intrinsics, or a policy
   *         whose backoff_frames is below 1
   * \throws whatever the source, the tracker, the policy or an observer throws */
  SceneLoopResult run();

private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

} // namespace cad_tracking
} // namespace pcl
