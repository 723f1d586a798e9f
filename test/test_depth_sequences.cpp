#include <pcl/cad_tracking/camera/camera_intrinsics.h>
#include <pcl/cad_tracking/depth/depth_frame.h>
#include <pcl/cad_tracking/io/camera_intrinsics_io.h>
#include <pcl/cad_tracking/io/depth_frame_io.h>
#include <pcl/cad_tracking/io/depth_sequence.h>
#include <pcl/cad_tracking/common/input_error.h>
#include <pcl/cad_tracking/io/pose_io.h>
#include <pcl/cad_tracking/io/visp_castle_simu.h>
#include <pcl/cad_tracking/model/cad_model_io.h>

#include "test_support.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

using pcl::cad_tracking::BrownConradyDistortion;
using pcl::cad_tracking::CameraIntrinsics;
using pcl::cad_tracking::CastleSimuDataset;
using pcl::cad_tracking::DepthFrame;
using pcl::cad_tracking::DepthSequence;
using pcl::cad_tracking::DepthSequenceOptions;
using pcl::cad_tracking::DistortionDirection;
using pcl::cad_tracking::InputError;
using pcl::cad_tracking::IntrinsicsSource;
using pcl::cad_tracking::PcdFolderOptions;
using pcl::cad_tracking::SensorDistortion;
using pcl::cad_tracking::SequenceFrame;
using pcl::cad_tracking::TumSequenceOptions;
using pcl::cad_tracking::test::contains;
using pcl::cad_tracking::test::expectInputError;
using pcl::cad_tracking::test::ScratchDirectoryTest;

namespace {

const std::string visp_mbt_dir = std::string(PCL_CAD_TRACKING_VISP_DATA_DIR) + "/mbt-depth";
const std::string castle_simu_root = visp_mbt_dir + "/Castle-simu";
const std::string castel_root = visp_mbt_dir + "/castel";
const std::string pcd_fixture_dir = std::string(PCL_CAD_TRACKING_TEST_DATA_DIR) + "/sequences/pcd_natural_order";
const std::string camera_data_dir = std::string(PCL_CAD_TRACKING_TEST_DATA_DIR) + "/camera";

bool
exists(const std::string& path)
{
  return std::filesystem::exists(path);
}

double
rotationAngleRad(const Eigen::Matrix3d& rotation)
{
  return Eigen::AngleAxisd(rotation).angle();
}

/** Rodrigues' formula written out, independent of Eigen's AngleAxis: R = cos t I + sin t [k]x + (1 - cos t) k k^T. */
Eigen::Matrix3d
rodrigues(const Eigen::Vector3d& theta_u)
{
  const double theta = theta_u.norm();
  const Eigen::Vector3d k = theta_u / theta;
  Eigen::Matrix3d cross;
  cross << 0.0, -k.z(), k.y(), k.z(), 0.0, -k.x(), -k.y(), k.x(), 0.0;
  return std::cos(theta) * Eigen::Matrix3d::Identity() + std::sin(theta) * cross +
         (1.0 - std::cos(theta)) * k * k.transpose();
}

/** A frame of constant depth with one missing pixel at (0, 0). */
DepthFrame
constantFrame(int width, int height, float depth_m)
{
  DepthFrame frame(width, height);
  std::fill(frame.depth_m.begin(), frame.depth_m.end(), depth_m);
  frame.at(0, 0) = std::numeric_limits<float>::quiet_NaN();
  return frame;
}

CameraIntrinsics
toyIntrinsics(int width = 0, int height = 0)
{
  CameraIntrinsics intrinsics;
  intrinsics.fx = 2.0;
  intrinsics.fy = 2.0;
  intrinsics.cx = 1.5;
  intrinsics.cy = 1.0;
  intrinsics.width = width;
  intrinsics.height = height;
  return intrinsics;
}

} // namespace

// ---------------------------------------------------------------------------------------------------------------
// ViSP Castle-simu

TEST(CastleSimuSequence, WrapsTheDatasetFrameByFrame)
{
  if (!exists(castle_simu_root))
    GTEST_SKIP() << "visp-images-data is not installed";
  const auto sequence = pcl::cad_tracking::openCastleSimuSequence();
  const CastleSimuDataset dataset;
  EXPECT_EQ(sequence->name(), "castle-simu");
  ASSERT_EQ(sequence->size(), 40);
  EXPECT_TRUE(sequence->hasGroundTruth());

  const CameraIntrinsics intrinsics = sequence->intrinsics();
  EXPECT_EQ(intrinsics.fx, 700.0);
  EXPECT_EQ(intrinsics.fy, 700.0);
  EXPECT_EQ(intrinsics.cx, 319.5); // the generator's 320 with its +0.5 pixel centres, in our convention
  EXPECT_EQ(intrinsics.cy, 239.5);
  EXPECT_EQ(intrinsics.width, 640);
  EXPECT_EQ(intrinsics.height, 480);
  EXPECT_EQ(intrinsics.depth_scale_m_per_unit, 0.000030518);
  EXPECT_TRUE(intrinsics.distortion.isZero());
  EXPECT_EQ(sequence->sensorDistortion().direction, DistortionDirection::undistorted_to_distorted);

  ASSERT_TRUE(sequence->initialCameraFromModel().has_value());
  EXPECT_EQ(sequence->initialCameraFromModel()->matrix(), dataset.depthCameraFromModel(0).matrix());

  // Valid pixels of the first and last frames, counted from the raw files (48223 = 39055 + 9168 in the render check).
  const SequenceFrame first = sequence->frame(0);
  const SequenceFrame last = sequence->frame(39);
  EXPECT_EQ(first.depth.countValid(), 48223u);
  EXPECT_EQ(last.depth.countValid(), 90037u);
  EXPECT_EQ(first.path, dataset.depthPath(0));
  EXPECT_EQ(last.path, castle_simu_root + "/Depth/Depth_0040.bin");
  EXPECT_EQ(first.index, 0);
  EXPECT_EQ(last.index, 39);
  EXPECT_DOUBLE_EQ(first.timestamp_s, 0.0);
  EXPECT_DOUBLE_EQ(last.timestamp_s, 39.0 / 30.0);

  for (const int index : {0, 13, 39}) {
    const SequenceFrame frame = sequence->frame(index);
    ASSERT_TRUE(frame.ground_truth_camera_from_model.has_value()) << index;
    EXPECT_EQ(frame.ground_truth_camera_from_model->matrix(), dataset.depthCameraFromModel(index).matrix()) << index;
  }

  const auto parts = sequence->modelParts();
  const auto expected_parts = dataset.modelParts();
  ASSERT_EQ(parts.size(), expected_parts.size());
  for (std::size_t i = 0; i < parts.size(); ++i) {
    EXPECT_EQ(parts[i].path, expected_parts[i].path);
    EXPECT_EQ(parts[i].model_from_part.matrix(), expected_parts[i].model_from_part.matrix());
  }
  EXPECT_THROW(sequence->frame(40), std::out_of_range);
  EXPECT_THROW(sequence->frame(-1), std::out_of_range);
}

// ---------------------------------------------------------------------------------------------------------------
// ViSP castel

TEST(CastleSimuSequence, GivenIntrinsicsReplaceTheDatasetsOwnAndMustFitItsFrames)
{
  if (!exists(castle_simu_root))
    GTEST_SKIP() << "visp-images-data is not installed";
  pcl::cad_tracking::DepthSequenceOptions options;
  CameraIntrinsics given;
  given.fx = 650.0;
  given.fy = 651.0;
  given.cx = 320.0;
  given.cy = 240.0;
  options.intrinsics.intrinsics = given; // size 0 x 0: the frames give it
  const auto sequence = pcl::cad_tracking::openDepthSequence("castle-simu", options);
  const CameraIntrinsics k = sequence->intrinsics();
  EXPECT_EQ(k.fx, 650.0);
  EXPECT_EQ(k.fy, 651.0);
  EXPECT_EQ(k.cx, 320.0);
  EXPECT_EQ(k.width, 640);
  EXPECT_EQ(k.height, 480);
  EXPECT_EQ(k.depth_scale_m_per_unit, 0.000030518); // the dataset's, which decodes its frames
  EXPECT_EQ(sequence->size(), 40);
  EXPECT_EQ(sequence->frame(0).depth.countValid(), 48223u);
  EXPECT_TRUE(sequence->hasGroundTruth());

  // Another size is refused with both sizes named; a file and values together are refused.
  given.width = 320;
  given.height = 240;
  options.intrinsics.intrinsics = given;
  try {
    pcl::cad_tracking::openDepthSequence("castle-simu", options);
    ADD_FAILURE() << "320 x 240 intrinsics accepted for 640 x 480 frames";
  } catch (const std::invalid_argument& error) {
    EXPECT_NE(std::string(error.what()).find("320 x 240"), std::string::npos) << error.what();
    EXPECT_NE(std::string(error.what()).find("640 x 480"), std::string::npos) << error.what();
  }
  options.intrinsics.path = camera_data_dir + "/ros_camera_info.yaml";
  EXPECT_THROW(pcl::cad_tracking::openDepthSequence("castle-simu", options), std::invalid_argument);
  // A calibration file alone.
  options.intrinsics.intrinsics.reset();
  const auto from_file = pcl::cad_tracking::openDepthSequence("castle-simu", options);
  EXPECT_EQ(from_file->intrinsics().fx,
            pcl::cad_tracking::loadCameraIntrinsics(camera_data_dir + "/ros_camera_info.yaml").fx);
}

TEST(CastelSequence, SizeIntrinsicsAndFrames)
{
  if (!exists(castel_root))
    GTEST_SKIP() << "visp-images-data is not installed";
  // The frame folder holds 60 files: 30 depth_image_NNNN.bin and 30 image_NNNN.pgm; only the first kind counts.
  int files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(castel_root + "/castel"))
    files += entry.is_regular_file() ? 1 : 0;
  EXPECT_EQ(files, 60);

  const auto sequence = pcl::cad_tracking::openVispCastelSequence();
  EXPECT_EQ(sequence->name(), "castel");
  ASSERT_EQ(sequence->size(), 30);
  EXPECT_FALSE(sequence->hasGroundTruth());

  const CameraIntrinsics intrinsics = sequence->intrinsics();
  EXPECT_EQ(intrinsics.fx, 476.0536499);
  EXPECT_EQ(intrinsics.fy, 476.0535889);
  EXPECT_EQ(intrinsics.cx, 311.4845581);
  EXPECT_EQ(intrinsics.cy, 246.2832184);
  EXPECT_EQ(intrinsics.width, 640);
  EXPECT_EQ(intrinsics.height, 480);
  EXPECT_EQ(intrinsics.depth_scale_m_per_unit, 0.000124986647);

  // ViSP's own depth configuration differs by 1 to 3 float ulps, far below anything measurable.
  const CameraIntrinsics visp_xml = pcl::cad_tracking::loadVispCameraXml(castel_root + "/chateau_depth.xml", 640, 480);
  EXPECT_NEAR(visp_xml.fx, intrinsics.fx, 1e-4);
  EXPECT_NEAR(visp_xml.fy, intrinsics.fy, 1e-4);
  EXPECT_NEAR(visp_xml.cx, intrinsics.cx, 1e-4);
  EXPECT_NEAR(visp_xml.cy, intrinsics.cy, 1e-4);

  const SequenceFrame first = sequence->frame(0);
  const SequenceFrame last = sequence->frame(29);
  EXPECT_EQ(first.path, castel_root + "/castel/depth_image_0000.bin");
  EXPECT_EQ(last.path, castel_root + "/castel/depth_image_0029.bin");
  EXPECT_EQ(first.depth.countValid(), 173481u);
  EXPECT_EQ(last.depth.countValid(), 170606u);
  EXPECT_FALSE(first.ground_truth_camera_from_model.has_value());
  EXPECT_DOUBLE_EQ(last.timestamp_s, 29.0 / 30.0);
  // Raw range of frame 0: 1443 to 6564 units, i.e. 0.180 m to 0.820 m.
  float min_m = std::numeric_limits<float>::infinity();
  float max_m = 0.0f;
  for (const float depth : first.depth.depth_m)
    if (std::isfinite(depth)) {
      min_m = std::min(min_m, depth);
      max_m = std::max(max_m, depth);
    }
  EXPECT_NEAR(min_m, 1443 * 0.000124986647, 1e-6);
  EXPECT_NEAR(max_m, 6564 * 0.000124986647, 1e-6);

  const auto parts = sequence->modelParts();
  ASSERT_EQ(parts.size(), 1u);
  EXPECT_EQ(parts[0].path, castel_root + "/chateau.cao");
  EXPECT_EQ(parts[0].model_from_part.matrix(), Eigen::Matrix4d::Identity());
  EXPECT_FALSE(pcl::cad_tracking::loadCadModel(parts).triangles.empty());
}

TEST(CastelSequence, InitialPoseIsViSPsThetaUPose)
{
  if (!exists(castel_root))
    GTEST_SKIP() << "visp-images-data is not installed";
  const auto sequence = pcl::cad_tracking::openVispCastelSequence();
  ASSERT_TRUE(sequence->initialCameraFromModel().has_value());
  const Eigen::Isometry3d camera_from_model = *sequence->initialCameraFromModel();

  const Eigen::Matrix3d expected_rotation = rodrigues(Eigen::Vector3d(-2.677922443, 0.121297639, -0.6028463357));
  EXPECT_LT((camera_from_model.linear() - expected_rotation).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_EQ(camera_from_model.translation(), Eigen::Vector3d(0.04431452054, 0.09294637757, 0.3357760654));
  // A few entries by hand (theta = 2.7476 rad about (-0.9746, 0.0441, -0.2194)): R00 = cos t + (1 - cos t) kx^2.
  EXPECT_NEAR(camera_from_model(0, 0), 0.9036606458, 1e-9);
  EXPECT_NEAR(camera_from_model(1, 1), -0.919642177, 1e-9);
  EXPECT_NEAR(camera_from_model(2, 2), -0.8307998564, 1e-9);
  EXPECT_NEAR(camera_from_model(0, 2), 0.4282467649, 1e-9);
  // The same pose through the project's own text form (ViSP's tx,ty,tz,rx,ry,rz).
  const Eigen::Isometry3d parsed = pcl::cad_tracking::parsePoseText(
      "0.04431452054,0.09294637757,0.3357760654,-2.677922443,0.121297639,-0.6028463357", "castel pose");
  EXPECT_TRUE(parsed.isApprox(camera_from_model, 1e-12));
  // The model is in front of the camera: the model origin lies 0.336 m ahead.
  EXPECT_GT(camera_from_model.translation().z(), 0.3);
}

TEST(CastelSequence, DepthFromColourMatchesViSPsTwoInitialPoses)
{
  if (!exists(castel_root))
    GTEST_SKIP() << "visp-images-data is not installed";
  // depth_M_color.txt is ViSP's depth_M_color = depth_from_colour (a_M_b maps b-frame points into a): the colour
  // camera's initial pose in ViSP's castel example, mapped by it, lands near the depth camera's initial pose.
  const Eigen::Isometry3d depth_from_colour = pcl::cad_tracking::loadPoseMatrixText(castel_root + "/depth_M_color.txt");
  EXPECT_NEAR(depth_from_colour.translation().x(), -0.02470519207, 1e-12);
  const Eigen::Isometry3d colour_from_model = pcl::cad_tracking::parsePoseText(
      "0.06846423368,0.09062570884,0.3401096693,-2.671882598,0.1174275908,-0.6011935263", "castel colour pose");
  const Eigen::Isometry3d depth_from_model = *pcl::cad_tracking::openVispCastelSequence()->initialCameraFromModel();
  const Eigen::Isometry3d error = (depth_from_colour * colour_from_model).inverse() * depth_from_model;
  // ViSP's two poses agree with the extrinsics to 3.7 mm and 0.8 deg only (they were estimated separately) ...
  EXPECT_LT(error.translation().norm(), 0.004);
  EXPECT_LT(rotationAngleRad(error.linear()), 0.015);
  // ... but the opposite reading (colour_from_depth) is 49 mm off, so the direction is not in doubt.
  const Eigen::Isometry3d wrong = (depth_from_colour.inverse() * colour_from_model).inverse() * depth_from_model;
  EXPECT_GT(wrong.translation().norm(), 0.04);
}

TEST(CastelSequence, SR300DistortionIsInverseBrownConrady)
{
  if (!exists(castel_root))
    GTEST_SKIP() << "visp-images-data is not installed";
  const auto sequence = pcl::cad_tracking::openVispCastelSequence();
  const SensorDistortion sensor = sequence->sensorDistortion();
  EXPECT_EQ(sensor.direction, DistortionDirection::distorted_to_undistorted);
  EXPECT_EQ(sensor.coefficients.k1, 0.165056542);
  EXPECT_EQ(sensor.coefficients.k2, -0.0508309528);
  EXPECT_EQ(sensor.coefficients.p1, 0.00435937941);
  EXPECT_EQ(sensor.coefficients.p2, 0.00541406544);
  EXPECT_EQ(sensor.coefficients.k3, 0.250085592);

  // Undistorting a raw pixel is a direct evaluation, librealsense's deprojection: pixel (0, 0) by hand.
  const CameraIntrinsics k = sequence->intrinsics();
  const double x = (0.0 - k.cx) / k.fx;
  const double y = (0.0 - k.cy) / k.fy;
  const double r2 = x * x + y * y;
  const double f = 1.0 + 0.165056542 * r2 - 0.0508309528 * r2 * r2 + 0.250085592 * r2 * r2 * r2;
  const double ux = x * f + 2.0 * 0.00435937941 * x * y + 0.00541406544 * (r2 + 2.0 * x * x);
  const double uy = y * f + 2.0 * 0.00541406544 * x * y + 0.00435937941 * (r2 + 2.0 * y * y);
  const Eigen::Vector2d corner = sensor.undistort(Eigen::Vector2d(x, y));
  EXPECT_NEAR(corner.x(), ux, 1e-15);
  EXPECT_NEAR(corner.y(), uy, 1e-15);
  // Barrel distortion: the corner pixel sees a ray 15.7 % further out than its pinhole ray (62 px).
  EXPECT_NEAR(std::hypot(ux, uy) / std::hypot(x, y), 1.157, 0.001);

  // distort() inverts it (Newton) everywhere on the image, corners included.
  double worst_px = 0.0;
  for (int v = 0; v < k.height; v += 8)
    for (int u = 0; u < k.width; u += 8) {
      const Eigen::Vector2d raw((u - k.cx) / k.fx, (v - k.cy) / k.fy);
      const Eigen::Vector2d back = sensor.distort(sensor.undistort(raw));
      worst_px = std::max(worst_px, (back - raw).norm() * k.fx);
    }
  EXPECT_LT(worst_px, 1e-9);

  // intrinsics().distortion: forward (OpenCV-direction) coefficients fitted to the sensor's model.
  const pcl::cad_tracking::ForwardDistortionFit fit = pcl::cad_tracking::fitForwardBrownConrady(sensor, k);
  EXPECT_EQ(k.distortion.k1, fit.forward.k1);
  EXPECT_EQ(k.distortion.k3, fit.forward.k3);
  EXPECT_NEAR(fit.forward.k1, -0.145, 0.001); // the opposite sign of the sensor's k1: the direction is reversed
  EXPECT_LT(fit.rms_residual_px, 0.37);
  EXPECT_GT(fit.max_residual_px, 2.5); // the corners: five coefficients cannot represent the inverse exactly
  EXPECT_LT(fit.max_residual_px, 2.8);
  // Per pixel over the whole image: median 0.24 px, 99 % within 0.93 px.
  std::vector<double> residuals_px;
  for (int v = 0; v < k.height; ++v)
    for (int u = 0; u < k.width; ++u) {
      const Eigen::Vector2d raw((u - k.cx) / k.fx, (v - k.cy) / k.fy);
      const Eigen::Vector2d error = k.distortion.distort(sensor.undistort(raw)) - raw;
      residuals_px.push_back(std::hypot(error.x() * k.fx, error.y() * k.fy));
    }
  std::sort(residuals_px.begin(), residuals_px.end());
  EXPECT_NEAR(residuals_px[residuals_px.size() / 2], 0.24, 0.01);
  EXPECT_LT(residuals_px[residuals_px.size() * 99 / 100], 0.95);
  EXPECT_NEAR(residuals_px.back(), fit.max_residual_px, 1e-9); // the worst pixel is a sampled corner
}

class CastelScratchTest : public ScratchDirectoryTest
{
};

namespace {

/** A binary 8-bit PGM (ViSP's castel grey frames), as floats. */
std::vector<float>
readPgm(const std::string& path, int& width, int& height)
{
  std::ifstream file(path, std::ios::binary);
  std::string magic;
  int max_value = 0;
  file >> magic >> width >> height >> max_value;
  file.get();
  std::vector<unsigned char> bytes(static_cast<std::size_t>(width) * static_cast<std::size_t>(height));
  file.read(reinterpret_cast<char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  EXPECT_TRUE(magic == "P5" && file) << path;
  return std::vector<float>(bytes.begin(), bytes.end());
}

/** Mean grey-level gradient, over castel's 30 frames, at the depth edges projected into the grey image when raw
 * depth pixels are undistorted by `undistort`. The colour camera has no distortion (librealsense: SR300 colour
 * streams are distortion-free), intrinsics from chateau.xml, extrinsics depth_M_color.txt. */
template <typename Undistort>
double
edgeAlignmentScore(const DepthSequence& sequence, const Undistort& undistort)
{
  const CameraIntrinsics k = sequence.intrinsics();
  const CameraIntrinsics colour = pcl::cad_tracking::loadVispCameraXml(castel_root + "/chateau.xml", 640, 480);
  const Eigen::Isometry3d colour_from_depth =
      pcl::cad_tracking::loadPoseMatrixText(castel_root + "/depth_M_color.txt").inverse();
  double sum = 0.0;
  long count = 0;
  for (int index = 0; index < sequence.size(); ++index) {
    const DepthFrame depth = sequence.frame(index).depth;
    char name[64];
    std::snprintf(name, sizeof(name), "/castel/image_%04d.pgm", index);
    int width = 0;
    int height = 0;
    const std::vector<float> grey = readPgm(castel_root + name, width, height);
    const auto at = [&](int u, int v) { return grey[static_cast<std::size_t>(v) * width + u]; };
    for (int v = 1; v + 1 < k.height; ++v)
      for (int u = 1; u + 1 < k.width; ++u) {
        const float z = depth.at(u, v);
        if (!std::isfinite(z))
          continue;
        // The near side of a jump of 2 cm or more, or of a hole: where the object's outline is.
        bool edge = false;
        for (const auto& [du, dv] : {std::pair(1, 0), std::pair(-1, 0), std::pair(0, 1), std::pair(0, -1)}) {
          const float neighbour = depth.at(u + du, v + dv);
          edge = edge || !std::isfinite(neighbour) || neighbour - z > 0.02f;
        }
        if (!edge)
          continue;
        const Eigen::Vector2d ray = undistort(Eigen::Vector2d((u - k.cx) / k.fx, (v - k.cy) / k.fy));
        const Eigen::Vector3d point = colour_from_depth * (z * Eigen::Vector3d(ray.x(), ray.y(), 1.0));
        const int uc = static_cast<int>(std::lround(colour.fx * point.x() / point.z() + colour.cx));
        const int vc = static_cast<int>(std::lround(colour.fy * point.y() / point.z() + colour.cy));
        if (uc < 1 || vc < 1 || uc + 1 >= width || vc + 1 >= height)
          continue;
        sum += std::hypot(at(uc + 1, vc) - at(uc - 1, vc), at(uc, vc + 1) - at(uc, vc - 1));
        ++count;
      }
  }
  return sum / static_cast<double>(count);
}

} // namespace

TEST(CastelSequence, TheInverseDirectionPutsDepthEdgesOnImageEdges)
{
  if (!exists(castel_root))
    GTEST_SKIP() << "visp-images-data is not installed";
  // The data's own check of the direction: the depth outline of the castle, mapped into the grey image, lands on
  // its edges markedly better with the coefficients read distorted -> undistorted (librealsense's documented
  // inverse Brown-Conrady) than with no distortion or with the coefficients read the other way: measured 18.5
  // against 14.2 and 14.5 (grey levels per pixel; datasets/README.md has the scan over scaled coefficients).
  const auto sequence = pcl::cad_tracking::openVispCastelSequence();
  const SensorDistortion sensor = sequence->sensorDistortion();
  SensorDistortion read_as_forward = sensor;
  read_as_forward.direction = DistortionDirection::undistorted_to_distorted;
  const double inverse = edgeAlignmentScore(*sequence, [&](const Eigen::Vector2d& xy) { return sensor.undistort(xy); });
  const double none = edgeAlignmentScore(*sequence, [](const Eigen::Vector2d& xy) { return xy; });
  const double forward =
      edgeAlignmentScore(*sequence, [&](const Eigen::Vector2d& xy) { return read_as_forward.undistort(xy); });
  // The fitted forward coefficients in intrinsics() undistort (by inversion) almost as well as the exact model.
  const BrownConradyDistortion fitted = sequence->intrinsics().distortion;
  const double fitted_score =
      edgeAlignmentScore(*sequence, [&](const Eigen::Vector2d& xy) { return fitted.undistort(xy); });
  EXPECT_GT(inverse, 1.2 * none) << inverse << " vs " << none;
  EXPECT_GT(inverse, 1.2 * forward) << inverse << " vs " << forward;
  EXPECT_NEAR(fitted_score, inverse, 0.02 * inverse);
}

TEST_F(CastelScratchTest, GapsInTheNumberingBecomeFailingFramesAndNaNFramesLoad)
{
  // Not the real data: a castel-like folder with frame 1 missing, an all-NaN frame, and files that do not count.
  std::filesystem::create_directories(dir_ / "castel");
  const double scale = 0.000124986647;
  pcl::cad_tracking::saveVispDepthBin(path("castel/depth_image_0000.bin"), constantFrame(640, 480, 0.5f), scale);
  pcl::cad_tracking::saveVispDepthBin(path("castel/depth_image_0002.bin"), DepthFrame(640, 480), scale); // all NaN
  write("castel/image_0001.pgm", "P5\n1 1\n255\n\x01");
  write("castel/depth_image_1.bin", "not a frame: its name is not depth_image_%04d.bin");

  const auto sequence = pcl::cad_tracking::openVispCastelSequence(dir_.string());
  ASSERT_EQ(sequence->size(), 3);
  EXPECT_EQ(sequence->frame(0).depth.countValid(), 640u * 480u - 1u);
  const InputError error = expectInputError([&] { sequence->frame(1); }, path("castel/depth_image_0001.bin"));
  (void)error;
  const SequenceFrame empty = sequence->frame(2);
  EXPECT_EQ(empty.depth.countValid(), 0u);
  EXPECT_EQ(empty.depth.width, 640);
  EXPECT_TRUE(std::all_of(empty.depth.depth_m.begin(), empty.depth.depth_m.end(),
                          [](float depth) { return std::isnan(depth); }));
  EXPECT_EQ(sequence->modelParts()[0].path, dir_.string() + "/chateau.cao");
}

TEST_F(CastelScratchTest, FolderWithoutFramesIsAnInputError)
{
  expectInputError([&] { pcl::cad_tracking::openVispCastelSequence(dir_.string()); }, path("castel"));
  std::filesystem::create_directories(dir_ / "castel");
  write("castel/image_0000.pgm", "P5\n1 1\n255\n\x01");
  const InputError error =
      expectInputError([&] { pcl::cad_tracking::openVispCastelSequence(dir_.string()); }, path("castel"));
  EXPECT_TRUE(contains(error, "depth_image_NNNN.bin")) << error.what();
}

// ---------------------------------------------------------------------------------------------------------------
// Distortion helpers

TEST(DistortionDirection, ForwardSensorsNeedNoFit)
{
  SensorDistortion forward;
  forward.coefficients.k1 = -0.2;
  forward.coefficients.p2 = 0.001;
  const pcl::cad_tracking::ForwardDistortionFit fit =
      pcl::cad_tracking::fitForwardBrownConrady(forward, toyIntrinsics(4, 3), 1);
  EXPECT_EQ(fit.forward.k1, -0.2);
  EXPECT_EQ(fit.forward.p2, 0.001);
  EXPECT_EQ(fit.max_residual_px, 0.0);
  // Forward: distort() evaluates, undistort() inverts.
  const Eigen::Vector2d xy(0.3, -0.2);
  EXPECT_EQ(forward.distort(xy), forward.coefficients.distort(xy));
  EXPECT_LT((forward.coefficients.distort(forward.undistort(xy)) - xy).norm(), 1e-12);
  EXPECT_THROW(pcl::cad_tracking::fitForwardBrownConrady(forward, toyIntrinsics(4, 3), 0), std::invalid_argument);
}

TEST(DistortionDirection, InversionBeyondTheTurningPointIsNaN)
{
  // r (1 - 0.5 r^2) peaks at r = sqrt(2/3) with value 0.544: no radius maps to 0.7.
  BrownConradyDistortion barrel;
  barrel.k1 = -0.5;
  const Eigen::Vector2d inside = pcl::cad_tracking::invertBrownConrady(barrel, Eigen::Vector2d(0.5, 0.0));
  EXPECT_NEAR(barrel.distort(inside).x(), 0.5, 1e-12);
  EXPECT_TRUE(pcl::cad_tracking::invertBrownConrady(barrel, Eigen::Vector2d(0.7, 0.0)).array().isNaN().all());
}

// ---------------------------------------------------------------------------------------------------------------
// TUM RGB-D

namespace {

constexpr double tum_t0_s = 1305031102.160407;
constexpr double tum_frame_period_s = 0.033333;

/** world_from_camera for the synthetic ground truth of frame `i`. */
Eigen::Isometry3d
tumWorldFromCamera(int i)
{
  Eigen::Isometry3d world_from_camera = Eigen::Isometry3d::Identity();
  world_from_camera.linear() =
      Eigen::AngleAxisd(0.3 + 0.1 * i, Eigen::Vector3d(0.2, -1.0, 0.5).normalized()).toRotationMatrix();
  world_from_camera.translation() = Eigen::Vector3d(1.3563 + 0.01 * i, 0.6305, 1.6380);
  return world_from_camera;
}

std::string
tumPoseLine(double timestamp_s, const Eigen::Isometry3d& world_from_camera)
{
  const Eigen::Quaterniond q(world_from_camera.linear());
  std::ostringstream line;
  line.precision(17);
  line << timestamp_s << ' ' << world_from_camera.translation().x() << ' ' << world_from_camera.translation().y() << ' '
       << world_from_camera.translation().z() << ' ' << q.x() << ' ' << q.y() << ' ' << q.z() << ' ' << q.w() << '\n';
  return line.str();
}

std::string
timestampText(double timestamp_s)
{
  std::ostringstream text;
  text.precision(17);
  text << timestamp_s;
  return text.str();
}

} // namespace

class TumSequenceTest : public ScratchDirectoryTest
{
protected:
  /** Four 8x6 frames of depth 1.0, 1.2, 1.4, 1.6 m and the ground truth described in the test below. */
  void writeSequence(bool with_ground_truth = true)
  {
    std::filesystem::create_directories(dir_ / "depth");
    std::string list = "# depth maps\n# file: 'rgbd_dataset_synthetic'\n# timestamp filename\n";
    for (int i = 0; i < 4; ++i) {
      const std::string name = "depth/" + std::to_string(i) + ".png";
      pcl::cad_tracking::saveDepthPng(path(name), constantFrame(8, 6, 1.0f + 0.2f * i), 5000.0);
      list += timestampText(tum_t0_s + i * tum_frame_period_s) + " " + name + "\n";
    }
    write("depth.txt", list);
    if (!with_ground_truth)
      return;
    // Frame 0: a line 4 ms later. Frame 1: lines 3 ms earlier (nearest) and 12 ms later. Frame 2: none of its own
    // (the nearest lines are 21.3 ms and 54.3 ms away). Frame 3: a line 21 ms later, beyond 0.02 s.
    std::string ground_truth = "# ground truth trajectory\n# timestamp tx ty tz qx qy qz qw\n";
    ground_truth += tumPoseLine(tum_t0_s + 0.004, tumWorldFromCamera(0));
    ground_truth += tumPoseLine(tum_t0_s + tum_frame_period_s - 0.003, tumWorldFromCamera(1));
    ground_truth += tumPoseLine(tum_t0_s + tum_frame_period_s + 0.012, tumWorldFromCamera(5));
    ground_truth += tumPoseLine(tum_t0_s + 3 * tum_frame_period_s + 0.021, tumWorldFromCamera(3));
    write("groundtruth.txt", ground_truth);
  }

  TumSequenceOptions options() const
  {
    TumSequenceOptions options;
    options.intrinsics.intrinsics = toyIntrinsics(); // size from the PNGs
    return options;
  }
};

TEST_F(TumSequenceTest, FramesTimestampsAndAssociatedGroundTruth)
{
  writeSequence();
  const auto sequence = pcl::cad_tracking::openTumSequence(dir_.string(), options());
  EXPECT_EQ(sequence->name(), dir_.filename().string());
  ASSERT_EQ(sequence->size(), 4);
  EXPECT_TRUE(sequence->hasGroundTruth());
  EXPECT_TRUE(sequence->modelParts().empty());

  const CameraIntrinsics intrinsics = sequence->intrinsics();
  EXPECT_EQ(intrinsics.width, 8); // from the first PNG's header
  EXPECT_EQ(intrinsics.height, 6);
  EXPECT_EQ(intrinsics.fx, 2.0);
  EXPECT_DOUBLE_EQ(intrinsics.depth_scale_m_per_unit, 0.0002); // the PNGs' 5000 units per metre

  for (int i = 0; i < 4; ++i) {
    const SequenceFrame frame = sequence->frame(i);
    EXPECT_EQ(frame.index, i);
    EXPECT_DOUBLE_EQ(frame.timestamp_s, tum_t0_s + i * tum_frame_period_s);
    EXPECT_EQ(frame.path, dir_.string() + "/depth/" + std::to_string(i) + ".png");
    EXPECT_NEAR(frame.depth.at(3, 2), 1.0 + 0.2 * i, 1e-4);
    EXPECT_TRUE(std::isnan(frame.depth.at(0, 0)));
  }

  // Frames 0 and 1 take their nearest line; 2 has none; 3's only candidate is 21 ms away.
  const auto gt0 = sequence->frame(0).ground_truth_camera_from_model;
  const auto gt1 = sequence->frame(1).ground_truth_camera_from_model;
  ASSERT_TRUE(gt0.has_value());
  ASSERT_TRUE(gt1.has_value());
  EXPECT_FALSE(sequence->frame(2).ground_truth_camera_from_model.has_value());
  EXPECT_FALSE(sequence->frame(3).ground_truth_camera_from_model.has_value());

  // Ground truth is camera_from_world = world_from_camera^-1: R^T and -R^T t.
  for (const auto& [gt, i] : {std::pair(*gt0, 0), std::pair(*gt1, 1)}) {
    const Eigen::Matrix3d rotation = tumWorldFromCamera(i).linear();
    const Eigen::Vector3d translation = tumWorldFromCamera(i).translation();
    EXPECT_LT((gt.linear() - rotation.transpose()).cwiseAbs().maxCoeff(), 1e-12) << i;
    EXPECT_LT((gt.translation() + rotation.transpose() * translation).cwiseAbs().maxCoeff(), 1e-12) << i;
    // The world point at the camera's optical centre lands at the camera origin.
    EXPECT_LT((gt * translation).norm(), 1e-12) << i;
  }
  ASSERT_TRUE(sequence->initialCameraFromModel().has_value());
  EXPECT_EQ(sequence->initialCameraFromModel()->matrix(), gt0->matrix());
}

TEST_F(TumSequenceTest, QuaternionOrderIsXyzwAndThePoseIsInverted)
{
  writeSequence(false);
  // 90 deg about z: q = (0, 0, sin 45, cos 45) in TUM's qx qy qz qw order; camera at (1, 2, 3) in the world.
  write("groundtruth.txt", timestampText(tum_t0_s) + " 1 2 3 0 0 0.70710678118654757 0.70710678118654757\n");
  const auto sequence = pcl::cad_tracking::openTumSequence(dir_.string(), options());
  const auto gt = sequence->frame(0).ground_truth_camera_from_model;
  ASSERT_TRUE(gt.has_value());
  Eigen::Matrix4d expected; // [R^T, -R^T t] with R = [[0, -1, 0], [1, 0, 0], [0, 0, 1]]
  expected << 0, 1, 0, -2, -1, 0, 0, 1, 0, 0, 1, -3, 0, 0, 0, 1;
  EXPECT_LT((gt->matrix() - expected).cwiseAbs().maxCoeff(), 1e-12) << gt->matrix();
  EXPECT_FALSE(sequence->frame(1).ground_truth_camera_from_model.has_value());
}

TEST_F(TumSequenceTest, WithoutGroundTruthFile)
{
  writeSequence(false);
  const auto sequence = pcl::cad_tracking::openTumSequence(dir_.string(), options());
  EXPECT_FALSE(sequence->hasGroundTruth());
  EXPECT_FALSE(sequence->initialCameraFromModel().has_value());
  EXPECT_FALSE(sequence->frame(0).ground_truth_camera_from_model.has_value());
}

TEST_F(TumSequenceTest, IntrinsicsFromACalibrationFile)
{
  writeSequence(false);
  CameraIntrinsics calibration = toyIntrinsics(8, 6);
  calibration.fx = 3.5;
  pcl::cad_tracking::saveRosCameraInfoYaml(path("depth.yaml"), calibration);
  TumSequenceOptions from_file;
  from_file.intrinsics.path = path("depth.yaml");
  EXPECT_EQ(pcl::cad_tracking::openTumSequence(dir_.string(), from_file)->intrinsics().fx, 3.5);

  // A calibration of another size than the frames is refused, naming the calibration file.
  pcl::cad_tracking::saveRosCameraInfoYaml(path("wrong.yaml"), toyIntrinsics(640, 480));
  from_file.intrinsics.path = path("wrong.yaml");
  expectInputError([&] { pcl::cad_tracking::openTumSequence(dir_.string(), from_file); }, path("wrong.yaml"));

  // Neither or both sources: a usage error, not an input error.
  TumSequenceOptions neither;
  EXPECT_THROW(pcl::cad_tracking::openTumSequence(dir_.string(), neither), std::invalid_argument);
  TumSequenceOptions both = options();
  both.intrinsics.path = path("depth.yaml");
  EXPECT_THROW(pcl::cad_tracking::openTumSequence(dir_.string(), both), std::invalid_argument);
}

TEST_F(TumSequenceTest, MissingFolderAndMissingList)
{
  expectInputError([&] { pcl::cad_tracking::openTumSequence(path("no_such_folder"), options()); },
                   path("no_such_folder"));
  expectInputError([&] { pcl::cad_tracking::openTumSequence(dir_.string(), options()); }, path("depth.txt"));
  write("depth.txt", "# only comments\n\n");
  const InputError empty =
      expectInputError([&] { pcl::cad_tracking::openTumSequence(dir_.string(), options()); }, path("depth.txt"));
  EXPECT_TRUE(contains(empty, "no depth frames")) << empty.what();
}

TEST_F(TumSequenceTest, MalformedDepthListLinesGiveTheLine)
{
  writeSequence(false);
  const std::string good = timestampText(tum_t0_s) + " depth/0.png\n";
  const std::string later = timestampText(tum_t0_s + 1.0) + " depth/1.png\n";
  const auto open = [&] { pcl::cad_tracking::openTumSequence(dir_.string(), options()); };

  write("depth.txt", "# header\n" + good + "1305031102.2 depth/1.png extra\n");
  InputError error = expectInputError(open, path("depth.txt"));
  EXPECT_EQ(error.line(), 3);
  EXPECT_TRUE(contains(error, "depth.txt:3: expected 'timestamp filename', got 3 fields")) << error.what();

  write("depth.txt", good + "noon depth/1.png\n");
  error = expectInputError(open, path("depth.txt"));
  EXPECT_EQ(error.line(), 2);
  EXPECT_TRUE(contains(error, "'noon' is not a timestamp")) << error.what();

  write("depth.txt", later + good);
  error = expectInputError(open, path("depth.txt"));
  EXPECT_EQ(error.line(), 2);
  EXPECT_TRUE(contains(error, "timestamps must increase")) << error.what();
}

TEST_F(TumSequenceTest, MalformedGroundTruthLinesGiveTheLine)
{
  writeSequence(false);
  const auto open = [&] { pcl::cad_tracking::openTumSequence(dir_.string(), options()); };
  const std::string good = tumPoseLine(tum_t0_s, tumWorldFromCamera(0));

  write("groundtruth.txt", "# ground truth\n" + good + timestampText(tum_t0_s + 0.01) + " 1 2 3 0 0 0\n");
  InputError error = expectInputError(open, path("groundtruth.txt"));
  EXPECT_EQ(error.line(), 3);
  EXPECT_TRUE(contains(error, "expected 'timestamp tx ty tz qx qy qz qw', got 7 fields")) << error.what();

  write("groundtruth.txt", good + timestampText(tum_t0_s + 0.01) + " 1 2 x 0 0 0 1\n");
  error = expectInputError(open, path("groundtruth.txt"));
  EXPECT_EQ(error.line(), 2);
  EXPECT_TRUE(contains(error, "'x' is not a finite number")) << error.what();

  write("groundtruth.txt", good + good + timestampText(tum_t0_s + 0.01) + " 1 2 3 0 0 0.5 0.5\n");
  error = expectInputError(open, path("groundtruth.txt"));
  EXPECT_EQ(error.line(), 3);
  EXPECT_TRUE(contains(error, "unit quaternion")) << error.what();
}

TEST_F(TumSequenceTest, AMissingFrameFailsOnlyWhenRequested)
{
  writeSequence();
  std::filesystem::remove(dir_ / "depth" / "1.png");
  const auto sequence = pcl::cad_tracking::openTumSequence(dir_.string(), options());
  ASSERT_EQ(sequence->size(), 4);
  EXPECT_NEAR(sequence->frame(0).depth.at(1, 1), 1.0, 1e-4);
  const InputError error = expectInputError([&] { sequence->frame(1); }, path("depth/1.png"));
  (void)error;
  EXPECT_NEAR(sequence->frame(2).depth.at(1, 1), 1.4, 1e-4);
  EXPECT_NEAR(sequence->frame(3).depth.at(1, 1), 1.6, 1e-4);

  // A corrupt file likewise, and a frame of the wrong size names its file too.
  write("depth/2.png", "not a png");
  expectInputError([&] { sequence->frame(2); }, path("depth/2.png"));
  pcl::cad_tracking::saveDepthPng(path("depth/3.png"), constantFrame(4, 3, 1.0f), 5000.0);
  const InputError size = expectInputError([&] { sequence->frame(3); }, path("depth/3.png"));
  EXPECT_TRUE(contains(size, "4 x 3 pixels, the sequence's intrinsics are 8 x 6")) << size.what();
  EXPECT_THROW(sequence->frame(4), std::out_of_range);
}

TEST_F(TumSequenceTest, TheImageSizeComesFromTheFirstReadableFrame)
{
  writeSequence(false);
  std::filesystem::remove(dir_ / "depth" / "0.png");
  EXPECT_EQ(pcl::cad_tracking::openTumSequence(dir_.string(), options())->intrinsics().width, 8);
  for (int i = 1; i < 4; ++i)
    std::filesystem::remove(dir_ / "depth" / (std::to_string(i) + ".png"));
  // No frame readable at all: the first frame is named.
  expectInputError([&] { pcl::cad_tracking::openTumSequence(dir_.string(), options()); }, path("depth/0.png"));
  // With the size given, no frame is read at open time.
  TumSequenceOptions sized = options();
  sized.intrinsics.intrinsics = toyIntrinsics(8, 6);
  EXPECT_EQ(pcl::cad_tracking::openTumSequence(dir_.string(), sized)->size(), 4);
}

TEST_F(TumSequenceTest, AFrameWithoutValidDepthIsReturnedAsIs)
{
  writeSequence(false);
  pcl::cad_tracking::saveDepthPng(path("depth/2.png"), DepthFrame(8, 6), 5000.0); // all zero = all missing
  const SequenceFrame frame = pcl::cad_tracking::openTumSequence(dir_.string(), options())->frame(2);
  EXPECT_EQ(frame.depth.countValid(), 0u);
  EXPECT_EQ(frame.depth.depth_m.size(), 48u);
  EXPECT_TRUE(std::all_of(frame.depth.depth_m.begin(), frame.depth.depth_m.end(),
                          [](float depth) { return std::isnan(depth); }));
}

TEST_F(TumSequenceTest, ObjectsTxtNamesEachObjectWithItsModelAndFixedPose)
{
  writeSequence();
  const auto plain = pcl::cad_tracking::openTumSequence(dir_.string(), options());
  EXPECT_TRUE(plain->sceneObjects().empty()) << "a folder without objects.txt is one object's";
  write("objects.txt", "# scene objects\n"
                       "castle models/castle.ply 1 0 0 0.1  0 1 0 -0.02  0 0 1 0.3  0 0 0 1\n"
                       "\n"
                       "small-cube.2 /abs/cube.ply 0 -1 0 0  1 0 0 0.05  0 0 1 0  0 0 0 1 symmetric\n");
  const auto sequence = pcl::cad_tracking::openTumSequence(dir_.string(), options());
  const std::vector<pcl::cad_tracking::SceneObjectEntry> objects = sequence->sceneObjects();
  ASSERT_EQ(objects.size(), 2u);
  EXPECT_EQ(objects[0].name, "castle");
  EXPECT_EQ(objects[0].model.path, dir_.string() + "/models/castle.ply");
  EXPECT_FALSE(objects[0].symmetric);
  EXPECT_TRUE(objects[0].world_from_object.translation().isApprox(Eigen::Vector3d(0.1, -0.02, 0.3), 1e-15));
  EXPECT_TRUE(objects[0].world_from_object.linear().isIdentity(0.0));
  EXPECT_EQ(objects[1].name, "small-cube.2");
  EXPECT_EQ(objects[1].model.path, "/abs/cube.ply");
  EXPECT_TRUE(objects[1].symmetric);
  EXPECT_NEAR((objects[1].world_from_object * Eigen::Vector3d::UnitX() - Eigen::Vector3d(0.0, 1.05, 0.0)).norm(), 0.0,
              1e-15);
}

TEST_F(TumSequenceTest, AMalformedObjectsTxtIsAnInputErrorNamingItsLine)
{
  writeSequence();
  const std::string identity = " 1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1";
  const auto expectRefused = [&](const std::string& content, const std::string& message) {
    SCOPED_TRACE(content);
    write("objects.txt", content);
    const InputError error = expectInputError(
        [&] { pcl::cad_tracking::openTumSequence(dir_.string(), options()); }, path("objects.txt"));
    EXPECT_TRUE(contains(error, message)) << error.what();
  };
  expectRefused("# header\nmug mug.ply 1 0 0\n", "objects.txt:2: expected 'NAME MODEL_FILE' and 16 numbers");
  expectRefused("mug mug.ply" + identity + " mirrored\n", "the last is 'mirrored', not 'symmetric'");
  expectRefused("my/mug mug.ply" + identity + "\n", "objects.txt:1: the name 'my/mug' may hold only letters");
  expectRefused("mug a.ply" + identity + "\nmug b.ply" + identity + "\n", "objects.txt:2: a second object called 'mug'");
  expectRefused("mug mug.ply 1 0 0 0 0 1 0 0 0 0 2 0 0 0 0 1\n", "objects.txt:1: world_from_object of 'mug'");
  expectRefused("mug mug.ply 1 0 0 x 0 1 0 0 0 0 1 0 0 0 0 1\n", "objects.txt:1: world_from_object of 'mug'");
  expectRefused("mug mug.ply 1 0 0 nan 0 1 0 0 0 0 1 0 0 0 0 1\n", "objects.txt:1: world_from_object of 'mug'");
  expectRefused("# nothing but comments\n", "names no object");
}

TEST(TumDefaults, RecommendedIntrinsics)
{
  const CameraIntrinsics tum = pcl::cad_tracking::tumDefaultIntrinsics();
  EXPECT_EQ(tum.fx, 525.0);
  EXPECT_EQ(tum.cx, 319.5);
  EXPECT_EQ(tum.cy, 239.5);
  EXPECT_DOUBLE_EQ(tum.depth_scale_m_per_unit, 0.0002);
  EXPECT_NO_THROW(tum.validate());
}

// ---------------------------------------------------------------------------------------------------------------
// PCD folders

TEST(PcdFolderSequence, NaturalOrderSizesAndTimestamps)
{
  PcdFolderOptions options;
  options.intrinsics.intrinsics = toyIntrinsics();
  options.frames_per_second = 15.0;
  const auto sequence = pcl::cad_tracking::openPcdFolderSequence(pcd_fixture_dir, options);
  EXPECT_EQ(sequence->name(), "pcd_natural_order");
  ASSERT_EQ(sequence->size(), 3);
  EXPECT_EQ(sequence->intrinsics().width, 4); // from the first cloud's header
  EXPECT_EQ(sequence->intrinsics().height, 3);
  EXPECT_FALSE(sequence->hasGroundTruth());
  EXPECT_FALSE(sequence->initialCameraFromModel().has_value());

  // cloud_1, cloud_2, cloud_10 (byte order would put cloud_10 second); each is a plane at its own depth.
  const char* expected_names[] = {"cloud_1.pcd", "cloud_2.pcd", "cloud_10.pcd"};
  const float expected_depths_m[] = {0.5f, 0.75f, 1.25f};
  for (int i = 0; i < 3; ++i) {
    const SequenceFrame frame = sequence->frame(i);
    EXPECT_EQ(frame.path, pcd_fixture_dir + "/" + expected_names[i]);
    EXPECT_DOUBLE_EQ(frame.timestamp_s, i / 15.0);
    EXPECT_EQ(frame.depth.width, 4);
    EXPECT_EQ(frame.depth.height, 3);
    EXPECT_EQ(frame.depth.countValid(), 11u); // pixel (3, 2) is a NaN point
    EXPECT_FLOAT_EQ(frame.depth.at(0, 0), expected_depths_m[i]);
    EXPECT_TRUE(std::isnan(frame.depth.at(3, 2)));
  }
}

class PcdFolderTest : public ScratchDirectoryTest
{
};

TEST_F(PcdFolderTest, CorruptCloudsFailAloneAndBadFoldersAreInputErrors)
{
  PcdFolderOptions options;
  options.intrinsics.intrinsics = toyIntrinsics();
  expectInputError([&] { pcl::cad_tracking::openPcdFolderSequence(path("missing"), options); }, path("missing"));
  write("notes.txt", "no clouds here");
  expectInputError([&] { pcl::cad_tracking::openPcdFolderSequence(dir_.string(), options); }, dir_.string());

  // Padded and unpadded numbers interleave by value, f01 and f1 (equal values) in byte order:
  // f0 < f01 < f1 < f2 < f003 < f10. The first two are broken and fail alone, naming themselves.
  for (const char* name : {"f10.PCD", "f2.pcd", "f003.pcd", "f1.pcd"})
    std::filesystem::copy_file(pcd_fixture_dir + "/cloud_1.pcd", dir_ / name);
  write("f0.pcd", "broken");
  write("f01.pcd", "VERSION 0.7\nFIELDS x y z\nWIDTH 12\nHEIGHT 1\nDATA ascii\n");
  const auto sequence = pcl::cad_tracking::openPcdFolderSequence(dir_.string(), options);
  ASSERT_EQ(sequence->size(), 6);
  EXPECT_EQ(sequence->intrinsics().width, 4); // f0 and f01 have no usable size; f1 gives it
  expectInputError([&] { sequence->frame(0); }, path("f0.pcd"));
  expectInputError([&] { sequence->frame(1); }, path("f01.pcd"));
  const char* expected[] = {"f1.pcd", "f2.pcd", "f003.pcd", "f10.PCD"};
  for (int i = 2; i < 6; ++i) {
    const SequenceFrame frame = sequence->frame(i);
    EXPECT_EQ(frame.path, path(expected[i - 2]));
    EXPECT_EQ(frame.depth.countValid(), 11u);
  }

  PcdFolderOptions no_rate = options;
  no_rate.frames_per_second = 0.0;
  EXPECT_THROW(pcl::cad_tracking::openPcdFolderSequence(dir_.string(), no_rate), std::invalid_argument);
  EXPECT_THROW(pcl::cad_tracking::openPcdFolderSequence(dir_.string(), PcdFolderOptions()), std::invalid_argument);
}

// ---------------------------------------------------------------------------------------------------------------
// Image-size probing and the command-line entry point

class OpenDepthSequenceTest : public ScratchDirectoryTest
{
};

TEST_F(OpenDepthSequenceTest, ReadsImageSizesFromHeaders)
{
  pcl::cad_tracking::saveDepthPng(path("a.png"), constantFrame(7, 5, 1.0f), 1000.0);
  EXPECT_EQ(pcl::cad_tracking::readDepthImageSize(path("a.png")).width, 7);
  EXPECT_EQ(pcl::cad_tracking::readDepthImageSize(path("a.png")).height, 5);
  pcl::cad_tracking::saveVispDepthBin(path("a.bin"), constantFrame(7, 5, 1.0f), 0.001);
  EXPECT_EQ(pcl::cad_tracking::readDepthImageSize(path("a.bin")).width, 7);
  EXPECT_EQ(pcl::cad_tracking::readDepthImageSize(path("a.bin")).height, 5);
  EXPECT_EQ(pcl::cad_tracking::readDepthImageSize(pcd_fixture_dir + "/cloud_2.pcd").width, 4);
  EXPECT_EQ(pcl::cad_tracking::readDepthImageSize(pcd_fixture_dir + "/cloud_2.pcd").height, 3);
  write("b.jpg", "jpeg");
  expectInputError([&] { pcl::cad_tracking::readDepthImageSize(path("b.jpg")); }, path("b.jpg"));
  expectInputError([&] { pcl::cad_tracking::readDepthImageSize(path("none.png")); }, path("none.png"));
  write("c.png", "short");
  expectInputError([&] { pcl::cad_tracking::readDepthImageSize(path("c.png")); }, path("c.png"));
}

TEST_F(OpenDepthSequenceTest, RecognisesEachKind)
{
  if (exists(castle_simu_root) && exists(castel_root)) {
    EXPECT_EQ(pcl::cad_tracking::openDepthSequence("castle-simu")->size(), 40);
    EXPECT_EQ(pcl::cad_tracking::openDepthSequence("castel")->size(), 30);
    EXPECT_EQ(pcl::cad_tracking::openDepthSequence(castle_simu_root)->name(), "castle-simu");
    EXPECT_EQ(pcl::cad_tracking::openDepthSequence(castel_root)->name(), "castel");
  }
  DepthSequenceOptions options;
  options.intrinsics.intrinsics = toyIntrinsics();
  EXPECT_EQ(pcl::cad_tracking::openDepthSequence(pcd_fixture_dir, options)->size(), 3);

  std::filesystem::create_directories(dir_ / "tum" / "depth");
  pcl::cad_tracking::saveDepthPng(path("tum/depth/0.png"), constantFrame(8, 6, 1.0f), 5000.0);
  write("tum/depth.txt", "1.5 depth/0.png\n");
  const auto tum = pcl::cad_tracking::openDepthSequence(path("tum"), options);
  EXPECT_EQ(tum->name(), "tum");
  EXPECT_EQ(tum->size(), 1);
  EXPECT_DOUBLE_EQ(tum->frame(0).timestamp_s, 1.5);
  // The TUM options reach the reader: 1000 units per metre reads the 5000-unit PNG 5 times deeper.
  options.tum_depth_units_per_metre = 1000.0;
  EXPECT_NEAR(pcl::cad_tracking::openDepthSequence(path("tum"), options)->frame(0).depth.at(1, 1), 5.0, 1e-3);

  expectInputError([&] { pcl::cad_tracking::openDepthSequence("castle_simu"); }, "castle_simu");
  std::filesystem::create_directories(dir_ / "empty");
  const InputError error =
      expectInputError([&] { pcl::cad_tracking::openDepthSequence(path("empty")); }, path("empty"));
  EXPECT_TRUE(contains(error, "depth.txt (TUM RGB-D)")) << error.what();
}
