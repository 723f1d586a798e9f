#include <pcl/cad_tracking/depth/depth_pyramid.h>
#include <pcl/cad_tracking/model/mesh_primitives.h>
#include <pcl/cad_tracking/registration/pixel_ownership.h>
#include <pcl/cad_tracking/renderer/depth_renderer.h>
#include <pcl/cad_tracking/tracker/multi_object_tracker.h>

#include <pcl/cad_tracking/common/object_name.h>

#include "tracking_stages.h"

#include <Eigen/Eigenvalues>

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

/** Frames in a row an object on probation (resetUnconfirmed()) must move with the scene to be confirmed, or against
 * it to be dropped: a look-alike on a passing hand moves centimetres a frame against the scene, and the scene's own
 * motion is measured to well under the agreement thresholds. */
constexpr int kProbationFrames = 3;

/** Frames between two searches for the support plane while none is found: a search costs a few milliseconds of
 * RANSAC, and a camera that does not see the table yet rarely sees it a frame later. */
constexpr int kPlaneSearchIntervalFrames = 15;
/** Planes tried per search, largest first, while each would hide an object: a table-top view rarely shows more than
 * a wall or two besides the table. */
constexpr int kMaxPlaneCandidates = 3;
/** How far an object's vertex may lie behind a candidate support plane, metres: its start pose's error and a model
 * whose base is not quite flat; an object cut deeper is not standing on that plane. */
constexpr double kPlaneMaxCutM = 0.01;

/** The support plane's mesh, in its own frame (z = 0, centred on the foot of the camera's perpendicular): a square of
 * this half size, split so that the near-plane clipping of a camera close to the table cuts small triangles. A table
 * seen from 0.3 to 1.5 m fills the view within a few metres of that foot; beyond it a sensor measures little. */
constexpr double kPlaneHalfSizeM = 4.0;
constexpr int kPlaneSubdivisions = 16;

/** The raw points the plane is refitted to: those it owns within this band of it (metres, plus a share of the depth:
 * a frame's camera motion and a Kinect's 1 % noise at range), then within three times their RMS (6 to 12 mm, as
 * findSupportPlane's band) of the first fit. */
constexpr double kPlaneBandM = 0.02;
constexpr double kPlaneBandRatio = 0.01;
constexpr double kPlaneMinSecondBandM = 0.006;
constexpr double kPlaneMaxSecondBandM = 0.012;
/** A refit whose points lie further than this RMS from it is refused: a table under a Kinect at 1.5 m is 5 mm RMS
 * noisy; more is several surfaces within the band, not one. */
constexpr double kPlaneMaxRefitRmsM = 0.006;
/** A refit further than this from the plane predicted by the scene motion is refused (it would be the plane of
 * something else); as few as this many points leave the plane where the scene motion put it. */
constexpr double kPlaneMaxRefitAngleRad = 5.0 * 3.14159265358979323846 / 180.0;
constexpr double kPlaneMaxRefitOffsetM = 0.03;
constexpr std::size_t kPlaneMinRefitPoints = 300;
/** The pyramid level it is refitted on: a quarter of the full resolution's points is plenty for three parameters. */
constexpr int kPlaneRefitLevel = 1;

/** camera_from_plane for the plane (unit normal n towards the camera, d > 0): z along n, the origin at the foot of
 * the perpendicular from the camera centre. */
Eigen::Isometry3d
cameraFromPlane(const Eigen::Vector4d& plane)
{
  const Eigen::Vector3d z = plane.head<3>();
  const Eigen::Vector3d seed = std::abs(z.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  const Eigen::Vector3d x = z.cross(seed).normalized();
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear().col(0) = x;
  pose.linear().col(1) = z.cross(x);
  pose.linear().col(2) = z;
  pose.translation() = -plane[3] * z;
  return pose;
}

/** The least-squares plane of the points within `band_m + band_ratio * z` of `around`, among those of `level` that
 * `owner_ids` gives to `owner`; false for fewer than three. */
bool
fitPlaneToOwnedPoints(const VertexNormalMap& maps, const std::uint16_t* owner_ids, std::uint16_t owner,
                      const Eigen::Vector4d& around, double band_m, double band_ratio, Eigen::Vector4d& plane,
                      std::size_t& count, double& rms_m)
{
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  Eigen::Matrix3d sum_outer = Eigen::Matrix3d::Zero();
  count = 0;
  const std::size_t size = maps.size();
  for (std::size_t i = 0; i < size; ++i) {
    if (owner_ids[i] != owner || !std::isfinite(maps.z_m[i]))
      continue;
    const Eigen::Vector3d p(maps.x_m[i], maps.y_m[i], maps.z_m[i]);
    if (std::abs(around.head<3>().dot(p) + around[3]) > band_m + band_ratio * p.z())
      continue;
    sum += p;
    sum_outer += p * p.transpose();
    ++count;
  }
  if (count < 3)
    return false;
  const Eigen::Vector3d mean = sum / static_cast<double>(count);
  const Eigen::Matrix3d covariance = sum_outer / static_cast<double>(count) - mean * mean.transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(covariance);
  Eigen::Vector3d normal = solver.eigenvectors().col(0);
  if (normal.dot(around.head<3>()) < 0.0)
    normal = -normal;
  plane << normal, -normal.dot(mean);
  rms_m = std::sqrt(std::max(0.0, solver.eigenvalues()[0]));
  return plane.allFinite();
}

} // namespace

struct MultiObjectTracker::Impl
{
  Impl(const std::vector<Object>& scene, const CameraIntrinsics& intrinsics, const TrackerOptions& options)
      : objects(scene)
      , renderer(options.renderer_backend)
      , stages(intrinsics, options, kWho)
  {}

  /** Renders the objects that have a pose, in index order, then the support plane when `with_plane`;
   * `rendered_objects` maps a render id to its object, and the plane's render id is rendered_objects.size(). Models
   * are uploaded again only when that set changes (a start, clearPose(), a plane found), not per frame. */
  void syncRenderedObjects(bool with_plane)
  {
    scratch_objects.clear();
    for (std::size_t k = 0; k < objects.size(); ++k)
      if (has_pose[k])
        scratch_objects.push_back(k);
    if (scratch_objects == rendered_objects && with_plane == rendered_plane)
      return;
    rendered_objects = scratch_objects;
    rendered_plane = with_plane;
    render_poses.resize(rendered_objects.size() + (with_plane ? 1 : 0));
    if (render_poses.empty())
      return;
    std::vector<TriangleMesh> meshes;
    meshes.reserve(render_poses.size());
    for (const std::size_t k : rendered_objects)
      meshes.push_back(objects[k].model);
    if (with_plane)
      meshes.push_back(plane_mesh);
    renderer.setModels(meshes);
  }

  /** Renders every surface of the scene at the pose this frame starts from, into rendered_depth / rendered_ids. */
  void renderScene(bool one_object)
  {
    for (std::size_t r = 0; r < rendered_objects.size(); ++r)
      render_poses[r] = camera_from_object[rendered_objects[r]];
    if (rendered_plane)
      render_poses.back() = cameraFromPlane(plane_camera);
    if (one_object)
      renderer.render(render_poses[0], rendered_depth);
    else
      renderer.render(render_poses, rendered_depth, rendered_ids);
  }

  void searchSupportPlane(const DepthFrame& raw_depth);
  /** The name of an object with a pose that `plane` cuts into (a vertex more than kPlaneMaxCutM behind it: the
   * object would be partly hidden below its support), or empty. */
  std::string cutObject(const Eigen::Vector4d& plane) const
  {
    for (const std::size_t k : rendered_objects) {
      const Eigen::Vector3d normal_object = camera_from_object[k].linear().transpose() * plane.head<3>();
      const double offset_m = plane.head<3>().dot(camera_from_object[k].translation()) + plane[3];
      for (const Eigen::Vector3f& vertex : objects[k].model.vertices_model_m)
        if (normal_object.dot(vertex.cast<double>()) + offset_m < -kPlaneMaxCutM)
          return objects[k].name;
    }
    return std::string();
  }
  void updateSupportPlane(const std::vector<TrackingReport>& reports);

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
  // The support plane: the camera frame of the next frame; a search pending; its mesh; whether it is rendered.
  bool plane_present = false;
  bool plane_search_pending = false;
  int frames_to_plane_search = 0;
  SupportPlaneSearchOptions plane_search_options;
  Eigen::Vector4d plane_camera = Eigen::Vector4d::Zero();
  TriangleMesh plane_mesh = makePlaneMesh(kPlaneHalfSizeM, kPlaneHalfSizeM, kPlaneSubdivisions);
  bool rendered_plane = false;
  SupportPlaneReport plane_report;
  ObjectIdImage plane_search_mask; // the pixels the search leaves out
  bool plane_check_needed = false;  // an object was reset since the plane was last checked against the objects

  void holdLostObjectsInTheScene(std::vector<TrackingReport>& reports);
  void judgeProbation(std::vector<TrackingReport>& reports);

  /** The render index of the object tracked confidently on this frame, and not on probation, with the most inliers
   * (rendered_objects.size() for none): whose motion stands for the scene's when the scene is static. */
  std::size_t mostConfidentObject(const std::vector<TrackingReport>& reports) const
  {
    std::size_t best = rendered_objects.size(), best_inliers = 0;
    for (std::size_t r = 0; r < rendered_objects.size(); ++r) {
      const std::size_t k = rendered_objects[r];
      const TrackingReport& report = reports[k];
      if (probation[k] || report.state != TrackingState::tracking || report.icp.levels.empty())
        continue;
      if (report.icp.levels.back().inliers > best_inliers) {
        best_inliers = report.icp.levels.back().inliers;
        best = r;
      }
    }
    return best;
  }

  /** How render index r's object moved in the camera this frame: for an object static in the scene, the scene's
   * motion (new camera_from_object times the old one's inverse). */
  Eigen::Isometry3d sceneMotion(std::size_t r) const
  {
    return camera_from_object[rendered_objects[r]] * render_poses[r].inverse();
  }

  /** Whether render index r's object moved with `scene_motion` this frame: compared where the object is, the two
   * motions move its centre to within kSceneAgreementM and turn it alike to within kSceneAgreementRad. */
  bool movesWith(const Eigen::Isometry3d& scene_motion, std::size_t r) const
  {
    const Eigen::Vector3d centre = camera_from_object[rendered_objects[r]].translation();
    const Eigen::Isometry3d own = sceneMotion(r);
    const Eigen::Vector3d at_centre = scene_motion * (own.inverse() * centre);
    const double angle_rad = Eigen::AngleAxisd(scene_motion.linear() * own.linear().transpose()).angle();
    return (at_centre - centre).norm() <= kSceneAgreementM && angle_rad <= kSceneAgreementRad;
  }

  // Per object: on probation (resetUnconfirmed()), and the frames in a row it moved with / against the scene.
  std::vector<bool> probation;
  std::vector<int> probation_agreeing, probation_disagreeing;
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
  impl_->probation.assign(objects.size(), false);
  impl_->probation_agreeing.assign(objects.size(), 0);
  impl_->probation_disagreeing.assign(objects.size(), 0);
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

const MultiObjectTracker::Object&
MultiObjectTracker::object(std::size_t object) const
{
  return impl_->objects.at(object);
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
  impl_->plane_check_needed = true;
  impl_->probation[object] = false;
}

void
MultiObjectTracker::resetUnconfirmed(std::size_t object, const Eigen::Isometry3d& camera_from_object)
{
  reset(object, camera_from_object);
  impl_->probation[object] = true;
  impl_->probation_agreeing[object] = impl_->probation_disagreeing[object] = 0;
}

bool
MultiObjectTracker::onProbation(std::size_t object) const
{
  return impl_->probation.at(object);
}

void
MultiObjectTracker::clearPose(std::size_t object)
{
  if (object >= impl_->objects.size())
    throw std::out_of_range(std::string(kWho) + "::clearPose: object " + std::to_string(object) + " of " +
                            std::to_string(impl_->objects.size()));
  impl_->has_pose[object] = false;
  impl_->probation[object] = false;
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
  const bool one_object = s.rendered_objects.size() == 1 && !s.rendered_plane;
  const std::size_t plane_render_id = s.rendered_objects.size();
  const auto plane_object_id = static_cast<std::uint16_t>(s.objects.size());
  for (std::size_t i = 0; i < depth.depth_m.size(); ++i) {
    if (!std::isfinite(depth.depth_m[i]))
      s.object_ids.id[i] = ObjectIdImage::kNone;
    else if (one_object)
      s.object_ids.id[i] = static_cast<std::uint16_t>(s.rendered_objects[0]);
    else if (s.rendered_ids.id[i] == plane_render_id)
      s.object_ids.id[i] = plane_object_id;
    else
      s.object_ids.id[i] = static_cast<std::uint16_t>(s.rendered_objects[s.rendered_ids.id[i]]);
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

  s.plane_report = SupportPlaneReport();
  stage = detail::TrackingClock::now();
  // A plane found or given before an object got its pose may cut into it (a face of an object found later, a wrong
  // plane given): checked again whenever an object is reset, and searched for anew if it does.
  if (s.plane_present && s.plane_check_needed) {
    const std::string cut = s.cutObject(s.plane_camera);
    if (!cut.empty()) {
      s.plane_present = false;
      s.plane_search_pending = true;
      s.frames_to_plane_search = 0;
      s.plane_report.note = "the support plane cuts into \"" + cut + "\", started since: searched for again";
    }
  }
  s.plane_check_needed = false;
  // Searched for only once an object has a pose: before that, a large face of an object not yet found (a box seen
  // face on, the castle of a scene with no table) passes for the table, and would then hide it from its own search.
  const bool any_pose = std::find(s.has_pose.begin(), s.has_pose.end(), true) != s.has_pose.end();
  if (s.plane_search_pending && any_pose && --s.frames_to_plane_search <= 0)
    s.searchSupportPlane(s.raw_pyramid.level(0).depth);
  else if (s.plane_search_pending && !any_pose && s.plane_report.note.empty())
    s.plane_report.note = "no support plane yet: searched for once an object has a pose";
  s.syncRenderedObjects(s.plane_present);
  for (std::size_t k = 0; k < n; ++k)
    if (!s.has_pose[k])
      reports[k].failure_reason = "no pose (not started, or its pose was cleared)";
  if (s.render_poses.empty()) {
    s.rendered_depth = DepthFrame(raw_depth.width, raw_depth.height); // all NaN: nothing to render
    s.object_ids_current = false;
    return;
  }
  // One object rendered: every pixel is its own or nobody's, so ownership would change nothing (bit for bit,
  // test_object_ownership) and cost the id passes; CadModelTracker's stages then, at its speed.
  const bool one_object = s.render_poses.size() == 1 && !s.rendered_plane;
  s.renderScene(one_object);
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
  if (!s.rendered_objects.empty()) // none: the support plane alone is rendered, for a search of the objects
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
    // An object on probation neither leads the next frame nor lends its motion: its pose may be a look-alike's.
    if (report.state == TrackingState::tracking && !report.icp.levels.empty() && !s.probation[k]) {
      s.last_confident_inliers[k] = report.icp.levels.back().inliers;
      if (!have_scene_motion) {
        have_scene_motion = true;
        previous_from_current_scene = previous_camera_from_current;
      }
    }
    report.times.pose_update_ms = detail::millisecondsSince(object_start);
    report.times.total_ms = detail::millisecondsSince(start);
  }
  s.judgeProbation(reports);
  if (!one_object && s.hold_lost_in_scene)
    s.holdLostObjectsInTheScene(reports);
  if (s.rendered_plane)
    s.updateSupportPlane(reports);
}

void
MultiObjectTracker::Impl::searchSupportPlane(const DepthFrame& raw_depth)
{
  // The objects that have a pose are rendered first: their pixels are not the table's (a large object's face would
  // otherwise be the dominant plane), and a plane in front of one of them is refused.
  syncRenderedObjects(false);
  const bool any_object = !render_poses.empty();
  if (any_object)
    renderScene(false);
  // The largest plane first; one that cuts into an object with a pose (a wall behind the objects, a face of one not
  // tracked, a table seen at a grazing angle fitted through an object's side) is taken out with its pixels, and the
  // next largest tried, kMaxPlaneCandidates in all.
  plane_search_mask.resize(raw_depth.width, raw_depth.height);
  for (std::size_t i = 0; i < plane_search_mask.id.size(); ++i)
    plane_search_mask.id[i] = any_object ? rendered_ids.id[i] : ObjectIdImage::kNone;
  frames_to_plane_search = kPlaneSearchIntervalFrames;
  const CameraIntrinsics& intrinsics = stages.intrinsics();
  SupportPlaneResult found;
  std::string refused;
  for (int candidate = 0; candidate < kMaxPlaneCandidates; ++candidate) {
    found = pcl::cad_tracking::findSupportPlane(raw_depth, intrinsics, &plane_search_mask, plane_search_options);
    if (!found.found) {
      plane_report.note = "no support plane yet: " + (refused.empty() ? found.reason : refused);
      return;
    }
    const std::string hidden = cutObject(found.plane_camera);
    if (hidden.empty())
      break;
    refused += std::string(refused.empty() ? "" : "; ") + "the plane " + std::to_string(candidate + 1) +
               " found would cut into \"" + hidden + "\"";
    found.found = false;
    for (int v = 0; v < raw_depth.height; ++v)
      for (int u = 0; u < raw_depth.width; ++u) {
        const std::size_t i = static_cast<std::size_t>(v) * static_cast<std::size_t>(raw_depth.width) +
                              static_cast<std::size_t>(u);
        const double z = raw_depth.depth_m[i];
        if (!(z > 0.0))
          continue;
        const Eigen::Vector3d p((u - intrinsics.cx) * z / intrinsics.fx, (v - intrinsics.cy) * z / intrinsics.fy, z);
        if (std::abs(found.plane_camera.head<3>().dot(p) + found.plane_camera[3]) <=
            plane_search_options.distance_threshold_m)
          plane_search_mask.id[i] = 0;
      }
  }
  if (!found.found) {
    plane_report.note = "no support plane yet: " + refused;
    return;
  }
  plane_present = true;
  plane_search_pending = false;
  plane_camera = found.plane_camera;
  plane_report.update = SupportPlaneReport::Update::found;
  plane_report.fitted_points = found.inliers;
  plane_report.rms_m = found.rms_m;
}

void
MultiObjectTracker::Impl::updateSupportPlane(const std::vector<TrackingReport>& reports)
{
  // Where the scene motion puts the plane (a static table under a moving camera): that of the confidently tracked
  // object with the most inliers.
  Eigen::Vector4d predicted = plane_camera;
  const std::size_t best = mostConfidentObject(reports);
  if (best < rendered_objects.size())
    predicted = transformPlane(plane_camera, sceneMotion(best).matrix());
  const bool moved = plane_report.update != SupportPlaneReport::Update::found;
  const SupportPlaneReport::Update fallback =
      best < rendered_objects.size() ? SupportPlaneReport::Update::moved_with_scene : SupportPlaneReport::Update::kept;
  // Then refitted to the raw points it owns near that prediction.
  const int level = std::min(kPlaneRefitLevel, std::min(raw_pyramid.numLevels(), rendered_pyramid.numLevels()) - 1);
  const VertexNormalMap& maps = raw_pyramid.level(level).maps;
  const std::uint16_t* const ids = rendered_pyramid.level(level).object_id.id.data();
  const auto plane_id = static_cast<std::uint16_t>(rendered_objects.size());
  Eigen::Vector4d first, second;
  std::size_t first_count = 0, second_count = 0;
  double first_rms = 0.0, second_rms = 0.0;
  const bool fitted =
      fitPlaneToOwnedPoints(maps, ids, plane_id, predicted, kPlaneBandM, kPlaneBandRatio, first, first_count,
                            first_rms) &&
      fitPlaneToOwnedPoints(maps, ids, plane_id, first,
                            std::clamp(3.0 * first_rms, kPlaneMinSecondBandM, kPlaneMaxSecondBandM), 0.0, second,
                            second_count, second_rms);
  const auto keep = [&](const std::string& why) {
    plane_camera = predicted;
    if (moved) {
      plane_report.update = fallback;
      plane_report.note = why;
    }
  };
  if (fitted && second_rms > kPlaneMaxRefitRmsM) {
    keep("the raw points near the plane lie " + std::to_string(1e3 * second_rms) + " mm RMS from it (maximum " +
         std::to_string(1e3 * kPlaneMaxRefitRmsM) + "): not one flat surface");
  } else if (!fitted || second_count < kPlaneMinRefitPoints) {
    keep(std::to_string(fitted ? second_count : first_count) + " raw points near the plane, fewer than " +
         std::to_string(kPlaneMinRefitPoints) + " to refit it");
  } else {
    const double angle_rad = std::acos(std::min(1.0, second.head<3>().dot(predicted.head<3>())));
    if (angle_rad > kPlaneMaxRefitAngleRad || std::abs(second[3] - predicted[3]) > kPlaneMaxRefitOffsetM) {
      keep("the refit is " + std::to_string(angle_rad * 180.0 / 3.14159265358979323846) + " deg / " +
           std::to_string(1e3 * std::abs(second[3] - predicted[3])) + " mm from the plane the scene motion predicts");
    } else {
      plane_camera = second;
      if (moved) {
        plane_report.update = SupportPlaneReport::Update::refitted;
        plane_report.fitted_points = second_count;
        plane_report.rms_m = second_rms;
      }
    }
  }
  plane_report.plane_camera = plane_camera;
}

void
MultiObjectTracker::Impl::judgeProbation(std::vector<TrackingReport>& reports)
{
  if (std::find(probation.begin(), probation.end(), true) == probation.end())
    return;
  // The scene's motion this frame: the most confident object's not on probation (new pose times the old inverse).
  const std::size_t best = mostConfidentObject(reports);
  const bool have_scene = best < rendered_objects.size();
  const Eigen::Isometry3d scene_motion = have_scene ? sceneMotion(best) : Eigen::Isometry3d::Identity();
  for (std::size_t r = 0; r < rendered_objects.size(); ++r) {
    const std::size_t k = rendered_objects[r];
    TrackingReport& report = reports[k];
    if (!probation[k] || !report.tracked)
      continue;
    bool agrees = report.state == TrackingState::tracking;
    if (have_scene) {
      agrees = movesWith(scene_motion, r);
      probation_disagreeing[k] = agrees ? 0 : probation_disagreeing[k] + 1;
    }
    probation_agreeing[k] = agrees ? probation_agreeing[k] + 1 : 0;
    if (probation_agreeing[k] >= kProbationFrames) {
      probation[k] = false; // confirmed: this frame's state stands
      continue;
    }
    if (probation_disagreeing[k] >= kProbationFrames) {
      has_pose[k] = false;
      probation[k] = false;
      camera_from_object[k] = Eigen::Isometry3d::Identity();
      report.tracked = false;
      report.state = TrackingState::lost;
      report.camera_from_model = camera_from_object[k];
      report.failure_reason = "on probation (a search's pose), it moved against the scene on " +
                              std::to_string(kProbationFrames) + " frames in a row: a look-alike; its pose is cleared";
      continue;
    }
    if (report.state == TrackingState::tracking)
      report.state = TrackingState::uncertain;
  }
}

void
MultiObjectTracker::Impl::holdLostObjectsInTheScene(std::vector<TrackingReport>& reports)
{
  // How the scene moved in the camera frame this frame, as the confidently tracked objects measured it: for an
  // object static in the scene, new camera_from_object * old camera_from_object^-1. The one with the most inliers
  // gives it, if every other confident one agrees (else objects moved against each other, and nothing is assumed).
  const std::size_t best = mostConfidentObject(reports);
  if (best == rendered_objects.size())
    return;
  const Eigen::Isometry3d scene_motion = sceneMotion(best);
  for (std::size_t r = 0; r < rendered_objects.size(); ++r) {
    if (r == best || reports[rendered_objects[r]].state != TrackingState::tracking)
      continue;
    if (!movesWith(scene_motion, r))
      return;
  }
  for (std::size_t r = 0; r < rendered_objects.size(); ++r) {
    const std::size_t k = rendered_objects[r];
    if (reports[k].tracked || !has_pose[k]) // no pose: cleared on this frame (a look-alike dropped from probation)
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

void
MultiObjectTracker::setSupportPlane(const Eigen::Vector4d& plane_camera)
{
  try {
    impl_->plane_camera = normalizedPlane(plane_camera);
  } catch (const std::invalid_argument& error) {
    throw std::invalid_argument(std::string(kWho) + "::setSupportPlane: " + error.what());
  }
  impl_->plane_present = true;
  impl_->plane_search_pending = false;
  impl_->plane_check_needed = true;
}

void
MultiObjectTracker::findSupportPlane(const SupportPlaneSearchOptions& options)
{
  const SupportPlaneSearchOptions previous = impl_->plane_search_options;
  impl_->plane_search_options = options;
  try { // the options checked now, not at the next frame
    DepthFrame empty(impl_->stages.intrinsics().width, impl_->stages.intrinsics().height);
    pcl::cad_tracking::findSupportPlane(empty, impl_->stages.intrinsics(), nullptr, options);
  } catch (...) {
    impl_->plane_search_options = previous;
    throw;
  }
  impl_->plane_present = false;
  impl_->plane_camera.setZero();
  impl_->plane_search_pending = true;
  impl_->frames_to_plane_search = 0;
}

void
MultiObjectTracker::clearSupportPlane()
{
  impl_->plane_present = false;
  impl_->plane_search_pending = false;
  impl_->plane_camera.setZero();
}

bool
MultiObjectTracker::hasSupportPlane() const
{
  return impl_->plane_present;
}

const Eigen::Vector4d&
MultiObjectTracker::supportPlane() const
{
  return impl_->plane_camera;
}

const MultiObjectTracker::SupportPlaneReport&
MultiObjectTracker::lastSupportPlaneReport() const
{
  return impl_->plane_report;
}

std::size_t
MultiObjectTracker::supportPlaneId() const
{
  return impl_->objects.size();
}

} // namespace cad_tracking
} // namespace pcl
