#include <pcl/cad_tracking/depth/depth_pyramid.h>
#include <pcl/cad_tracking/depth/point_normal_cloud.h>

namespace pcl {
namespace cad_tracking {

pcl::PointCloud<pcl::PointNormal>::Ptr
depthFrameToPointNormalCloud(const DepthFrame& depth, const CameraIntrinsics& intrinsics,
                             const NormalEstimationOptions& normals)
{
  intrinsics.validate("pcl::cad_tracking::depthFrameToPointNormalCloud");
  pcl::PointCloud<pcl::PointNormal>::Ptr cloud(new pcl::PointCloud<pcl::PointNormal>);
  backProjectDepth(depth, intrinsics, *cloud); // checks the frame's size against the intrinsics
  OrganizedNormalEstimation estimation;
  estimation.setOptions(normals);
  estimation.compute(*cloud);
  return cloud;
}

} // namespace cad_tracking
} // namespace pcl
