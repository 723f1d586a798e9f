#include <pcl/cad_tracking/depth/normal_estimation.h>

#include <pcl/features/integral_image_normal.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace pcl {
namespace cad_tracking {

namespace {

using Cloud = pcl::PointCloud<pcl::PointNormal>;

/** PCL's estimator without the search structure that pcl::Feature builds on every new input: the integral-image
 * method never queries it, and building an OrganizedNeighbor fits a projection matrix to the cloud each time. */
class IntegralImageNormals : public pcl::IntegralImageNormalEstimation<pcl::PointNormal, pcl::Normal>
{
protected:
  bool initCompute() override
  {
    const PointCloudIn::ConstPtr& input = getInputCloud();
    if (!input || !input->isOrganized())
      return false;
    return pcl::PCLBase<pcl::PointNormal>::initCompute();
  }
};

void
setNaNNormal(pcl::PointNormal& point)
{
  const float nan = std::numeric_limits<float>::quiet_NaN();
  point.normal_x = point.normal_y = point.normal_z = nan;
  point.curvature = nan;
}

void
checkOrganized(const Cloud& cloud, const char* function)
{
  if (static_cast<std::size_t>(cloud.width) * cloud.height != cloud.size())
    throw std::invalid_argument(std::string(function) + ": cloud is " + std::to_string(cloud.width) + " x " +
                                std::to_string(cloud.height) + " but holds " + std::to_string(cloud.size()) +
                                " points");
}

} // namespace

const char*
toString(NormalEstimationMethod method)
{
  switch (method) {
  case NormalEstimationMethod::CROSS_PRODUCT:
    return "cross product (central differences)";
  case NormalEstimationMethod::INTEGRAL_IMAGE_COVARIANCE:
    return "integral image, covariance matrix";
  case NormalEstimationMethod::INTEGRAL_IMAGE_AVERAGE_3D_GRADIENT:
    return "integral image, average 3D gradient";
  }
  return "unknown";
}

namespace {

/** The kernel's view of an organized cloud: reads points, writes normals and curvature. */
class CloudAccess
{
public:
  explicit CloudAccess(Cloud& cloud)
      : points_(cloud.points.data())
  {}
  Eigen::Vector3f point(std::size_t i) const
  {
    return points_[i].getVector3fMap();
  }
  float z(std::size_t i) const
  {
    return points_[i].z;
  }
  void setNormal(std::size_t i, const Eigen::Vector3f& normal) const
  {
    points_[i].getNormalVector3fMap() = normal;
    points_[i].curvature = std::numeric_limits<float>::quiet_NaN();
  }
  void setNoNormal(std::size_t i) const
  {
    setNaNNormal(points_[i]);
  }

private:
  pcl::PointNormal* points_;
};

/** The kernel's view of a VertexNormalMap: reads the vertex planes, writes the normal planes. */
class MapAccess
{
public:
  explicit MapAccess(VertexNormalMap& map)
      : x_(map.x_m.data())
      , y_(map.y_m.data())
      , z_(map.z_m.data())
      , nx_(map.normal_x.data())
      , ny_(map.normal_y.data())
      , nz_(map.normal_z.data())
  {}
  Eigen::Vector3f point(std::size_t i) const
  {
    return {x_[i], y_[i], z_[i]};
  }
  float z(std::size_t i) const
  {
    return z_[i];
  }
  void setNormal(std::size_t i, const Eigen::Vector3f& normal) const
  {
    nx_[i] = normal.x();
    ny_[i] = normal.y();
    nz_[i] = normal.z();
  }
  void setNoNormal(std::size_t i) const
  {
    nx_[i] = ny_[i] = nz_[i] = std::numeric_limits<float>::quiet_NaN();
  }

private:
  const float *x_, *y_, *z_;
  float *nx_, *ny_, *nz_;
};

/** Whether the angle between a and b exceeds acos(min_cosine): a . b < min_cosine |a| |b|, compared through squares
 * (with the sign of a . b) to spare the two square roots per test on every pixel. */
inline bool
turnsMoreThan(const Eigen::Vector3f& a, const Eigen::Vector3f& b, float min_cosine, float squared_min_cosine)
{
  const float dot = a.dot(b);
  const float squared_lengths = a.squaredNorm() * b.squaredNorm();
  if (min_cosine >= 0.0f)
    return dot < 0.0f || dot * dot < squared_min_cosine * squared_lengths;
  return dot < 0.0f && dot * dot > squared_min_cosine * squared_lengths;
}

/** The CROSS_PRODUCT method, one implementation for both storage layouts (the same float operations, hence the same
 * normals). Rows are independent, so they run in parallel when OpenMP is there. */
template <typename Access>
void
crossProductNormals(const Access& access, int width, int height, float max_depth_jump_ratio, float max_crease_angle_deg)
{
  const float min_crease_cosine = std::cos(max_crease_angle_deg * static_cast<float>(M_PI) / 180.0f);
  // 180 degrees turns the test off (its four square roots are most of the method's cost).
  const bool test_creases = max_crease_angle_deg < 180.0f;
  const float squared_min_crease_cosine = min_crease_cosine * min_crease_cosine;
  const std::size_t stride = static_cast<std::size_t>(width);
#ifdef _OPENMP
#pragma omp parallel for schedule(static) if (static_cast <std::size_t>(width) * static_cast <std::size_t>(height) >   \
                                              20000)
#endif
  for (int v = 0; v < height; ++v) {
    const std::size_t row = static_cast<std::size_t>(v) * stride;
    for (int u = 0; u < width; ++u) {
      const std::size_t i = row + static_cast<std::size_t>(u);
      const float centre_z = access.z(i);
      // Central differences need all four neighbours; the image border has no normal rather than a one-sided one.
      if (u == 0 || v == 0 || u + 1 == width || v + 1 == height || !std::isfinite(centre_z)) {
        access.setNoNormal(i);
        continue;
      }
      // A NaN neighbour fails the comparison too, so one test rejects missing pixels and silhouettes alike.
      const float max_jump_m = max_depth_jump_ratio * centre_z;
      if (!(std::abs(access.z(i - 1) - centre_z) <= max_jump_m && std::abs(access.z(i + 1) - centre_z) <= max_jump_m &&
            std::abs(access.z(i - stride) - centre_z) <= max_jump_m &&
            std::abs(access.z(i + stride) - centre_z) <= max_jump_m)) {
        access.setNoNormal(i);
        continue;
      }
      const Eigen::Vector3f centre = access.point(i);
      // A pixel next to a crease mixes both faces into its central differences: its normal is a blend, wrong by up to
      // half the crease angle, and it would bias point-to-plane ICP along every edge of a CAD model. The one-sided
      // differences on either side turn by the crease angle there, and by a fraction of a degree on smooth surfaces.
      const Eigen::Vector3f back_u = centre - access.point(i - 1);
      const Eigen::Vector3f ahead_u = access.point(i + 1) - centre;
      const Eigen::Vector3f back_v = centre - access.point(i - stride);
      const Eigen::Vector3f ahead_v = access.point(i + stride) - centre;
      if (test_creases && (turnsMoreThan(back_u, ahead_u, min_crease_cosine, squared_min_crease_cosine) ||
                           turnsMoreThan(back_v, ahead_v, min_crease_cosine, squared_min_crease_cosine))) {
        access.setNoNormal(i);
        continue;
      }
      const Eigen::Vector3f d_du = back_u + ahead_u;
      const Eigen::Vector3f d_dv = back_v + ahead_v;
      // With x right, y down and z forward, d/dv x d/du points back at the camera for every visible surface.
      Eigen::Vector3f normal = d_dv.cross(d_du);
      const float norm = normal.norm();
      if (!(norm > 0.0f)) {
        access.setNoNormal(i);
        continue;
      }
      normal /= norm;
      if (normal.dot(centre) > 0.0f)
        normal = -normal;
      access.setNormal(i, normal);
    }
  }
}

} // namespace

void
computeCrossProductNormals(pcl::PointCloud<pcl::PointNormal>& cloud_camera, float max_depth_jump_ratio,
                           float max_crease_angle_deg)
{
  checkOrganized(cloud_camera, "computeCrossProductNormals");
  crossProductNormals(CloudAccess(cloud_camera), static_cast<int>(cloud_camera.width),
                      static_cast<int>(cloud_camera.height), max_depth_jump_ratio, max_crease_angle_deg);
}

void
computeCrossProductNormals(VertexNormalMap& map, float max_depth_jump_ratio, float max_crease_angle_deg)
{
  if (map.x_m.size() != map.size() || map.y_m.size() != map.size() || map.z_m.size() != map.size() ||
      map.normal_x.size() != map.size() || map.normal_y.size() != map.size() || map.normal_z.size() != map.size())
    throw std::invalid_argument("computeCrossProductNormals: a plane of the " + std::to_string(map.width) + " x " +
                                std::to_string(map.height) + " vertex/normal map has the wrong size");
  crossProductNormals(MapAccess(map), map.width, map.height, max_depth_jump_ratio, max_crease_angle_deg);
}

/** PCL's IntegralImage2D updates its width only when an input is larger than every earlier one, and allocates its
 * second-order sums only if the first input already needed them: one estimator fed the levels of a pyramid reads
 * out of bounds at the second level. One estimator per image size and method keeps PCL's buffers valid and reused. */
struct IntegralImageEntry
{
  std::uint32_t width = 0;
  std::uint32_t height = 0;
  std::unique_ptr<IntegralImageNormals> estimator;
};

struct OrganizedNormalEstimation::Impl
{
  NormalEstimationOptions options;
  std::vector<IntegralImageEntry> integral_images; // for the current method; a pyramid needs one per level
  pcl::PointCloud<pcl::Normal> normals;            // PCL writes into a separate cloud; reused between calls

  void configure(IntegralImageNormals& estimator) const
  {
    estimator.setNormalEstimationMethod(options.method == NormalEstimationMethod::INTEGRAL_IMAGE_COVARIANCE
                                            ? IntegralImageNormals::COVARIANCE_MATRIX
                                            : IntegralImageNormals::AVERAGE_3D_GRADIENT);
    estimator.setMaxDepthChangeFactor(options.integral_image_max_depth_change_factor);
    estimator.setDepthDependentSmoothing(options.integral_image_depth_dependent_smoothing);
    // Mirroring invents a surface beyond the image border; no normal there is the honest answer.
    estimator.setBorderPolicy(IntegralImageNormals::BORDER_POLICY_IGNORE);
    // The camera sits at the origin of the camera-frame cloud.
    estimator.setViewPoint(0.0f, 0.0f, 0.0f);
  }

  IntegralImageNormals& estimatorFor(std::uint32_t width, std::uint32_t height)
  {
    for (IntegralImageEntry& entry : integral_images)
      if (entry.width == width && entry.height == height)
        return *entry.estimator;
    // Bounded: a stream of ever new sizes must not grow the cache without limit.
    constexpr std::size_t max_entries = 8;
    if (integral_images.size() >= max_entries)
      integral_images.erase(integral_images.begin());
    IntegralImageEntry entry;
    entry.width = width;
    entry.height = height;
    entry.estimator = std::make_unique<IntegralImageNormals>();
    configure(*entry.estimator);
    integral_images.push_back(std::move(entry));
    return *integral_images.back().estimator;
  }
};

OrganizedNormalEstimation::OrganizedNormalEstimation()
    : impl_(std::make_unique<Impl>())
{}

OrganizedNormalEstimation::~OrganizedNormalEstimation() = default;

void
OrganizedNormalEstimation::setOptions(const NormalEstimationOptions& options)
{
  if (!(options.max_depth_jump_ratio > 0.0f))
    throw std::invalid_argument("OrganizedNormalEstimation: max_depth_jump_ratio must be positive");
  if (!(options.integral_image_smoothing_px >= 3.0f))
    throw std::invalid_argument("OrganizedNormalEstimation: integral_image_smoothing_px must be at least 3");
  if (!(options.integral_image_max_depth_change_factor > 0.0f))
    throw std::invalid_argument("OrganizedNormalEstimation: integral_image_max_depth_change_factor must be positive");
  // A new method needs new PCL estimators (see IntegralImageEntry); the same one is only reconfigured, so that
  // calling this every frame, as DepthPyramid::build() does, costs nothing.
  if (options.method != impl_->options.method)
    impl_->integral_images.clear();
  impl_->options = options;
  for (IntegralImageEntry& entry : impl_->integral_images)
    impl_->configure(*entry.estimator);
}

const NormalEstimationOptions&
OrganizedNormalEstimation::getOptions() const
{
  return impl_->options;
}

void
OrganizedNormalEstimation::compute(pcl::PointCloud<pcl::PointNormal>& cloud_camera, int pyramid_level)
{
  checkOrganized(cloud_camera, "OrganizedNormalEstimation::compute");
  const NormalEstimationOptions& options = impl_->options;
  if (options.method == NormalEstimationMethod::CROSS_PRODUCT) {
    computeCrossProductNormals(cloud_camera, options.max_depth_jump_ratio, options.max_crease_angle_deg);
    return;
  }

  const float smoothing_px =
      std::max(3.0f, options.integral_image_smoothing_px / static_cast<float>(1 << std::clamp(pyramid_level, 0, 15)));
  // PCL needs a window and its border inside the image; a smaller cloud simply has no normals.
  if (cloud_camera.height < 2 ||
      2 * static_cast<std::uint32_t>(smoothing_px) + 1 > std::min(cloud_camera.width, cloud_camera.height)) {
    for (pcl::PointNormal& point : cloud_camera)
      setNaNNormal(point);
    return;
  }

  IntegralImageNormals& estimator = impl_->estimatorFor(cloud_camera.width, cloud_camera.height);
  estimator.setNormalSmoothingSize(smoothing_px);
  // Non-owning: the aliasing constructor with an empty owner allocates no control block. PCL keeps the pointer after
  // the call but dereferences it only inside compute(), and every compute() sets it anew first.
  const pcl::PointCloud<pcl::PointNormal>::ConstPtr input(std::shared_ptr<void>(), &cloud_camera);
  estimator.setInputCloud(input);
  estimator.compute(impl_->normals);
  const pcl::PointCloud<pcl::Normal>& normals = impl_->normals;
  if (normals.size() != cloud_camera.size()) {
    for (pcl::PointNormal& point : cloud_camera)
      setNaNNormal(point);
    return;
  }
  for (std::size_t i = 0; i < cloud_camera.size(); ++i) {
    pcl::PointNormal& point = cloud_camera[i];
    const pcl::Normal& normal = normals[i];
    if (!std::isfinite(point.z) || !std::isfinite(normal.normal_x)) {
      setNaNNormal(point);
      continue;
    }
    point.getNormalVector3fMap() = normal.getNormalVector3fMap();
    point.curvature = normal.curvature;
  }
}

} // namespace cad_tracking
} // namespace pcl
