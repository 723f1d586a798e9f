#pragma once

#include <pcl/cad_tracking/depth/depth_frame.h>
#include <pcl/cad_tracking/tracker/depth_tracker.h>

#include <Eigen/Geometry>

#include <functional>
#include <optional>

namespace pcl {
namespace cad_tracking {

/** \brief When TrackingLoop asks a RelocalizationPolicy for a pose. */
struct RelocalizationTriggers
{
  /** Start lost: every frame is relocalized until a pose is found (automatic initialization), and the initial pose
   * given to TrackingLoop::run() is not used. */
  bool initialize = false;
  /** Also relocalize after this many consecutive `uncertain` frames (0: never): a pose left off by a jump or an
   * occluder can track the wrong surface with low coverage for ever without being lost. A pose found there replaces
   * the tracker's only as adoptRelocalizedPose() decides. */
  int after_uncertain_frames = 0;
};

/** \brief How the tracking loop recovers a pose without ground truth: asked on every frame the tracker is lost on (a
 * pose found resets the tracker, which then tracks the frame again from it), and on the frames its triggers() name.
 * initialization/ holds the GlobalPoseSearch one (GlobalPoseSearchRelocalization); CallableRelocalization wraps any
 * function. */
class RelocalizationPolicy
{
public:
  virtual ~RelocalizationPolicy() = default;

  /** \brief When to relocalize besides on loss. */
  virtual RelocalizationTriggers triggers() const = 0;

  /** \brief A pose for the frame, camera_from_model, or std::nullopt when none is found. */
  virtual std::optional<Eigen::Isometry3d> findPose(const DepthFrame& raw_depth) = 0;
};

/** \brief A RelocalizationPolicy that calls a function. */
class CallableRelocalization : public RelocalizationPolicy
{
public:
  using FindPose = std::function<std::optional<Eigen::Isometry3d>(const DepthFrame&)>;

  /** \throws std::invalid_argument for an empty function or a negative after_uncertain_frames */
  CallableRelocalization(FindPose find_pose, const RelocalizationTriggers& triggers = {});

  RelocalizationTriggers triggers() const override
  {
    return triggers_;
  }

  std::optional<Eigen::Isometry3d> findPose(const DepthFrame& raw_depth) override
  {
    return find_pose_(raw_depth);
  }

private:
  FindPose find_pose_;
  RelocalizationTriggers triggers_;
};

/** \brief The rule RelocalizationTriggers::after_uncertain_frames applies to a pose `found` by a relocalization on a
 * frame the tracker tracked as `uncertain`: if `found` lies at least 20 mm or 5 deg from the tracker's pose, the
 * frame is tracked again from it, and kept (true, `report` replaced) only if that is `tracking`; otherwise the tracker
 * is put back on its own pose and `report` is untouched (false). */
bool adoptRelocalizedPose(DepthTracker& tracker, const DepthFrame& raw_depth, const Eigen::Isometry3d& found,
                          TrackingReport& report);

} // namespace cad_tracking
} // namespace pcl
