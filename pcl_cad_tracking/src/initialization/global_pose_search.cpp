// GCC 12 reports -Warray-bounds inside Eigen's SSE loads when it inlines PCL's FPFH and RANSAC templates (the false
// positive pcl_cad_benchmark_basin.cpp also silences); our own code is checked with it everywhere else.
#pragma GCC diagnostic ignored "-Warray-bounds"
#include <pcl/cad_tracking/depth/depth_pyramid.h>
#include <pcl/cad_tracking/initialization/global_pose_search.h>
#include <pcl/cad_tracking/renderer/depth_renderer.h>
#include <pcl/cad_tracking/tracker/cad_model_tracker.h>

#include "../common/elapsed_time.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <pcl/features/fpfh_omp.h>
#include <pcl/filters/voxel_grid.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/registration/sample_consensus_prerejective.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <vector>
#include <stdexcept>
#include <string>

namespace pcl {
namespace cad_tracking {

namespace {

using Cloud = pcl::PointCloud<pcl::PointNormal>;
using Features = pcl::PointCloud<pcl::FPFHSignature33>;
using Clock = detail::TrackingClock;
using detail::millisecondsSince;

/** Appends the points of `map` that have a point and a normal, mapped by `model_from_camera` (points and normals). */
void
appendPoints(const VertexNormalMap& map, const Eigen::Isometry3f& model_from_camera, Cloud& cloud)
{
  const Eigen::Matrix3f rotation = model_from_camera.linear();
  for (std::size_t i = 0; i < map.size(); ++i) {
    const Eigen::Vector3f p(map.x_m[i], map.y_m[i], map.z_m[i]);
    const Eigen::Vector3f n(map.normal_x[i], map.normal_y[i], map.normal_z[i]);
    if (!p.allFinite() || !n.allFinite())
      continue;
    const Eigen::Vector3f q = model_from_camera * p;
    const Eigen::Vector3f m = rotation * n;
    pcl::PointNormal point;
    point.x = q.x(), point.y = q.y(), point.z = q.z();
    point.normal_x = m.x(), point.normal_y = m.y(), point.normal_z = m.z();
    point.curvature = 0.0f;
    cloud.push_back(point);
  }
}

/** Voxel-grid average (points and normals), normals made unit again; drops voxels whose normals cancelled. */
Cloud::Ptr
voxelize(const Cloud::Ptr& cloud, double voxel_m)
{
  Cloud::Ptr averaged(new Cloud);
  if (cloud->empty())
    return averaged;
  pcl::VoxelGrid<pcl::PointNormal> grid;
  grid.setInputCloud(cloud);
  const float leaf = static_cast<float>(voxel_m);
  grid.setLeafSize(leaf, leaf, leaf);
  grid.setDownsampleAllData(true);
  grid.filter(*averaged);
  Cloud::Ptr kept(new Cloud);
  kept->reserve(averaged->size());
  for (pcl::PointNormal point : *averaged) {
    Eigen::Vector3f n(point.normal_x, point.normal_y, point.normal_z);
    const float length = n.norm();
    if (!(length > 0.5f)) // normals of one voxel disagreeing by more than 120 deg: an edge, no normal
      continue;
    n /= length;
    point.normal_x = n.x(), point.normal_y = n.y(), point.normal_z = n.z();
    kept->push_back(point);
  }
  return kept;
}

/** FPFH of every point of `cloud`; points whose histogram is not finite (no neighbours) are removed from both. */
Features::Ptr
describe(Cloud::Ptr& cloud, double radius_m, int num_threads)
{
  Features::Ptr features(new Features);
  if (cloud->empty())
    return features;
  pcl::FPFHEstimationOMP<pcl::PointNormal, pcl::PointNormal, pcl::FPFHSignature33> estimation;
  estimation.setNumberOfThreads(static_cast<unsigned int>(std::max(0, num_threads)));
  estimation.setInputCloud(cloud);
  estimation.setInputNormals(cloud);
  estimation.setRadiusSearch(radius_m);
  estimation.compute(*features);
  Cloud::Ptr kept_points(new Cloud);
  Features::Ptr kept_features(new Features);
  for (std::size_t i = 0; i < features->size(); ++i) {
    const pcl::FPFHSignature33& feature = (*features)[i];
    bool finite = true;
    float sum = 0.0f;
    for (const float bin : feature.histogram) {
      finite = finite && std::isfinite(bin);
      sum += bin;
    }
    if (!finite || !(sum > 0.0f))
      continue;
    kept_points->push_back((*cloud)[i]);
    kept_features->push_back(feature);
  }
  cloud = kept_points;
  return kept_features;
}

/** Directions on the unit sphere, evenly spread (a Fibonacci lattice). */
std::vector<Eigen::Vector3d>
sphereDirections(int count)
{
  std::vector<Eigen::Vector3d> directions;
  const double golden_angle = M_PI * (3.0 - std::sqrt(5.0));
  for (int i = 0; i < count; ++i) {
    const double z = 1.0 - 2.0 * (i + 0.5) / count;
    const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
    const double phi = golden_angle * i;
    directions.emplace_back(r * std::cos(phi), r * std::sin(phi), z);
  }
  return directions;
}

/** camera_from_model of a camera at `centre + distance * direction` looking at `centre` (x right, y down, z forward). */
Eigen::Isometry3d
lookAt(const Eigen::Vector3d& centre, const Eigen::Vector3d& direction, double distance_m)
{
  const Eigen::Vector3d z = -direction.normalized();
  const Eigen::Vector3d helper = std::abs(z.y()) < 0.9 ? Eigen::Vector3d::UnitY() : Eigen::Vector3d::UnitX();
  const Eigen::Vector3d x = helper.cross(z).normalized();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Matrix3d model_from_camera_rotation;
  model_from_camera_rotation << x, y, z;
  Eigen::Isometry3d model_from_camera = Eigen::Isometry3d::Identity();
  model_from_camera.linear() = model_from_camera_rotation;
  model_from_camera.translation() = centre + distance_m * direction.normalized();
  return model_from_camera.inverse();
}

void
checkOptions(const GlobalPoseSearchOptions& o)
{
  const auto require = [](bool ok, const std::string& what) {
    if (!ok)
      throw std::invalid_argument("GlobalPoseSearch: " + what);
  };
  require(o.voxel_fraction_of_diameter > 0.0 && o.voxel_fraction_of_diameter <= 0.5,
          "voxel_fraction_of_diameter must be in (0, 0.5]");
  require(o.feature_radius_voxels >= 1.0 && o.feature_radius_voxels <= 50.0, "feature_radius_voxels must be in [1, 50]");
  require(o.num_model_views >= 1 && o.num_model_views <= 1000, "num_model_views must be in [1, 1000]");
  require(o.ransac_iterations >= 1 && o.ransac_iterations <= 10000000, "ransac_iterations must be in [1, 1e7]");
  require(o.ransac_samples >= 3 && o.ransac_samples <= 10, "ransac_samples must be in [3, 10]");
  require(o.correspondence_randomness >= 1 && o.correspondence_randomness <= 100,
          "correspondence_randomness must be in [1, 100]");
  require(o.similarity_threshold >= 0.0f && o.similarity_threshold < 1.0f, "similarity_threshold must be in [0, 1)");
  require(o.inlier_distance_voxels > 0.0 && o.inlier_distance_voxels <= 20.0,
          "inlier_distance_voxels must be in (0, 20]");
  require(o.inlier_fraction > 0.0f && o.inlier_fraction <= 1.0f, "inlier_fraction must be in (0, 1]");
  require(o.max_attempts >= 1 && o.max_attempts <= 1000, "max_attempts must be in [1, 1000]");
  require(o.max_time_ms > 0.0, "max_time_ms must be positive");
  require(o.refinement_steps >= 1 && o.refinement_steps <= 100, "refinement_steps must be in [1, 100]");
  require(o.max_last_step_m > 0.0, "max_last_step_m must be positive");
  require(o.depth_agreement_tolerance_m > 0.0, "depth_agreement_tolerance_m must be positive");
  require(o.min_depth_agreement >= 0.0 && o.min_depth_agreement <= 1.0, "min_depth_agreement must be in [0, 1]");
  require(o.silhouette_offset_px >= 1 && o.silhouette_offset_px <= 64, "silhouette_offset_px must be in [1, 64]");
  require(o.silhouette_tolerance_m > 0.0, "silhouette_tolerance_m must be positive");
  require(o.min_silhouette_agreement >= 0.0 && o.min_silhouette_agreement <= 1.0,
          "min_silhouette_agreement must be in [0, 1]");
  require(o.template_directions >= 1 && o.template_directions <= 2000, "template_directions must be in [1, 2000]");
  require(o.template_rolls >= 1 && o.template_rolls <= 360, "template_rolls must be in [1, 360]");
  require(o.template_points >= 12 && o.template_points <= 4096, "template_points must be in [12, 4096]");
  require(o.template_prescore_points >= 1 && o.template_prescore_points <= o.template_points,
          "template_prescore_points must be in [1, template_points]");
  require(o.template_seed_spacing > 0.0 && o.template_seed_spacing <= 10.0, "template_seed_spacing must be in (0, 10]");
  require(o.template_max_seeds >= 1 && o.template_max_seeds <= 100000, "template_max_seeds must be in [1, 1e5]");
  require(o.template_icp_hypotheses >= 1 && o.template_icp_hypotheses <= 10000000,
          "template_icp_hypotheses must be in [1, 1e7]");
  require(o.template_icp_iterations >= 0 && o.template_icp_iterations <= 1000,
          "template_icp_iterations must be in [0, 1000]");
  require(o.template_candidates >= 1 && o.template_candidates <= 1000, "template_candidates must be in [1, 1000]");
  require(o.template_ranked_candidates >= o.template_candidates && o.template_ranked_candidates <= 10000,
          "template_ranked_candidates must be in [template_candidates, 10000]");
  require(o.max_occluded_ratio >= 0.0 && o.max_occluded_ratio <= 1.0, "max_occluded_ratio must be in [0, 1]");
  require(o.template_min_normal_spread >= 0.0 && o.template_min_normal_spread < 0.5,
          "template_min_normal_spread must be in [0, 0.5)");
  require(o.template_accept_depth_agreement >= 0.0 && o.template_accept_depth_agreement <= 1.0,
          "template_accept_depth_agreement must be in [0, 1]");
}

/** The frame's depth against the model rendered at a pose, over the pixels where the render has depth: how many have
 * raw depth within `agree_m` of it (the model's visible surface explained by the frame; missing raw depth counts
 * against), more than `agree_m` in front of it (the model hidden inside or behind what the camera sees), and more than
 * `beyond_m` behind it (the sensor saw through the model). */
struct RenderComparison
{
  std::size_t on_model = 0, agree = 0, in_front = 0, beyond = 0;

  double agreement() const { return fraction(agree); }
  double occludedRatio() const { return fraction(in_front); }
  double fraction(std::size_t count) const
  {
    return on_model > 0 ? static_cast<double>(count) / static_cast<double>(on_model) : 0.0;
  }
};

RenderComparison
compareWithRender(const DepthFrame& raw, const DepthFrame& rendered, double agree_m, double beyond_m)
{
  RenderComparison c;
  for (std::size_t i = 0; i < rendered.depth_m.size() && i < raw.depth_m.size(); ++i) {
    const float r = raw.depth_m[i], m = rendered.depth_m[i];
    if (!std::isfinite(m))
      continue;
    ++c.on_model;
    if (!std::isfinite(r))
      continue;
    c.agree += std::abs(r - m) <= agree_m ? 1 : 0;
    c.in_front += r < m - agree_m ? 1 : 0;
    c.beyond += r > m + beyond_m ? 1 : 0;
  }
  return c;
}

/** Whether the frame shows the render's silhouette: for each rendered pixel next to one without the model (4-
 * neighbours), the raw depth `offset_px` beyond it in that direction either is missing or lies more than
 * `tolerance_m` behind the model's edge (background: the silhouette is real), lies within `tolerance_m` of it (the
 * surface goes on: the silhouette is not in the data), or is nearer (an occluder: no evidence). Returns
 * supported / (supported + contradicted), 0 without evidence. A model pose that a larger surface explains (a cube
 * put into the support plane) has its silhouette contradicted all round; at the true pose only the contact with the
 * support is. */
double
silhouetteAgreement(const DepthFrame& raw, const DepthFrame& rendered, int offset_px, double tolerance_m)
{
  const int width = rendered.width, height = rendered.height;
  std::size_t supported = 0, contradicted = 0;
  const int du[4] = {1, -1, 0, 0}, dv[4] = {0, 0, 1, -1};
  for (int v = 0; v < height; ++v)
    for (int u = 0; u < width; ++u) {
      const float edge_m = rendered.depth_m[static_cast<std::size_t>(v) * width + u];
      if (!std::isfinite(edge_m))
        continue;
      for (int k = 0; k < 4; ++k) {
        const int nu = u + du[k], nv = v + dv[k];
        if (nu < 0 || nu >= width || nv < 0 || nv >= height ||
            std::isfinite(rendered.depth_m[static_cast<std::size_t>(nv) * width + nu]))
          continue;
        const int qu = u + offset_px * du[k], qv = v + offset_px * dv[k];
        if (qu < 0 || qu >= width || qv < 0 || qv >= height)
          continue; // the image ends: no evidence
        const float beyond_m = raw.depth_m[static_cast<std::size_t>(qv) * width + qu];
        if (!std::isfinite(beyond_m) || beyond_m > edge_m + tolerance_m)
          ++supported;
        else if (beyond_m >= edge_m - tolerance_m)
          ++contradicted;
      }
    }
  const std::size_t evidence = supported + contradicted;
  return evidence > 0 ? static_cast<double>(supported) / static_cast<double>(evidence) : 0.0;
}

/** One offline view of the model: points of its visible surface (model frame, in farthest-point order, so that any
 * prefix is spread over the view), their normals, and the points' centroid, which a hypothesis puts on a seed. */
struct ViewTemplate
{
  std::vector<Eigen::Vector3f> points_model;
  std::vector<Eigen::Vector3f> normals_model;
  Eigen::Vector3f centroid_model = Eigen::Vector3f::Zero();
};

/** Up to `count` of the view's points by farthest-point sampling from the one nearest their centroid. */
ViewTemplate
makeViewTemplate(const Cloud& view_points, int count)
{
  ViewTemplate view;
  if (view_points.empty())
    return view;
  Eigen::Vector3f centroid = Eigen::Vector3f::Zero();
  for (const pcl::PointNormal& point : view_points)
    centroid += point.getVector3fMap();
  centroid /= static_cast<float>(view_points.size());
  std::vector<float> distance2(view_points.size());
  std::size_t next = 0;
  for (std::size_t i = 0; i < view_points.size(); ++i)
    if ((view_points[i].getVector3fMap() - centroid).squaredNorm() <
        (view_points[next].getVector3fMap() - centroid).squaredNorm())
      next = i;
  std::fill(distance2.begin(), distance2.end(), std::numeric_limits<float>::max());
  for (int k = 0; k < count && k < static_cast<int>(view_points.size()); ++k) {
    const pcl::PointNormal& chosen = view_points[next];
    view.points_model.push_back(chosen.getVector3fMap());
    view.normals_model.push_back(chosen.getNormalVector3fMap());
    std::size_t farthest = 0;
    for (std::size_t i = 0; i < view_points.size(); ++i) {
      distance2[i] = std::min(distance2[i], (view_points[i].getVector3fMap() - chosen.getVector3fMap()).squaredNorm());
      if (distance2[i] > distance2[farthest])
        farthest = i;
    }
    next = farthest;
  }
  view.centroid_model = centroid;
  return view;
}

/** A hypothesis of the view-template search: camera_from_model and its score. */
struct TemplateHypothesis
{
  Eigen::Matrix3f rotation = Eigen::Matrix3f::Identity();
  Eigen::Vector3f translation_m = Eigen::Vector3f::Zero();
  int view = 0;
  float score = 0.0f;
};

/** The raw frame at the level the template search works on, with its intrinsics as floats. */
struct TemplateFrame
{
  const VertexNormalMap* maps = nullptr;
  float fx = 0, fy = 0, cx = 0, cy = 0;
  int width = 0, height = 0;

  /** The pixel index `point_camera` projects to, or -1 outside the image or behind the camera. */
  int project(const Eigen::Vector3f& point_camera) const
  {
    if (!(point_camera.z() > 1e-3f))
      return -1;
    const float u = fx * point_camera.x() / point_camera.z() + cx, v = fy * point_camera.y() / point_camera.z() + cy;
    if (!(u >= -0.5f && v >= -0.5f && u < width - 0.5f && v < height - 0.5f))
      return -1;
    return static_cast<int>(v + 0.5f) * width + static_cast<int>(u + 0.5f);
  }
};

/** Agreement of a hypothesis' first `num_points` view points with the frame: +1 where the raw depth is within
 * `agree_m` of the point, -1 where it lies more than `violation_m` behind it (the sensor saw through the model), 0
 * where it is missing, nearer (an occluder) or out of the image; divided by the points. */
float
scoreHypothesis(const TemplateFrame& frame, const ViewTemplate& view, const Eigen::Matrix3f& rotation,
                const Eigen::Vector3f& translation_m, int num_points, float agree_m, float violation_m)
{
  const int n = std::min<int>(num_points, static_cast<int>(view.points_model.size()));
  int sum = 0;
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3f q = rotation * view.points_model[i] + translation_m;
    const int pixel = frame.project(q);
    if (pixel < 0)
      continue;
    const float raw_z = frame.maps->z_m[pixel];
    if (!std::isfinite(raw_z))
      continue;
    const float behind_m = raw_z - q.z();
    sum += std::abs(behind_m) <= agree_m ? 1 : (behind_m > violation_m ? -1 : 0);
  }
  return n > 0 ? static_cast<float>(sum) / static_cast<float>(n) : 0.0f;
}

/** Sparse projective point-to-plane ICP of one hypothesis against the frame: the view's points associated with the
 * raw point they project onto (within a distance that shrinks from `start_m` to `end_m` over the iterations, normals
 * within 45 deg), the 6x6 system solved by Cholesky, the increment composed on the left. */
void
alignHypothesis(const TemplateFrame& frame, const ViewTemplate& view, int iterations, float start_m, float end_m,
                TemplateHypothesis& h)
{
  const VertexNormalMap& maps = *frame.maps;
  const float min_normal_cos = std::cos(45.0f * static_cast<float>(M_PI) / 180.0f);
  for (int it = 0; it < iterations; ++it) {
    const float fraction = iterations > 1 ? static_cast<float>(it) / static_cast<float>(iterations - 1) : 1.0f;
    const float max_distance_m = start_m * std::pow(end_m / start_m, fraction);
    Eigen::Matrix<float, 6, 6> normal_matrix = Eigen::Matrix<float, 6, 6>::Zero();
    Eigen::Matrix<float, 6, 1> rhs = Eigen::Matrix<float, 6, 1>::Zero();
    int pairs = 0;
    for (std::size_t i = 0; i < view.points_model.size(); ++i) {
      const Eigen::Vector3f q = h.rotation * view.points_model[i] + h.translation_m;
      const int pixel = frame.project(q);
      if (pixel < 0 || !std::isfinite(maps.z_m[pixel]) || !std::isfinite(maps.normal_x[pixel]))
        continue;
      const Eigen::Vector3f r(maps.x_m[pixel], maps.y_m[pixel], maps.z_m[pixel]);
      const Eigen::Vector3f n(maps.normal_x[pixel], maps.normal_y[pixel], maps.normal_z[pixel]);
      if ((q - r).squaredNorm() > max_distance_m * max_distance_m ||
          (h.rotation * view.normals_model[i]).dot(n) < min_normal_cos)
        continue;
      Eigen::Matrix<float, 6, 1> jacobian;
      jacobian << q.cross(n), n;
      const float residual_m = (q - r).dot(n);
      normal_matrix.selfadjointView<Eigen::Lower>().rankUpdate(jacobian);
      rhs -= jacobian * residual_m;
      ++pairs;
    }
    if (pairs < 12)
      return;
    normal_matrix.diagonal().array() += 1e-6f * normal_matrix.diagonal().sum();
    const Eigen::LLT<Eigen::Matrix<float, 6, 6>, Eigen::Lower> cholesky(normal_matrix);
    if (cholesky.info() != Eigen::Success)
      return;
    const Eigen::Matrix<float, 6, 1> increment = cholesky.solve(rhs);
    if (!increment.allFinite())
      return;
    const Eigen::Vector3f omega = increment.head<3>();
    const float angle_rad = omega.norm();
    const Eigen::Matrix3f rotation_increment =
        angle_rad > 1e-12f ? Eigen::AngleAxisf(angle_rad, omega / angle_rad).toRotationMatrix()
                           : Eigen::Matrix3f::Identity();
    h.rotation = rotation_increment * h.rotation;
    h.translation_m = rotation_increment * h.translation_m + increment.tail<3>();
  }
}

/** Rotation angle between two rotations, degrees. */
float
angleBetweenDeg(const Eigen::Matrix3f& a, const Eigen::Matrix3f& b)
{
  const float cos_angle = std::clamp(0.5f * ((a * b.transpose()).trace() - 1.0f), -1.0f, 1.0f);
  return std::acos(cos_angle) * 180.0f / static_cast<float>(M_PI);
}

} // namespace

const char*
globalPoseSearchMethodName(GlobalPoseSearchMethod method)
{
  switch (method) {
  case GlobalPoseSearchMethod::view_templates:
    return "view_templates";
  case GlobalPoseSearchMethod::fpfh_ransac:
    return "fpfh_ransac";
  }
  return "unknown";
}

struct GlobalPoseSearch::Impl
{
  Impl(const TriangleMesh& model, const CameraIntrinsics& k, const TrackerOptions& tracker_options,
       const GlobalPoseSearchOptions& o)
      : intrinsics(k)
      , options(o)
      , tracker(model, k, tracker_options)
      , num_threads(tracker_options.num_threads)
  {}

  /** Refines `hypothesis` by the tracker and verifies it (the tracker's gates at every step, a converged last step,
   * the depth agreement, the silhouette agreement); true when it passes, with the refined pose in tracker.pose(). */
  bool refineAndVerify(const DepthFrame& raw_depth, const Eigen::Isometry3d& hypothesis, GlobalPoseSearchResult& result,
                       std::string& reason);
  /** The view-template search's candidates for the frame in raw_pyramid, best first. */
  std::vector<TemplateHypothesis> templateCandidates(GlobalPoseSearchResult& result, std::string& reason);

  CameraIntrinsics intrinsics;
  GlobalPoseSearchOptions options;
  CadModelTracker tracker; // refinement and verification
  int num_threads;
  double diameter_m = 0.0;
  double voxel_m = 0.0;
  Cloud::Ptr model_cloud;           // fpfh_ransac
  Features::Ptr model_features;     // fpfh_ransac
  std::vector<ViewTemplate> views;  // view_templates: one per direction
  std::unique_ptr<DepthRenderer> coarse_renderer; // view_templates: the model at pyramid level 2, to rank candidates
  DepthFrame coarse_rendered;
  std::vector<Eigen::Matrix3f> view_rotations; // view_templates: camera_from_model of direction d, roll r at d*rolls+r
  DepthPyramidOptions raw_pyramid_options;
  DepthPyramid raw_pyramid;
  DepthFrame rendered; // the model at a refined hypothesis, for the depth agreement
  TrackingReport report;
  double last_depth_agreement = 0.0;      // of the last hypothesis refineAndVerify() rendered
  double last_silhouette_agreement = 0.0;
  double last_occluded_ratio = 0.0;
};

bool
GlobalPoseSearch::Impl::refineAndVerify(const DepthFrame& raw_depth, const Eigen::Isometry3d& hypothesis,
                                        GlobalPoseSearchResult& result, std::string& reason)
{
  const GlobalPoseSearchOptions& o = options;
  tracker.reset(hypothesis);
  Eigen::Isometry3d before = hypothesis;
  bool verified = true;
  for (int step = 0; step < o.refinement_steps && verified; ++step) {
    before = tracker.pose();
    tracker.track(raw_depth, report);
    verified = report.tracked;
  }
  if (report.model_inlier_ratio > result.model_inlier_ratio) {
    result.model_inlier_ratio = report.model_inlier_ratio;
    result.free_space_violation_ratio = report.free_space_violation_ratio;
  }
  if (!verified) {
    reason = "the refined hypothesis failed verification: " + report.failure_reason;
    return false;
  }
  // A pose that leaves a sliding (mostly translational) direction unconstrained is held there, not measured: it cannot
  // be verified. Measured with pcl_cad_benchmark_loss: Target 1's model slid onto the rest of the car while its own
  // pixels were removed passed every other test (1.37 m off; depth agreement 0.89-0.95, silhouette 0.00-0.37). The
  // price: Target 3's views, which leave such a direction, are never found (pcl_cad_benchmark_init). A held rotation
  // (a symmetry axis of what the camera sees) is accepted.
  const PointToPlaneConstraints& constraints = report.icp.last_constraints;
  for (int d = 0; d < constraints.held_directions && d < 6; ++d)
    if (constraints.directions.col(d).tail<3>().squaredNorm() > 0.5) {
      reason = "the refined hypothesis can slide along a direction the depth does not constrain";
      return false;
    }
  const double last_step_m = (tracker.pose().translation() - before.translation()).norm();
  if (last_step_m > o.max_last_step_m) {
    reason = "the refined hypothesis still moved " + std::to_string(last_step_m * 1e3) + " mm in its last step";
    return false;
  }
  tracker.renderer().render(tracker.pose(), rendered);
  const RenderComparison comparison = compareWithRender(tracker.lastPinholeRawDepth(), rendered,
                                                       o.depth_agreement_tolerance_m, o.depth_agreement_tolerance_m);
  const double agreement = comparison.agreement();
  last_depth_agreement = agreement;
  last_silhouette_agreement = 0.0;
  last_occluded_ratio = comparison.occludedRatio();
  if (last_occluded_ratio > o.max_occluded_ratio) {
    reason = "the refined hypothesis lies behind the frame's surface on " +
             std::to_string(static_cast<int>(100.0 * last_occluded_ratio)) + " % of its pixels (maximum " +
             std::to_string(static_cast<int>(100.0 * o.max_occluded_ratio)) + " %)";
    return false;
  }
  if (agreement < o.min_depth_agreement) {
    reason = "the refined hypothesis' depth agrees with the frame on only " +
             std::to_string(static_cast<int>(100.0 * agreement)) + " % of the pixels (minimum " +
             std::to_string(static_cast<int>(100.0 * o.min_depth_agreement)) + " %)";
    return false;
  }
  const double silhouette = silhouetteAgreement(tracker.lastPinholeRawDepth(), rendered, o.silhouette_offset_px,
                                                o.silhouette_tolerance_m);
  last_silhouette_agreement = silhouette;
  if (silhouette < o.min_silhouette_agreement) {
    reason = "the refined hypothesis' silhouette is in the frame on only " +
             std::to_string(static_cast<int>(100.0 * silhouette)) + " % of its length (minimum " +
             std::to_string(static_cast<int>(100.0 * o.min_silhouette_agreement)) + " %)";
    return false;
  }
  return true;
}

std::vector<TemplateHypothesis>
GlobalPoseSearch::Impl::templateCandidates(GlobalPoseSearchResult& result, std::string& reason)
{
  const GlobalPoseSearchOptions& o = options;
  const DepthPyramidLevel& level = raw_pyramid.level(2);
  TemplateFrame frame;
  frame.maps = &level.maps;
  frame.fx = static_cast<float>(level.intrinsics.fx), frame.fy = static_cast<float>(level.intrinsics.fy);
  frame.cx = static_cast<float>(level.intrinsics.cx), frame.cy = static_cast<float>(level.intrinsics.cy);
  frame.width = level.maps.width, frame.height = level.maps.height;

  // Seeds: a grid of valid pixels, its spacing a fraction of the model's projected diameter at the median depth.
  std::vector<float> depths;
  for (const float z : level.maps.z_m)
    if (std::isfinite(z))
      depths.push_back(z);
  if (depths.empty()) {
    reason = "the frame has no valid depth";
    return {};
  }
  std::nth_element(depths.begin(), depths.begin() + depths.size() / 2, depths.end());
  const double median_depth_m = depths[depths.size() / 2];
  const double projected_diameter_px = frame.fx * diameter_m / std::max(median_depth_m, 1e-3);
  std::vector<Eigen::Vector3f> seeds;
  for (int spacing = std::max(1, static_cast<int>(std::lround(o.template_seed_spacing * projected_diameter_px)));;
       ++spacing) {
    seeds.clear();
    for (int v = spacing / 2; v < frame.height; v += spacing)
      for (int u = spacing / 2; u < frame.width; u += spacing) {
        const int pixel = v * frame.width + u;
        if (std::isfinite(level.maps.z_m[pixel]))
          seeds.emplace_back(level.maps.x_m[pixel], level.maps.y_m[pixel], level.maps.z_m[pixel]);
      }
    if (static_cast<int>(seeds.size()) <= o.template_max_seeds)
      break;
  }
  result.seeds = static_cast<int>(seeds.size());

  // Every view x roll on every seed, its centroid on the seed and its line of sight along the seed's ray (so that an
  // object off the image centre shows the side the view rendered), scored by its first points.
  const float loose_m = static_cast<float>(0.15 * diameter_m);
  const float fine_m = static_cast<float>(std::max(0.03 * diameter_m, 0.01));
  const int num_rotations = static_cast<int>(view_rotations.size());
  const long long num_hypotheses = static_cast<long long>(seeds.size()) * num_rotations;
  result.hypotheses_scored = num_hypotheses;
  std::vector<float> prescores(static_cast<std::size_t>(num_hypotheses));
  std::vector<Eigen::Matrix3f> ray_rotations(seeds.size());
  for (std::size_t i = 0; i < seeds.size(); ++i)
    ray_rotations[i] = Eigen::Quaternionf::FromTwoVectors(Eigen::Vector3f::UnitZ(), seeds[i]).toRotationMatrix();
  const int rolls = o.template_rolls;
#pragma omp parallel for schedule(dynamic, 64) num_threads(std::max(1, num_threads))
  for (long long index = 0; index < num_hypotheses; ++index) {
    const std::size_t seed = static_cast<std::size_t>(index / num_rotations);
    const int rotation_index = static_cast<int>(index % num_rotations);
    const ViewTemplate& view = views[rotation_index / rolls];
    const Eigen::Matrix3f rotation = ray_rotations[seed] * view_rotations[rotation_index];
    const Eigen::Vector3f translation = seeds[seed] - rotation * view.centroid_model;
    prescores[static_cast<std::size_t>(index)] =
        scoreHypothesis(frame, view, rotation, translation, o.template_prescore_points, loose_m, loose_m);
  }

  // The best of them aligned by the sparse ICP and scored again, finely, on all their points: the best rotations of
  // every seed, not the best hypotheses overall, which the planes of a background fill (the seeds on the object
  // would get none).
  const std::size_t per_seed = std::max<std::size_t>(
      1, static_cast<std::size_t>(o.template_icp_hypotheses) / std::max<std::size_t>(1, seeds.size()));
  std::vector<long long> order;
  order.reserve(per_seed * seeds.size());
  std::vector<long long> of_seed(static_cast<std::size_t>(num_rotations));
  const auto by_prescore = [&prescores](long long a, long long b) {
    const float sa = prescores[static_cast<std::size_t>(a)], sb = prescores[static_cast<std::size_t>(b)];
    return sa != sb ? sa > sb : a < b; // ties by index: the same frame gives the same candidates
  };
  for (std::size_t seed = 0; seed < seeds.size(); ++seed) {
    for (int r = 0; r < num_rotations; ++r)
      of_seed[static_cast<std::size_t>(r)] = static_cast<long long>(seed) * num_rotations + r;
    const std::size_t take = std::min(per_seed, of_seed.size());
    std::partial_sort(of_seed.begin(), of_seed.begin() + static_cast<std::ptrdiff_t>(take), of_seed.end(),
                      by_prescore);
    order.insert(order.end(), of_seed.begin(), of_seed.begin() + static_cast<std::ptrdiff_t>(take));
  }
  const std::size_t keep = order.size();
  std::vector<TemplateHypothesis> aligned(keep);
#pragma omp parallel for schedule(dynamic, 8) num_threads(std::max(1, num_threads))
  for (long long k = 0; k < static_cast<long long>(keep); ++k) {
    const long long index = order[static_cast<std::size_t>(k)];
    const std::size_t seed = static_cast<std::size_t>(index / num_rotations);
    const int rotation_index = static_cast<int>(index % num_rotations);
    TemplateHypothesis& h = aligned[static_cast<std::size_t>(k)];
    h.view = rotation_index / rolls;
    const ViewTemplate& view = views[h.view];
    h.rotation = ray_rotations[seed] * view_rotations[rotation_index];
    h.translation_m = seeds[seed] - h.rotation * view.centroid_model;
    alignHypothesis(frame, view, o.template_icp_iterations, loose_m, fine_m, h);
    h.score = scoreHypothesis(frame, view, h.rotation, h.translation_m, static_cast<int>(view.points_model.size()),
                              fine_m, loose_m);
  }
  std::stable_sort(aligned.begin(), aligned.end(),
                   [](const TemplateHypothesis& a, const TemplateHypothesis& b) { return a.score > b.score; });

  // Distinct candidates: the sparse ICP pulls neighbouring hypotheses onto one pose; keep the best of each.
  std::vector<TemplateHypothesis> distinct_hypotheses;
  for (const TemplateHypothesis& h : aligned) {
    if (static_cast<int>(distinct_hypotheses.size()) >= o.template_ranked_candidates || !(h.score > 0.0f))
      break;
    bool distinct = true;
    for (const TemplateHypothesis& c : distinct_hypotheses)
      distinct = distinct && ((c.translation_m - h.translation_m).norm() > 0.1 * diameter_m ||
                              angleBetweenDeg(c.rotation, h.rotation) > 20.0f);
    if (distinct)
      distinct_hypotheses.push_back(h);
  }
  // Ranked again by the whole rendered surface at level 2: a few sparse points of a flat view agree with any plane
  // of the background (the castle seen from below fits the table), the model's whole render does not.
  for (TemplateHypothesis& h : distinct_hypotheses) {
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    pose.linear() = h.rotation.cast<double>();
    pose.translation() = h.translation_m.cast<double>();
    coarse_renderer->render(pose, coarse_rendered);
    const RenderComparison c = compareWithRender(level.depth, coarse_rendered, fine_m, loose_m);
    h.score = c.on_model > 0 ? static_cast<float>(c.agreement() - c.fraction(c.beyond)) : -1.0f;
  }
  std::stable_sort(distinct_hypotheses.begin(), distinct_hypotheses.end(),
                   [](const TemplateHypothesis& a, const TemplateHypothesis& b) { return a.score > b.score; });
  std::vector<TemplateHypothesis> candidates;
  for (const TemplateHypothesis& h : distinct_hypotheses)
    if (static_cast<int>(candidates.size()) < o.template_candidates && h.score > 0.0f)
      candidates.push_back(h);
  if (candidates.empty())
    reason = "no view of the model agrees with the frame anywhere";
  return candidates;
}

GlobalPoseSearch::GlobalPoseSearch(const TriangleMesh& model, const CameraIntrinsics& intrinsics,
                                   const TrackerOptions& tracker_options, const GlobalPoseSearchOptions& options)
{
  checkOptions(options);
  intrinsics.validate("GlobalPoseSearch");
  Eigen::Vector3f min_m, max_m;
  if (model.empty() || !model.bounds(min_m, max_m))
    throw std::invalid_argument("GlobalPoseSearch: the model has no triangles");
  const double diameter_m = (max_m - min_m).cast<double>().norm();
  if (!(diameter_m > 1e-4 && std::isfinite(diameter_m)))
    throw std::invalid_argument("GlobalPoseSearch: the model's extent is degenerate or not finite");
  impl_.reset(new Impl(model, intrinsics, tracker_options, options));
  Impl& s = *impl_;
  s.diameter_m = diameter_m;
  s.voxel_m = options.voxel_fraction_of_diameter * diameter_m;

  // The raw frame's points and normals as the tracker makes them (its smoothing): FPFH at level 1 (the voxel is
  // coarser than a level-1 pixel for any object a camera can track, and level 1 costs a quarter of full
  // resolution), the view templates at level 2 (the sparse ICP's basin is the coarse level's).
  s.raw_pyramid_options = DepthPyramidOptions::forRawDepth();
  const bool templates = options.method == GlobalPoseSearchMethod::view_templates;
  s.raw_pyramid_options.num_levels = templates ? 3 : 2;
  s.raw_pyramid_options.normals.smoothing_radius_px = tracker_options.raw_normal_smoothing_px;
  s.raw_pyramid_options.build_point_clouds = false;

  // Offline views: the model alone, from a sphere of directions, at a distance where it fills most of the image.
  const Eigen::Vector3d centre = 0.5 * (min_m + max_m).cast<double>();
  const double radius_m = 0.5 * diameter_m;
  const double half_fov_rad = std::atan(std::min(0.5 * intrinsics.width / intrinsics.fx, 0.5 * intrinsics.height /
                                                                                              intrinsics.fy));
  const double distance_m = std::max(1.1 * radius_m / std::sin(half_fov_rad), radius_m + 0.05);
  DepthRenderer renderer(DepthRendererBackend::SOFTWARE);
  renderer.setModel(model);
  renderer.setIntrinsics(intrinsics);
  DepthPyramidOptions view_options = DepthPyramidOptions::forRenderedDepth();
  view_options.num_levels = 2;
  view_options.build_point_clouds = false;
  DepthPyramid view_pyramid;
  DepthFrame view_depth;
  const int num_views = templates ? options.template_directions : options.num_model_views;
  Cloud::Ptr views(new Cloud);
  for (const Eigen::Vector3d& direction : sphereDirections(num_views)) {
    const Eigen::Isometry3d camera_from_model = lookAt(centre, direction, distance_m);
    renderer.render(camera_from_model, view_depth);
    view_pyramid.build(view_depth, intrinsics, view_options);
    if (!templates) {
      appendPoints(view_pyramid.level(1).maps, camera_from_model.inverse().cast<float>(), *views);
      continue;
    }
    Cloud view_points;
    appendPoints(view_pyramid.level(1).maps, camera_from_model.inverse().cast<float>(), view_points);
    ViewTemplate view = makeViewTemplate(view_points, options.template_points);
    // A view that shows one plane only (the castle's base seen from below) fits every plane of the background and
    // constrains three of the six degrees of freedom: it cannot be verified, so it makes no hypotheses. Its normals'
    // scatter has one eigenvalue near 1 and two near 0; a view of two faces at right angles has 0.5, 0.5, 0.
    Eigen::Matrix3f scatter = Eigen::Matrix3f::Zero();
    for (const Eigen::Vector3f& n : view.normals_model)
      scatter += n * n.transpose();
    scatter /= static_cast<float>(std::max<std::size_t>(1, view.normals_model.size()));
    const Eigen::Vector3f eigenvalues = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3f>(scatter).eigenvalues();
    if (eigenvalues(1) < options.template_min_normal_spread)
      continue;
    s.views.push_back(std::move(view));
    // The view's camera rolled about its line of sight: camera_from_model rotations Rz(roll) * R_view.
    for (int r = 0; r < options.template_rolls; ++r) {
      const float roll_rad = static_cast<float>(2.0 * M_PI * r / options.template_rolls);
      s.view_rotations.push_back(Eigen::AngleAxisf(roll_rad, Eigen::Vector3f::UnitZ()).toRotationMatrix() *
                                 camera_from_model.linear().cast<float>());
    }
  }
  if (templates) {
    s.coarse_renderer = std::make_unique<DepthRenderer>(DepthRendererBackend::SOFTWARE);
    s.coarse_renderer->setModel(model);
    s.coarse_renderer->setIntrinsics(intrinsics.scaledToLevel(2));
    std::size_t fewest = std::numeric_limits<std::size_t>::max();
    for (const ViewTemplate& view : s.views)
      fewest = std::min(fewest, view.points_model.size());
    if (s.views.empty())
      throw std::invalid_argument("GlobalPoseSearch: every view of the model shows one plane only; a flat model's "
                                  "pose cannot be found from depth");
    if (fewest < 12)
      throw std::invalid_argument("GlobalPoseSearch: a view of the model gave only " + std::to_string(fewest) +
                                  " points; is the model tiny or the camera's image too small?");
    return;
  }
  s.model_cloud = voxelize(views, s.voxel_m);
  s.model_features = describe(s.model_cloud, options.feature_radius_voxels * s.voxel_m, s.num_threads);
  if (s.model_cloud->size() < 10)
    throw std::invalid_argument("GlobalPoseSearch: the model's views gave only " +
                                std::to_string(s.model_cloud->size()) +
                                " descriptor points; is the model tiny or the camera's image too small?");
}

GlobalPoseSearch::~GlobalPoseSearch() = default;

std::optional<Eigen::Isometry3d>
GlobalPoseSearch::findPose(const DepthFrame& raw_depth)
{
  const GlobalPoseSearchResult result = search(raw_depth);
  return result.found ? std::optional<Eigen::Isometry3d>(result.camera_from_model) : std::nullopt;
}

int
GlobalPoseSearch::modelDescriptorPoints() const
{
  if (impl_->model_cloud)
    return static_cast<int>(impl_->model_cloud->size());
  std::size_t points = 0;
  for (const ViewTemplate& view : impl_->views)
    points += view.points_model.size();
  return static_cast<int>(points);
}

double
GlobalPoseSearch::voxelSizeM() const
{
  return impl_->voxel_m;
}

GlobalPoseSearchResult
GlobalPoseSearch::search(const DepthFrame& raw_depth)
{
  const Clock::time_point start = Clock::now();
  Impl& s = *impl_;
  const GlobalPoseSearchOptions& o = s.options;
  GlobalPoseSearchResult result;
  auto finish = [&](const std::string& reason) {
    result.failure_reason = result.found ? std::string() : reason;
    result.time_ms = millisecondsSince(start);
    return result;
  };
  if (raw_depth.width != s.intrinsics.width || raw_depth.height != s.intrinsics.height)
    return finish("the frame is " + std::to_string(raw_depth.width) + "x" + std::to_string(raw_depth.height) +
                  " but the intrinsics are " + std::to_string(s.intrinsics.width) + "x" +
                  std::to_string(s.intrinsics.height));
  s.raw_pyramid.build(raw_depth, s.intrinsics, s.raw_pyramid_options);
  if (s.raw_pyramid.level(0).maps.num_valid_points == 0)
    return finish("the frame has no valid depth");
  std::string reason = "no attempt ran";

  if (o.method == GlobalPoseSearchMethod::view_templates) {
    const std::vector<TemplateHypothesis> candidates = s.templateCandidates(result, reason);
    double best_agreement = -1.0;
    for (const TemplateHypothesis& candidate : candidates) {
      if (result.attempts > 0 && millisecondsSince(start) > o.max_time_ms) {
        reason += " (gave up after " + std::to_string(result.attempts) + " candidates: time)";
        break;
      }
      ++result.attempts;
      Eigen::Isometry3d hypothesis = Eigen::Isometry3d::Identity();
      hypothesis.linear() = candidate.rotation.cast<double>();
      hypothesis.translation() = candidate.translation_m.cast<double>();
      const bool verified = s.refineAndVerify(raw_depth, hypothesis, result, reason);
      if (!result.found) {
        result.occluded_ratio = s.last_occluded_ratio;
        result.depth_agreement = s.last_depth_agreement;
        result.silhouette_agreement = s.last_silhouette_agreement;
      }
      if (verified && s.last_depth_agreement > best_agreement) {
        best_agreement = s.last_depth_agreement;
        result.found = true;
        result.camera_from_model = s.tracker.pose();
        result.depth_agreement = s.last_depth_agreement;
        result.silhouette_agreement = s.last_silhouette_agreement;
        result.occluded_ratio = s.last_occluded_ratio;
        result.model_inlier_ratio = s.report.model_inlier_ratio;
        result.free_space_violation_ratio = s.report.free_space_violation_ratio;
      }
      if (best_agreement >= o.template_accept_depth_agreement)
        break;
    }
    return finish(reason);
  }

  Cloud::Ptr frame_points(new Cloud);
  appendPoints(s.raw_pyramid.level(1).maps, Eigen::Isometry3f::Identity(), *frame_points);
  if (frame_points->empty())
    return finish("the frame has no valid depth");
  Cloud::Ptr frame_cloud = voxelize(frame_points, s.voxel_m);
  Features::Ptr frame_features = describe(frame_cloud, o.feature_radius_voxels * s.voxel_m, s.num_threads);
  result.frame_descriptor_points = static_cast<int>(frame_cloud->size());
  if (frame_cloud->size() < static_cast<std::size_t>(3 * o.ransac_samples))
    return finish("only " + std::to_string(frame_cloud->size()) + " descriptor points in the frame");

  pcl::SampleConsensusPrerejective<pcl::PointNormal, pcl::PointNormal, pcl::FPFHSignature33> ransac;
  ransac.setInputSource(s.model_cloud);
  ransac.setSourceFeatures(s.model_features);
  ransac.setInputTarget(frame_cloud);
  ransac.setTargetFeatures(frame_features);
  ransac.setMaximumIterations(o.ransac_iterations);
  ransac.setNumberOfSamples(o.ransac_samples);
  ransac.setCorrespondenceRandomness(o.correspondence_randomness);
  ransac.setSimilarityThreshold(o.similarity_threshold);
  ransac.setMaxCorrespondenceDistance(o.inlier_distance_voxels * s.voxel_m);
  ransac.setInlierFraction(o.inlier_fraction);

  Cloud aligned;
  for (int attempt = 0; attempt < o.max_attempts; ++attempt) {
    if (attempt > 0 && millisecondsSince(start) > o.max_time_ms) {
      reason += " (gave up after " + std::to_string(attempt) + " attempts: time)";
      break;
    }
    ++result.attempts;
    // PCL's prerejective RANSAC draws with std::rand(): seeded, the same frame gives the same hypotheses.
    std::srand(o.seed + static_cast<unsigned int>(attempt));
    ransac.align(aligned);
    if (!ransac.hasConverged()) {
      reason = "RANSAC found no hypothesis with " + std::to_string(static_cast<int>(100 * o.inlier_fraction)) +
               " % of the model's descriptor points as inliers";
      continue;
    }
    Eigen::Isometry3d hypothesis;
    hypothesis.matrix() = ransac.getFinalTransformation().cast<double>();
    const bool verified = s.refineAndVerify(raw_depth, hypothesis, result, reason);
    result.depth_agreement = s.last_depth_agreement;
    result.silhouette_agreement = s.last_silhouette_agreement;
    result.occluded_ratio = s.last_occluded_ratio;
    if (!verified)
      continue;
    result.found = true;
    result.camera_from_model = s.tracker.pose();
    result.model_inlier_ratio = s.report.model_inlier_ratio;
    result.free_space_violation_ratio = s.report.free_space_violation_ratio;
    break;
  }
  return finish(reason);
}

GlobalPoseSearchRelocalization::GlobalPoseSearchRelocalization(GlobalPoseSearch& search,
                                                               const RelocalizationTriggers& triggers)
    : search_(search)
    , triggers_(triggers)
{
  if (triggers_.after_uncertain_frames < 0)
    throw std::invalid_argument("GlobalPoseSearchRelocalization: after_uncertain_frames must be non-negative");
}

} // namespace cad_tracking
} // namespace pcl
