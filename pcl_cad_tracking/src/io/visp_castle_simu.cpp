#include <pcl/cad_tracking/io/depth_frame_io.h>
#include <pcl/cad_tracking/common/input_error.h>
#include <pcl/cad_tracking/io/pose_io.h>
#include <pcl/cad_tracking/io/visp_castle_simu.h>

#include <boost/filesystem.hpp>

#include <cstdio>
#include <stdexcept>

namespace pcl {
namespace cad_tracking {

namespace {

constexpr double kCastleSimuDepthScaleMPerUnit = 0.000030518;
constexpr double kDepthCameraOffsetAlongColourXM = 0.05;

std::string
numbered(const char* pattern, int number)
{
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), pattern, number);
  return buffer;
}

} // namespace

std::string
CastleSimuDataset::defaultRoot()
{
  return "/usr/share/visp-images-data/ViSP-images/mbt-depth/Castle-simu";
}

CastleSimuDataset::CastleSimuDataset(const std::string& root)
    : root_(root)
{
  namespace fs = boost::filesystem;
  for (const char* folder : {"", "/Depth", "/CameraPose", "/Models"})
    if (!fs::is_directory(root_ + folder))
      throw InputError(root_ + folder, 0,
                       "not a directory; is the Castle-simu dataset installed (apt-get install visp-images-data)?");
  while (fs::exists(depthPath(num_frames_)) && fs::exists(posePath(num_frames_)))
    ++num_frames_;
  if (num_frames_ == 0)
    throw InputError(depthPath(0), 0, "missing: the dataset has no frames");
}

CameraIntrinsics
CastleSimuDataset::depthIntrinsics(double principal_point_shift_px) const
{
  CameraIntrinsics intrinsics;
  intrinsics.fx = 700.0;
  intrinsics.fy = 700.0;
  intrinsics.cx = 320.0 + principal_point_shift_px;
  intrinsics.cy = 240.0 + principal_point_shift_px;
  intrinsics.width = 640;
  intrinsics.height = 480;
  intrinsics.depth_scale_m_per_unit = kCastleSimuDepthScaleMPerUnit;
  return intrinsics;
}

std::vector<CadModelPart>
CastleSimuDataset::modelParts() const
{
  CadModelPart castle;
  castle.path = root_ + "/Models/chateau.cao";
  CadModelPart cube;
  cube.path = root_ + "/Models/cube.cao";
  Eigen::Matrix4d model_from_cube;
  model_from_cube << -1, 0, 0, -0.2, 0, 0, 1, 0.12, 0, 1, 0, -0.15, 0, 0, 0, 1;
  cube.model_from_part.matrix() = model_from_cube;
  return {castle, cube};
}

void
CastleSimuDataset::checkIndex(int index) const
{
  if (index < 0 || index >= num_frames_)
    throw std::out_of_range("CastleSimuDataset: frame " + std::to_string(index) + " is outside [0, " +
                            std::to_string(num_frames_) + ")");
}

std::string
CastleSimuDataset::depthPath(int index) const
{
  return root_ + "/Depth/" + numbered("Depth_%04d.bin", index + 1);
}

std::string
CastleSimuDataset::posePath(int index) const
{
  return root_ + "/CameraPose/" + numbered("Camera_%03d.txt", index + 1);
}

DepthFrame
CastleSimuDataset::loadDepth(int index) const
{
  checkIndex(index);
  return loadVispDepthBin(depthPath(index), kCastleSimuDepthScaleMPerUnit);
}

Eigen::Isometry3d
CastleSimuDataset::colourCameraFromModel(int index) const
{
  checkIndex(index);
  return loadPoseMatrixText(posePath(index));
}

Eigen::Isometry3d
CastleSimuDataset::depthCameraFromModel(int index) const
{
  return Eigen::Translation3d(-kDepthCameraOffsetAlongColourXM, 0.0, 0.0) * colourCameraFromModel(index);
}

} // namespace cad_tracking
} // namespace pcl
