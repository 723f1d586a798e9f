#include <pcl/cad_tracking/depth/depth_pyramid.h>
#include <pcl/cad_tracking/registration/pixel_ownership.h>
#include <pcl/cad_tracking/renderer/depth_renderer.h>
#include <pcl/cad_tracking/tracker/multi_object_tracker.h>

#include <pcl/cad_tracking/common/object_name.h>

#include "tracking_stages.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>

namespace pcl {
namespace cad_tracking {

namespace {

constexpr const char* kWho = "MultiObjectTracker";

/** How closely two confidently tracked objects must agree on the scene's motion in one frame for a lost object to be
 * moved with it: a frame's tracking noise is well under a millimetre and a tenth of a degree; an object pushed
 * against the others moves by more. */
constexpr double kSceneAgreementM = 0.003;
constexpr double kSceneAgreementRad = 1.0 * 3.14159265358979323846 / 180.0;

} // namespace

struct MultiObjectTracker::Impl
{
  Impl(const std::vector<Object>& scene, const CameraIntrinsics& intrinsics, const TrackerOptions& options)
      : objects(scene)
      , renderer(options.renderer_backend)
      , stages(intrinsics, options, kWho)
  {}

  /** Renders the objects that have a pose, in index order; `rendered_objects` maps a render id to its object. Models
   * are uploaded again only when that set changes (a start, clearPose()), not per frame. */
  void syncRenderedObjects()
  {
    scratch_objects.clear();
    for (std::size_t k = 0; k < objects.size(); ++k)
      if (has_pose[k])
        scratch_objects.push_back(k);
    if (scratch_objects == rendered_objects)
      return;
    rendered_objects = scratch_objects;
    render_poses.resize(rendered_objects.size());
    if (rendered_objects.empty())
      return;
    std::vector<TriangleMesh> meshes;
    meshes.reserve(rendered_objects.size());
    for (const std::size_t k : rendered_objects)
      meshes.push_back(objects[k].model);
    renderer.setModels(meshes);
  }

  std::vector<Object> objects;
  std::vector<Eigen::Isometry3d> camera_from_object;
  std::vector<bool> has_pose;
  DepthRenderer renderer;
  detail::TrackingStages stages;
  std::vector<std::size_t> rendered_objects; // render id -> object index
  std::vector<std::size_t> scratch_objects;
  std::vector<Eigen::Isometry3d> render_poses;
  DepthFrame rendered_depth;
  ObjectIdImage rendered_ids;  // render ids
  ObjectIdImage object_ids;    // the same as object indices, for lastRenderedIds()
  bool object_ids_current = false;
  DepthPyramid raw_pyramid;
  DepthPyramid rendered_pyramid;
  PixelOwnership ownership;
  bool hold_lost_in_scene = true;
  bool scene_prior = true;
  std::vector<std::size_t> order;                // render ids, in the order their objects are aligned
  std::vector<std::size_t> last_confident_inliers; // per object: its inliers when last tracked confidently, else 0

  void holdLostObjectsInTheScene(std::vector<TrackingReport>& reports);
};

MultiObjectTracker::MultiObjectTracker(const std::vector<Object>& objects, const CameraIntrinsics& intrinsics,
                                       const TrackerOptions& options)
{
  if (objects.empty())
    throw std::invalid_argument(std::string(kWho) + ": no objects to track");
  if (objects.size() >= ObjectIdImage::kMaxObjects)
    throw std::invalid_argument(std::string(kWho) + ": " + std::to_string(objects.size()) +
                                " objects, more than an object id image can name");
  for (std::size_t k = 0; k < objects.size(); ++k) {
    const Object& object = objects[k];
    if (!isObjectName(object.name))
      throw std::invalid_argument(std::string(kWho) + ": object " + std::to_string(k) + "'s name \"" + object.name +
                                  "\" must be non-empty and use only A-Z a-z 0-9 _ . - (it names output files)");
    for (std::size_t j = 0; j < k; ++j)
      if (objects[j].name == object.name)
        throw std::invalid_argument(std::string(kWho) + ": two objects are called \"" + object.name + "\"");
    if (object.model.triangles.empty())
      throw std::invalid_argument(std::string(kWho) + ": object \"" + object.name + "\" has an empty model");
  }
  impl_.reset(new Impl(objects, intrinsics, options));
  impl_->camera_from_object.assign(objects.size(), Eigen::Isometry3d::Identity());
  impl_->has_pose.assign(objects.size(), false);
  impl_->last_confident_inliers.assign(objects.size(), 0);
  impl_->renderer.setIntrinsics(intrinsics);
  // Every model checked by the renderer once, here, rather than at the first frame that renders it.
  std::vector<TriangleMesh> meshes;
  for (const Object& object : objects)
    meshes.push_back(object.model);
  impl_->renderer.setModels(meshes);
  impl_->rendered_objects.resize(objects.size());
  for (std::size_t k = 0; k < objects.size(); ++k)
    impl_->rendered_objects[k] = k;
  impl_->render_poses.resize(objects.size());
}

MultiObjectTracker::~MultiObjectTracker() = default;

std::size_t
MultiObjectTracker::numObjects() const
{
  return impl_->objects.size();
}

const std::string&
MultiObjectTracker::name(std::size_t object) const
{
  return impl_->objects.at(object).name;
}

std::size_t
MultiObjectTracker::find(const std::string& name) const
{
  for (std::size_t k = 0; k < impl_->objects.size(); ++k)
    if (impl_->objects[k].name == name)
      return k;
  return impl_->objects.size();
}

void
MultiObjectTracker::reset(std::size_t object, const Eigen::Isometry3d& camera_from_object)
{
  if (object >= impl_->objects.size())
    throw std::out_of_range(std::string(kWho) + "::reset: object " + std::to_string(object) + " of " +
                            std::to_string(impl_->objects.size()));
  if (!camera_from_object.matrix().allFinite())
    throw std::invalid_argument(std::string(kWho) + "::reset: the pose of \"" + impl_->objects[object].name +
                                "\" is not finite");
  impl_->camera_from_object[object] = camera_from_object;
  impl_->has_pose[object] = true;
}

void
MultiObjectTracker::clearPose(std::size_t object)
{
  if (object >= impl_->objects.size())
    throw std::out_of_range(std::string(kWho) + "::clearPose: object " + std::to_string(object) + " of " +
                            std::to_string(impl_->objects.size()));
  impl_->has_pose[object] = false;
  impl_->camera_from_object[object] = Eigen::Isometry3d::Identity();
}

bool
MultiObjectTracker::hasPose(std::size_t object) const
{
  return impl_->has_pose.at(object);
}

const Eigen::Isometry3d&
MultiObjectTracker::pose(std::size_t object) const
{
  return impl_->camera_from_object.at(object);
}

const DepthFrame&
MultiObjectTracker::lastRenderedDepth() const
{
  return impl_->rendered_depth;
}

const ObjectIdImage&
MultiObjectTracker::lastRenderedIds() const
{
  Impl& s = *impl_;
  if (s.object_ids_current)
    return s.object_ids;
  // Object indices: render ids differ from them while some object has no pose; one object's render has no ids.
  const DepthFrame& depth = s.rendered_depth;
  s.object_ids.resize(depth.width, depth.height);
  const bool one_object = s.rendered_objects.size() == 1;
  for (std::size_t i = 0; i < depth.depth_m.size(); ++i) {
    if (!std::isfinite(depth.depth_m[i]))
      s.object_ids.id[i] = ObjectIdImage::kNone;
    else
      s.object_ids.id[i] = static_cast<std::uint16_t>(s.rendered_objects[one_object ? 0 : s.rendered_ids.id[i]]);
  }
  s.object_ids_current = true;
  return s.object_ids;
}

const CameraIntrinsics&
MultiObjectTracker::intrinsics() const
{
  return impl_->stages.intrinsics();
}

const TrackerOptions&
MultiObjectTracker::options() const
{
  return impl_->stages.options();
}

void
MultiObjectTracker::track(const DepthFrame& raw_depth, std::vector<TrackingReport>& reports)
{
  const detail::TrackingClock::time_point start = detail::TrackingClock::now();
  Impl& s = *impl_;
  detail::TrackingStages& stages = s.stages;
  const std::size_t n = s.objects.size();
  reports.resize(n);
  for (std::size_t k = 0; k < n; ++k)
    detail::TrackingStages::startReport(s.camera_from_object[k], reports[k]);
  const auto failAll = [&](const std::string& reason) {
    for (TrackingReport& report : reports) {
      report.failure_reason = reason;
      report.times.total_ms = detail::millisecondsSince(start);
    }
  };
  if (const std::string mismatch = stages.sizeMismatch(raw_depth); !mismatch.empty())
    return failAll(mismatch);
  const detail::ThreadCountScope thread_count_scope(stages.options().num_threads);

  // Shared by every object: the raw frame's preprocessing, and one render of all of them.
  detail::TrackingClock::time_point stage = detail::TrackingClock::now();
  stages.preprocessRawFrame(raw_depth, s.raw_pyramid);
  const double raw_ms = detail::millisecondsSince(stage);
  for (TrackingReport& report : reports)
    report.times.raw_preprocessing_ms = raw_ms;
  if (s.raw_pyramid.level(0).maps.num_valid_points == 0)
    return failAll("the frame has no valid depth");

  s.syncRenderedObjects();
  for (std::size_t k = 0; k < n; ++k)
    if (!s.has_pose[k])
      reports[k].failure_reason = "no pose (not started, or its pose was cleared)";
  if (s.rendered_objects.empty()) {
    s.rendered_depth = DepthFrame(raw_depth.width, raw_depth.height); // all NaN: nothing to render
    s.object_ids_current = false;
    return;
  }
  stage = detail::TrackingClock::now();
  for (std::size_t r = 0; r < s.rendered_objects.size(); ++r)
    s.render_poses[r] = s.camera_from_object[s.rendered_objects[r]];
  // One object rendered: every pixel is its own or nobody's, so ownership would change nothing (bit for bit,
  // test_object_ownership) and cost the id passes; CadModelTracker's stages then, at its speed.
  const bool one_object = s.rendered_objects.size() == 1;
  if (one_object)
    s.renderer.render(s.render_poses[0], s.rendered_depth);
  else
    s.renderer.render(s.render_poses, s.rendered_depth, s.rendered_ids);
  const double render_ms = detail::millisecondsSince(stage);
  stage = detail::TrackingClock::now();
  if (one_object)
    s.rendered_pyramid.build(s.rendered_depth, stages.intrinsics(), stages.renderedPyramidOptions());
  else
    s.rendered_pyramid.build(s.rendered_depth, stages.intrinsics(), &s.rendered_ids, stages.renderedPyramidOptions());
  const double rendered_ms = detail::millisecondsSince(stage);
  s.object_ids_current = false; // lastRenderedIds() makes them when asked

  s.ownership.target_ids_per_level.resize(static_cast<std::size_t>(s.rendered_pyramid.numLevels()));
  for (int l = 0; l < s.rendered_pyramid.numLevels(); ++l)
    s.ownership.target_ids_per_level[static_cast<std::size_t>(l)] = s.rendered_pyramid.level(l).object_id.id.data();

  // The object that was tracked confidently with the most inliers on the last frame goes first; once one object is
  // tracked confidently on this frame, the scene's motion it measured is every later object's starting guess (a
  // static scene seen by a moving camera, the common case), so that a direction an object's own pixels do not
  // constrain is held at the scene's motion rather than at no motion in the camera.
  s.order.clear();
  std::size_t first = 0;
  for (std::size_t r = 1; r < s.rendered_objects.size(); ++r)
    if (s.last_confident_inliers[s.rendered_objects[r]] > s.last_confident_inliers[s.rendered_objects[first]])
      first = r;
  s.order.push_back(first);
  for (std::size_t r = 0; r < s.rendered_objects.size(); ++r)
    if (r != first)
      s.order.push_back(r);
  bool have_scene_motion = false;
  Eigen::Isometry3d previous_from_current_scene = Eigen::Isometry3d::Identity();
  for (const std::size_t r : s.order) {
    const std::size_t k = s.rendered_objects[r];
    TrackingReport& report = reports[k];
    s.last_confident_inliers[k] = 0;
    report.times.render_ms = render_ms;
    report.times.rendered_preprocessing_ms = rendered_ms;
    const detail::TrackingClock::time_point object_start = detail::TrackingClock::now();
    const auto fail = [&](const std::string& reason) {
      report.failure_reason = reason;
      report.times.pose_update_ms = detail::millisecondsSince(object_start);
      report.times.total_ms = detail::millisecondsSince(start);
    };
    s.ownership.object_id = static_cast<std::uint16_t>(r);
    const Eigen::Isometry3d previous_camera_from_current =
        one_object ? stages.align(s.raw_pyramid, s.rendered_pyramid, report)
                   : stages.align(s.raw_pyramid, s.rendered_pyramid, s.ownership, report,
                                  s.scene_prior && have_scene_motion ? previous_from_current_scene
                                                                     : Eigen::Isometry3d::Identity());
    if (!report.icp.valid) {
      fail(report.icp.failure_reason);
      continue;
    }
    const double model_inlier_ratio = detail::TrackingStages::finestTargetInlierRatio(report.icp);
    report.model_inlier_ratio = model_inlier_ratio;
    if (model_inlier_ratio < stages.options().min_model_inlier_ratio) {
      fail(stages.lowInlierRatioMessage(model_inlier_ratio, "the object's visible surface"));
      continue;
    }
    if (stages.options().max_free_space_violation_ratio < 1.0 && report.icp.last_constraints.held_directions == 0) {
      report.free_space_violation_ratio =
          one_object ? detail::TrackingStages::freeSpaceViolationRatio(
                           s.raw_pyramid, s.rendered_pyramid, previous_camera_from_current,
                           stages.options().free_space_check_level, stages.options().free_space_tolerance_m)
                     : detail::TrackingStages::freeSpaceViolationRatio(
                           s.raw_pyramid, s.rendered_pyramid, previous_camera_from_current,
                           stages.options().free_space_check_level, stages.options().free_space_tolerance_m,
                           static_cast<std::uint16_t>(r));
      if (report.free_space_violation_ratio > stages.options().max_free_space_violation_ratio) {
        fail("converged, but " + std::to_string(static_cast<int>(100.0 * report.free_space_violation_ratio)) +
             " % of the raw points on the object lie behind its surface (maximum " +
             std::to_string(static_cast<int>(100.0 * stages.options().max_free_space_violation_ratio)) +
             " %): a wrong pose");
        continue;
      }
    }
    s.camera_from_object[k] =
        detail::TrackingStages::composeIncrement(previous_camera_from_current, s.camera_from_object[k]);
    report.camera_from_model = s.camera_from_object[k];
    report.tracked = true;
    report.state = model_inlier_ratio >= stages.options().min_confident_inlier_ratio &&
                           report.icp.last_constraints.held_directions == 0
                       ? TrackingState::tracking
                       : TrackingState::uncertain;
    if (report.state == TrackingState::tracking && !report.icp.levels.empty()) {
      s.last_confident_inliers[k] = report.icp.levels.back().inliers;
      if (!have_scene_motion) {
        have_scene_motion = true;
        previous_from_current_scene = previous_camera_from_current;
      }
    }
    report.times.pose_update_ms = detail::millisecondsSince(object_start);
    report.times.total_ms = detail::millisecondsSince(start);
  }
  if (!one_object && s.hold_lost_in_scene)
    s.holdLostObjectsInTheScene(reports);
}

void
MultiObjectTracker::Impl::holdLostObjectsInTheScene(std::vector<TrackingReport>& reports)
{
  // How the scene moved in the camera frame this frame, as the confidently tracked objects measured it: for an
  // object static in the scene, new camera_from_object * old camera_from_object^-1. The one with the most inliers
  // gives it, if every other confident one agrees (else objects moved against each other, and nothing is assumed).
  std::size_t best = rendered_objects.size();
  std::size_t best_inliers = 0;
  for (std::size_t r = 0; r < rendered_objects.size(); ++r) {
    const TrackingReport& report = reports[rendered_objects[r]];
    if (report.state != TrackingState::tracking || report.icp.levels.empty())
      continue;
    if (report.icp.levels.back().inliers > best_inliers) {
      best_inliers = report.icp.levels.back().inliers;
      best = r;
    }
  }
  if (best == rendered_objects.size())
    return;
  const auto sceneMotion = [&](std::size_t r) {
    return camera_from_object[rendered_objects[r]] * render_poses[r].inverse();
  };
  const Eigen::Isometry3d scene_motion = sceneMotion(best);
  for (std::size_t r = 0; r < rendered_objects.size(); ++r) {
    if (r == best || reports[rendered_objects[r]].state != TrackingState::tracking)
      continue;
    // Compared where the object is: the two motions moved its centre by the same amount, to a few millimetres.
    const Eigen::Vector3d centre = camera_from_object[rendered_objects[r]].translation();
    const Eigen::Isometry3d other = sceneMotion(r);
    const Eigen::Vector3d at_centre = scene_motion * (other.inverse() * centre);
    const double angle_rad = Eigen::AngleAxisd(scene_motion.linear() * other.linear().transpose()).angle();
    if ((at_centre - centre).norm() > kSceneAgreementM || angle_rad > kSceneAgreementRad)
      return;
  }
  for (std::size_t r = 0; r < rendered_objects.size(); ++r) {
    const std::size_t k = rendered_objects[r];
    if (reports[k].tracked)
      continue;
    camera_from_object[k] = scene_motion * render_poses[r];
    reports[k].camera_from_model = camera_from_object[k];
  }
}

void
MultiObjectTracker::setHoldLostObjectsInTheScene(bool hold)
{
  impl_->hold_lost_in_scene = hold;
}

void
MultiObjectTracker::setSceneMotionPrior(bool use)
{
  impl_->scene_prior = use;
}

} // namespace cad_tracking
} // namespace pcl
