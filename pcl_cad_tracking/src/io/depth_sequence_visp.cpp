// ViSP's two mbt-depth sequences as DepthSequences: Castle-simu (a wrapper of CastleSimuDataset, which holds its
// facts) and castel (real Intel SR300 frames; its facts are here, their sources in datasets/README.md).

#include <pcl/cad_tracking/io/depth_frame_io.h>
#include <pcl/cad_tracking/io/depth_sequence.h>
#include <pcl/cad_tracking/common/input_error.h>
#include <pcl/cad_tracking/io/visp_castle_simu.h>

#include "../common/text_parsing.h"

#include <cstdio>
#include <filesystem>

namespace pcl {
namespace cad_tracking {

namespace {

/** Neither ViSP sequence states its frame rate; 30 Hz is the SR300's usual depth rate and only labels the frames. */
constexpr double kNominalFramesPerSecond = 30.0;

class CastleSimuSequence : public DepthSequence
{
public:
  explicit CastleSimuSequence(const std::string& root)
      : dataset_(root)
      , intrinsics_(dataset_.depthIntrinsics())
      , initial_camera_from_model_(dataset_.depthCameraFromModel(0))
  {}

  std::string name() const override
  {
    return "castle-simu";
  }
  int size() const override
  {
    return dataset_.numFrames();
  }
  CameraIntrinsics intrinsics() const override
  {
    return intrinsics_;
  }
  std::optional<Eigen::Isometry3d> initialCameraFromModel() const override
  {
    return initial_camera_from_model_;
  }
  bool hasGroundTruth() const override
  {
    return true;
  }
  std::vector<CadModelPart> modelParts() const override
  {
    return dataset_.modelParts();
  }

protected:
  SequenceFrame loadFrame(int index) const override
  {
    SequenceFrame frame = loadFrameHeader(index);
    frame.depth = dataset_.loadDepth(index);
    return frame;
  }
  SequenceFrame loadFrameHeader(int index) const override
  {
    SequenceFrame frame;
    frame.index = index;
    frame.timestamp_s = index / kNominalFramesPerSecond;
    frame.path = dataset_.depthPath(index);
    frame.ground_truth_camera_from_model = dataset_.depthCameraFromModel(index);
    return frame;
  }

private:
  CastleSimuDataset dataset_;
  CameraIntrinsics intrinsics_;
  Eigen::Isometry3d initial_camera_from_model_;
};

// castel. The intrinsics are the issue's; ViSP's chateau_depth.xml and its castel example
// (example/tracking/mbtGenericTrackingDepth.cpp) give the same numbers to within 1-3 float ulps (at most 9.2e-5 px).
// The distortion coefficients and the initial depth-camera pose are the example's, which hard-codes the SR300's
// depth calibration as librealsense reported it.
constexpr double kCastelDepthScaleMPerUnit = 0.000124986647;
constexpr int kCastelWidthPx = 640;
constexpr int kCastelHeightPx = 480;
constexpr double kCastelFxPx = 476.0536499;
constexpr double kCastelFyPx = 476.0535889;
constexpr double kCastelCxPx = 311.4845581;
constexpr double kCastelCyPx = 246.2832184;

} // namespace

SensorDistortion
vispCastelSensorDistortion()
{
  SensorDistortion distortion;
  distortion.coefficients.k1 = 0.165056542;
  distortion.coefficients.k2 = -0.0508309528;
  distortion.coefficients.p1 = 0.00435937941;
  distortion.coefficients.p2 = 0.00541406544;
  distortion.coefficients.k3 = 0.250085592;
  distortion.direction = DistortionDirection::distorted_to_undistorted;
  return distortion;
}

namespace {

Eigen::Isometry3d
castelInitialDepthCameraFromModel()
{
  const Eigen::Vector3d translation_m(0.04431452054, 0.09294637757, 0.3357760654);
  const Eigen::Vector3d theta_u_rad(-2.677922443, 0.121297639, -0.6028463357);
  Eigen::Isometry3d camera_from_model = Eigen::Isometry3d::Identity();
  camera_from_model.linear() = Eigen::AngleAxisd(theta_u_rad.norm(), theta_u_rad.normalized()).toRotationMatrix();
  camera_from_model.translation() = translation_m;
  return camera_from_model;
}

std::string
castelFrameName(int index)
{
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "depth_image_%04d.bin", index);
  return buffer;
}

class CastelSequence : public DepthSequence
{
public:
  explicit CastelSequence(const std::string& root)
      : root_(root)
      , frame_folder_(root + "/castel")
      , distortion_(vispCastelSensorDistortion())
  {
    namespace fs = std::filesystem;
    std::error_code error;
    if (!fs::is_directory(frame_folder_, error))
      throw InputError(frame_folder_, 0,
                       "not a directory; is the castel dataset installed (apt-get install visp-images-data)?");
    // Only depth_image_NNNN.bin counts; the folder also holds the colour frames image_NNNN.pgm.
    int highest = -1;
    for (const fs::directory_entry& entry : fs::directory_iterator(frame_folder_, error)) {
      const std::string file_name = entry.path().filename().string();
      const std::string prefix = "depth_image_";
      const std::string suffix = ".bin";
      if (file_name.size() <= prefix.size() + suffix.size() || file_name.compare(0, prefix.size(), prefix) != 0 ||
          file_name.compare(file_name.size() - suffix.size(), suffix.size(), suffix) != 0)
        continue;
      int number = 0;
      const std::string digits = file_name.substr(prefix.size(), file_name.size() - prefix.size() - suffix.size());
      // Names that castelFrameName() would not produce ("depth_image_1.bin") would never be loaded; skip them.
      if (detail::parseInt(digits, number) && number >= 0 && castelFrameName(number) == file_name)
        highest = std::max(highest, number);
    }
    if (highest < 0)
      throw InputError(frame_folder_, 0, "holds no depth_image_NNNN.bin frames");
    num_frames_ = highest + 1;

    intrinsics_.fx = kCastelFxPx;
    intrinsics_.fy = kCastelFyPx;
    intrinsics_.cx = kCastelCxPx;
    intrinsics_.cy = kCastelCyPx;
    intrinsics_.width = kCastelWidthPx;
    intrinsics_.height = kCastelHeightPx;
    intrinsics_.depth_scale_m_per_unit = kCastelDepthScaleMPerUnit;
    // CameraIntrinsics can only say "undistorted -> distorted"; the exact model stays in sensorDistortion().
    intrinsics_.distortion = fitForwardBrownConrady(distortion_, intrinsics_).forward;
  }

  std::string name() const override
  {
    return "castel";
  }
  int size() const override
  {
    return num_frames_;
  }
  CameraIntrinsics intrinsics() const override
  {
    return intrinsics_;
  }
  SensorDistortion sensorDistortion() const override
  {
    return distortion_;
  }
  std::optional<Eigen::Isometry3d> initialCameraFromModel() const override
  {
    return castelInitialDepthCameraFromModel();
  }
  bool hasGroundTruth() const override
  {
    return false;
  }
  std::vector<CadModelPart> modelParts() const override
  {
    CadModelPart castle;
    castle.path = root_ + "/chateau.cao"; // floor, tower, front door and slope via load()
    return {castle};
  }

protected:
  SequenceFrame loadFrame(int index) const override
  {
    SequenceFrame frame = loadFrameHeader(index);
    frame.depth = loadVispDepthBin(frame.path, kCastelDepthScaleMPerUnit);
    return frame;
  }
  SequenceFrame loadFrameHeader(int index) const override
  {
    SequenceFrame frame;
    frame.index = index;
    frame.timestamp_s = index / kNominalFramesPerSecond;
    frame.path = frame_folder_ + "/" + castelFrameName(index);
    return frame;
  }

private:
  std::string root_;
  std::string frame_folder_;
  SensorDistortion distortion_;
  CameraIntrinsics intrinsics_;
  int num_frames_ = 0;
};

} // namespace

std::unique_ptr<DepthSequence>
openCastleSimuSequence(const std::string& root)
{
  return std::make_unique<CastleSimuSequence>(root);
}

std::string
vispCastelDefaultRoot()
{
  return "/usr/share/visp-images-data/ViSP-images/mbt-depth/castel";
}

std::unique_ptr<DepthSequence>
openVispCastelSequence(const std::string& root)
{
  return std::make_unique<CastelSequence>(root);
}

} // namespace cad_tracking
} // namespace pcl
