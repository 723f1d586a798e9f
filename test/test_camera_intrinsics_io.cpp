#include <pcl/cad_tracking/camera/camera_intrinsics.h>
#include <pcl/cad_tracking/common/input_error.h>
#include <pcl/cad_tracking/io/camera_intrinsics_io.h>

#include "test_support.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <vector>

#include <unistd.h>

using pcl::cad_tracking::BrownConradyDistortion;
using pcl::cad_tracking::CameraIntrinsics;
using pcl::cad_tracking::InputError;
using pcl::cad_tracking::VispCameraModel;
using pcl::cad_tracking::test::contains;
using pcl::cad_tracking::test::expectInputError;

namespace {

const std::string camera_data_dir = std::string(PCL_CAD_TRACKING_TEST_DATA_DIR) + "/camera";
const std::string visp_mbt_dir = std::string(PCL_CAD_TRACKING_VISP_DATA_DIR) + "/mbt-depth";

using CameraIntrinsicsIoTest = pcl::cad_tracking::test::ScratchDirectoryTest;

/** A valid ROS calibration, one line per entry so that tests can break single lines. */
const char* const valid_ros_yaml = R"(image_width: 640
image_height: 480
camera_name: depth
camera_matrix:
  rows: 3
  cols: 3
  data: [525, 0, 319.5, 0, 525, 239.5, 0, 0, 1]
distortion_model: plumb_bob
distortion_coefficients:
  rows: 1
  cols: 5
  data: [0, 0, 0, 0, 0]
rectification_matrix:
  rows: 3
  cols: 3
  data: [1, 0, 0, 0, 1, 0, 0, 0, 1]
projection_matrix:
  rows: 3
  cols: 4
  data: [525, 0, 319.5, 0, 0, 525, 239.5, 0, 0, 0, 1, 0]
)";

std::string
replaced(std::string text, const std::string& from, const std::string& to)
{
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos)
    text.replace(at, from.size(), to);
  return text;
}

} // namespace

// ---------------------------------------------------------------------------------------------------------------
// CameraIntrinsics itself

TEST(CameraIntrinsics, ScaledToLevelKeepsPixelCentres)
{
  CameraIntrinsics full;
  full.fx = 476.0536193848;
  full.fy = 476.0534973145;
  full.cx = 311.4845581055;
  full.cy = 246.2832336426;
  full.width = 641;
  full.height = 481;

  const CameraIntrinsics level1 = full.scaledToLevel(1);
  EXPECT_NEAR(level1.fx, 238.0268096924, 1e-12);
  EXPECT_NEAR(level1.fy, 238.02674865725, 1e-12);
  EXPECT_NEAR(level1.cx, 155.49227905275, 1e-12); // (311.4845581055 + 0.5) / 2 - 0.5
  EXPECT_NEAR(level1.cy, 122.8916168213, 1e-12);
  EXPECT_EQ(level1.width, 320);
  EXPECT_EQ(level1.height, 240);

  const CameraIntrinsics level2 = full.scaledToLevel(2);
  EXPECT_NEAR(level2.fx, 119.0134048462, 1e-12);
  EXPECT_NEAR(level2.cx, 77.496139526375, 1e-12); // (311.4845581055 + 0.5) / 4 - 0.5
  EXPECT_NEAR(level2.cy, 61.19580841065, 1e-12);
  EXPECT_EQ(level2.width, 160);
  EXPECT_EQ(level2.height, 120);

  // A level-l pixel looks along the ray through the centre of the 2^l x 2^l full-resolution pixels it covers.
  for (int level = 1; level <= 3; ++level) {
    const CameraIntrinsics scaled = full.scaledToLevel(level);
    const double block = static_cast<double>(1 << level);
    for (int u = 0; u < scaled.width; u += 37) {
      const double full_u = block * u + (block - 1.0) / 2.0;
      EXPECT_NEAR((u - scaled.cx) / scaled.fx, (full_u - full.cx) / full.fx, 1e-12);
    }
  }
}

TEST(BrownConradyDistortion, UndistortInvertsDistortOverTheImage)
{
  BrownConradyDistortion distortion;
  distortion.k1 = 0.1;
  distortion.k2 = -0.05;
  distortion.p1 = 0.001;
  distortion.p2 = -0.002;
  distortion.k3 = 0.01;
  // Normalized coordinates of a 640 x 480 image at fx = fy = 525, corners included.
  double worst = 0.0;
  for (double x = -0.61; x <= 0.61 + 1e-12; x += 0.061)
    for (double y = -0.46; y <= 0.46 + 1e-12; y += 0.046) {
      const Eigen::Vector2d undistorted(x, y);
      const Eigen::Vector2d distorted = distortion.distort(undistorted);
      worst = std::max(worst, (distortion.undistort(distorted) - undistorted).norm());
      worst = std::max(worst, (distortion.distort(distortion.undistort(undistorted)) - undistorted).norm());
    }
  EXPECT_LT(worst, 1e-9);
  // The model is not the identity: at the corner it moves points by a visible amount.
  EXPECT_GT((distortion.distort({0.61, 0.46}) - Eigen::Vector2d(0.61, 0.46)).norm(), 1e-2);
}

// ---------------------------------------------------------------------------------------------------------------
// ROS YAML

TEST_F(CameraIntrinsicsIoTest, RosRoundTripIsExact)
{
  CameraIntrinsics intrinsics;
  intrinsics.fx = 571.260123456789;
  intrinsics.fy = 570.903391234567;
  intrinsics.cx = 319.184412345678;
  intrinsics.cy = 241.770051234567;
  intrinsics.width = 640;
  intrinsics.height = 480;
  intrinsics.distortion.k1 = 0.1;
  intrinsics.distortion.k2 = -0.05;
  intrinsics.distortion.p1 = 0.001;
  intrinsics.distortion.p2 = -0.002;
  intrinsics.distortion.k3 = 0.01;
  intrinsics.depth_scale_m_per_unit = 0.000124986647;
  const std::string path = (dir_ / "round_trip.yaml").string();
  pcl::cad_tracking::saveRosCameraInfoYaml(path, intrinsics, "my depth camera");

  const CameraIntrinsics loaded = pcl::cad_tracking::loadRosCameraInfoYaml(path);
  EXPECT_NEAR(loaded.fx, intrinsics.fx, 1e-9);
  EXPECT_NEAR(loaded.fy, intrinsics.fy, 1e-9);
  EXPECT_NEAR(loaded.cx, intrinsics.cx, 1e-9);
  EXPECT_NEAR(loaded.cy, intrinsics.cy, 1e-9);
  EXPECT_EQ(loaded.width, 640);
  EXPECT_EQ(loaded.height, 480);
  EXPECT_NEAR(loaded.distortion.k1, 0.1, 1e-9);
  EXPECT_NEAR(loaded.distortion.k2, -0.05, 1e-9);
  EXPECT_NEAR(loaded.distortion.p1, 0.001, 1e-9);
  EXPECT_NEAR(loaded.distortion.p2, -0.002, 1e-9);
  EXPECT_NEAR(loaded.distortion.k3, 0.01, 1e-9);
  EXPECT_NEAR(loaded.depth_scale_m_per_unit, 0.000124986647, 1e-15);
  // Shortest round-trip formatting makes it exact, not merely close.
  EXPECT_EQ(loaded.fx, intrinsics.fx);
  EXPECT_EQ(loaded.depth_scale_m_per_unit, intrinsics.depth_scale_m_per_unit);

  // The file is in ROS' layout, readable by ROS' own parsers.
  std::ifstream file(path);
  const std::string text((std::istreambuf_iterator<char>(file)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("camera_name: \"my depth camera\"\n"), std::string::npos) << text;
  EXPECT_NE(text.find("distortion_model: plumb_bob\n"), std::string::npos) << text;
  EXPECT_NE(text.find("projection_matrix:\n  rows: 3\n  cols: 4\n"), std::string::npos) << text;
}

TEST_F(CameraIntrinsicsIoTest, RosFixtureWrittenByCameraCalibration)
{
  // Multi-line, column-aligned data as ROS' camera_calibration writes it.
  const CameraIntrinsics intrinsics =
      pcl::cad_tracking::loadRosCameraInfoYaml(camera_data_dir + "/ros_camera_info.yaml");
  EXPECT_EQ(intrinsics.width, 640);
  EXPECT_EQ(intrinsics.height, 480);
  EXPECT_DOUBLE_EQ(intrinsics.fx, 571.26012);
  EXPECT_DOUBLE_EQ(intrinsics.fy, 570.90339);
  EXPECT_DOUBLE_EQ(intrinsics.cx, 319.18441); // ROS' pixel-centre convention is ours: no shift
  EXPECT_DOUBLE_EQ(intrinsics.cy, 241.77005);
  EXPECT_DOUBLE_EQ(intrinsics.distortion.k1, 0.041273);
  EXPECT_DOUBLE_EQ(intrinsics.distortion.k2, -0.118532);
  EXPECT_DOUBLE_EQ(intrinsics.distortion.p1, 0.000614);
  EXPECT_DOUBLE_EQ(intrinsics.distortion.p2, -0.001207);
  EXPECT_DOUBLE_EQ(intrinsics.distortion.k3, 0.0);
  EXPECT_DOUBLE_EQ(intrinsics.depth_scale_m_per_unit, 0.001); // not in the file: the default
}

TEST_F(CameraIntrinsicsIoTest, RosYamlSyntaxVariants)
{
  // Comments, quoted strings, document markers, CRLF line ends, unknown keys and the depth scale extension.
  const std::string path = write("variants.yml", "%YAML 1.1\r\n"
                                                 "---\r\n"
                                                 "# written by hand\r\n"
                                                 "image_width: 320   # pixels\r\n"
                                                 "image_height: 240\r\n"
                                                 "camera_name: 'Bob''s tof # 1'   # quoted\r\n"
                                                 "binning_x: 0\r\n"
                                                 "camera_matrix:\r\n"
                                                 "    rows: 3\r\n"
                                                 "    cols: 3\r\n"
                                                 "    data: [262.5, 0.0, 159.5,   # first row\r\n"
                                                 "           0.0, 262.5, 119.5,\r\n"
                                                 "\r\n"
                                                 "           0.0, 0.0, 1.0]\r\n"
                                                 "distortion_model: \"plumb_bob\"\r\n"
                                                 "distortion_coefficients: {}\r\n"
                                                 "...\r\n");
  // Flow mappings are outside the subset; the failing line is named.
  const InputError error = expectInputError([&] { pcl::cad_tracking::loadRosCameraInfoYaml(path); }, path);
  EXPECT_EQ(error.line(), 16);

  const std::string fixed =
      write("variants_fixed.yml",
            replaced(std::string(std::istreambuf_iterator<char>(std::ifstream(path).rdbuf()), {}),
                     "distortion_coefficients: {}\r\n",
                     "distortion_coefficients:\r\n  rows: 1\r\n  cols: 5\r\n  data: [-0.01, 0.02, 0, 0, +1e-3]\r\n"
                     "depth_scale_m_per_unit: 0.0002\r\n"));
  const CameraIntrinsics intrinsics = pcl::cad_tracking::loadRosCameraInfoYaml(fixed);
  EXPECT_EQ(intrinsics.width, 320);
  EXPECT_DOUBLE_EQ(intrinsics.fx, 262.5);
  EXPECT_DOUBLE_EQ(intrinsics.cy, 119.5);
  EXPECT_DOUBLE_EQ(intrinsics.distortion.k1, -0.01);
  EXPECT_DOUBLE_EQ(intrinsics.distortion.k3, 0.001);
  EXPECT_DOUBLE_EQ(intrinsics.depth_scale_m_per_unit, 0.0002);
}

TEST_F(CameraIntrinsicsIoTest, RosMissingAndEmptyFiles)
{
  const std::string missing = (dir_ / "no_such_file.yaml").string();
  EXPECT_TRUE(
      contains(expectInputError([&] { pcl::cad_tracking::loadRosCameraInfoYaml(missing); }, missing), "cannot open"));
  const std::string empty = write("empty.yaml", "");
  EXPECT_TRUE(contains(expectInputError([&] { pcl::cad_tracking::loadRosCameraInfoYaml(empty); }, empty), "empty"));
  const std::string comments = write("comments.yaml", "# nothing here\n\n");
  expectInputError([&] { pcl::cad_tracking::loadRosCameraInfoYaml(comments); }, comments);
}

TEST_F(CameraIntrinsicsIoTest, RosMissingKeysAreNamed)
{
  const std::string no_matrix = write("no_matrix.yaml", replaced(valid_ros_yaml, "camera_matrix:", "kamera_matrix:"));
  EXPECT_TRUE(contains(expectInputError([&] { pcl::cad_tracking::loadRosCameraInfoYaml(no_matrix); }, no_matrix),
                       "missing key 'camera_matrix'"));

  const std::string no_width = write("no_width.yaml", replaced(valid_ros_yaml, "image_width: 640\n", ""));
  EXPECT_TRUE(contains(expectInputError([&] { pcl::cad_tracking::loadRosCameraInfoYaml(no_width); }, no_width),
                       "'image_width'"));

  // Without distortion_model, camera_calibration_parsers assumes plumb_bob (older files); so does this reader.
  const std::string no_model =
      write("no_model.yaml", replaced(replaced(valid_ros_yaml, "distortion_model: plumb_bob\n", ""),
                                      "data: [0, 0, 0, 0, 0]", "data: [0.05, -0.1, 0.001, 0.002, 0.03]"));
  const CameraIntrinsics assumed_plumb_bob = pcl::cad_tracking::loadRosCameraInfoYaml(no_model);
  EXPECT_DOUBLE_EQ(assumed_plumb_bob.fx, 525.0);
  EXPECT_DOUBLE_EQ(assumed_plumb_bob.distortion.k1, 0.05);
  EXPECT_DOUBLE_EQ(assumed_plumb_bob.distortion.k2, -0.1);
  EXPECT_DOUBLE_EQ(assumed_plumb_bob.distortion.p1, 0.001);
  EXPECT_DOUBLE_EQ(assumed_plumb_bob.distortion.p2, 0.002);
  EXPECT_DOUBLE_EQ(assumed_plumb_bob.distortion.k3, 0.03);

  const std::string no_coefficients =
      write("no_coefficients.yaml",
            replaced(valid_ros_yaml, "distortion_coefficients:\n  rows: 1\n  cols: 5\n  data: [0, 0, 0, 0, 0]\n", ""));
  EXPECT_TRUE(
      contains(expectInputError([&] { pcl::cad_tracking::loadRosCameraInfoYaml(no_coefficients); }, no_coefficients),
               "missing key 'distortion_coefficients'"));

  // A key missing inside a matrix is reported at the matrix' line (camera_matrix is line 4).
  const std::string no_data =
      write("no_data.yaml", replaced(valid_ros_yaml, "  data: [525, 0, 319.5, 0, 525, 239.5, 0, 0, 1]\n", ""));
  const InputError error = expectInputError([&] { pcl::cad_tracking::loadRosCameraInfoYaml(no_data); }, no_data);
  EXPECT_EQ(error.line(), 4);
  EXPECT_TRUE(contains(error, "'data'")) << error.what();
  EXPECT_TRUE(contains(error, ":4: ")) << error.what();
}

TEST_F(CameraIntrinsicsIoTest, RosWrongSizesAndValues)
{
  const std::string short_k =
      write("short_k.yaml", replaced(valid_ros_yaml, "[525, 0, 319.5, 0, 525, 239.5, 0, 0, 1]", "[525, 0, 319.5]"));
  InputError error = expectInputError([&] { pcl::cad_tracking::loadRosCameraInfoYaml(short_k); }, short_k);
  EXPECT_EQ(error.line(), 7);
  EXPECT_TRUE(contains(error, "3 values, expected 9")) << error.what();

  const std::string wrong_rows = write("wrong_rows.yaml", replaced(valid_ros_yaml, "  rows: 3\n", "  rows: 4\n"));
  error = expectInputError([&] { pcl::cad_tracking::loadRosCameraInfoYaml(wrong_rows); }, wrong_rows);
  EXPECT_EQ(error.line(), 5);

  const std::string four_d = write(
      "four_d.yaml", replaced(valid_ros_yaml, "  cols: 5\n  data: [0, 0, 0, 0, 0]", "  cols: 4\n  data: [0, 0, 0, 0]"));
  error = expectInputError([&] { pcl::cad_tracking::loadRosCameraInfoYaml(four_d); }, four_d);
  EXPECT_EQ(error.line(), 10);

  // A non-numeric value on a continuation line of a multi-line sequence is reported at that line.
  const std::string not_number =
      write("not_number.yaml", replaced(valid_ros_yaml, "[525, 0, 319.5, 0, 525, 239.5, 0, 0, 1]",
                                        "[525, 0, 319.5,\n         0, 525, 239.5,\n         0, zero, 1]"));
  error = expectInputError([&] { pcl::cad_tracking::loadRosCameraInfoYaml(not_number); }, not_number);
  EXPECT_EQ(error.line(), 9);
  EXPECT_TRUE(contains(error, "'zero'")) << error.what();

  const std::string bad_width =
      write("bad_width.yaml", replaced(valid_ros_yaml, "image_width: 640", "image_width: 6.4e2"));
  EXPECT_EQ(expectInputError([&] { pcl::cad_tracking::loadRosCameraInfoYaml(bad_width); }, bad_width).line(), 1);

  const std::string skew =
      write("skew.yaml", replaced(valid_ros_yaml, "[525, 0, 319.5, 0, 525", "[525, 0.5, 319.5, 0, 525"));
  EXPECT_TRUE(contains(expectInputError([&] { pcl::cad_tracking::loadRosCameraInfoYaml(skew); }, skew), "skew"));

  // yaml-cpp reports an unclosed flow sequence where it finds the next key (line 8), no earlier than line 7.
  const std::string unclosed =
      write("unclosed.yaml", replaced(valid_ros_yaml, "[525, 0, 319.5, 0, 525, 239.5, 0, 0, 1]", "[525, 0, 319.5"));
  error = expectInputError([&] { pcl::cad_tracking::loadRosCameraInfoYaml(unclosed); }, unclosed);
  EXPECT_GE(error.line(), 7);
  EXPECT_TRUE(contains(error, "malformed YAML")) << error.what();

  const std::string tab = write("tab.yaml", replaced(valid_ros_yaml, "  rows: 1\n", "\trows: 1\n"));
  EXPECT_EQ(expectInputError([&] { pcl::cad_tracking::loadRosCameraInfoYaml(tab); }, tab).line(), 10);

  const std::string duplicate = write("duplicate.yaml", std::string(valid_ros_yaml) + "image_height: 480\n");
  EXPECT_TRUE(contains(expectInputError([&] { pcl::cad_tracking::loadRosCameraInfoYaml(duplicate); }, duplicate),
                       "duplicate key 'image_height'"));
}

TEST_F(CameraIntrinsicsIoTest, RosUnsupportedDistortionModels)
{
  const std::string equidistant =
      write("equidistant.yaml", replaced(replaced(valid_ros_yaml, "plumb_bob", "equidistant"),
                                         "  cols: 5\n  data: [0, 0, 0, 0, 0]", "  cols: 4\n  data: [0, 0, 0, 0]"));
  InputError error = expectInputError([&] { pcl::cad_tracking::loadRosCameraInfoYaml(equidistant); }, equidistant);
  EXPECT_TRUE(contains(error, "unsupported distortion model 'equidistant'")) << error.what();
  EXPECT_EQ(error.line(), 8);

  const std::string rational =
      write("rational.yaml",
            replaced(replaced(valid_ros_yaml, "plumb_bob", "rational_polynomial"), "  cols: 5\n  data: [0, 0, 0, 0, 0]",
                     "  cols: 8\n  data: [0.1, 0, 0, 0, 0, 0.2, 0, 0]"));
  error = expectInputError([&] { pcl::cad_tracking::loadRosCameraInfoYaml(rational); }, rational);
  EXPECT_TRUE(contains(error, "'rational_polynomial'")) << error.what();
}

TEST_F(CameraIntrinsicsIoTest, RosValidationFailuresNameTheFile)
{
  const std::string zero_fx =
      write("zero_fx.yaml", replaced(valid_ros_yaml, "[525, 0, 319.5, 0, 525", "[0, 0, 319.5, 0, 525"));
  EXPECT_TRUE(contains(expectInputError([&] { pcl::cad_tracking::loadRosCameraInfoYaml(zero_fx); }, zero_fx), "focal"));
  const std::string negative_fx =
      write("negative_fx.yaml", replaced(valid_ros_yaml, "[525, 0, 319.5, 0, 525", "[525, 0, 319.5, 0, -525"));
  EXPECT_TRUE(
      contains(expectInputError([&] { pcl::cad_tracking::loadRosCameraInfoYaml(negative_fx); }, negative_fx), "focal"));
  const std::string huge = write("huge.yaml", replaced(valid_ros_yaml, "image_width: 640", "image_width: 100000"));
  EXPECT_TRUE(contains(expectInputError([&] { pcl::cad_tracking::loadRosCameraInfoYaml(huge); }, huge), "image size"));
  const std::string bad_scale =
      write("bad_scale.yaml", std::string(valid_ros_yaml) + "depth_scale_m_per_unit: -0.001\n");
  EXPECT_TRUE(contains(expectInputError([&] { pcl::cad_tracking::loadRosCameraInfoYaml(bad_scale); }, bad_scale),
                       "depth scale"));
}

TEST_F(CameraIntrinsicsIoTest, SaveRejectsInvalidIntrinsics)
{
  CameraIntrinsics invalid; // fx = 0
  EXPECT_THROW(pcl::cad_tracking::saveRosCameraInfoYaml((dir_ / "x.yaml").string(), invalid), std::invalid_argument);
}

// ---------------------------------------------------------------------------------------------------------------
// ViSP XML

TEST_F(CameraIntrinsicsIoTest, VispTrackerConfigCastleSimu)
{
  const std::string path = visp_mbt_dir + "/Castle-simu/Config/chateau_depth.xml";
  const CameraIntrinsics intrinsics = pcl::cad_tracking::loadVispCameraXml(path, 640, 480);
  EXPECT_DOUBLE_EQ(intrinsics.fx, 700.0);
  EXPECT_DOUBLE_EQ(intrinsics.fy, 700.0);
  EXPECT_DOUBLE_EQ(intrinsics.cx, 320.0); // ViSP's u0: integer pixel centres, as ours
  EXPECT_DOUBLE_EQ(intrinsics.cy, 240.0);
  EXPECT_EQ(intrinsics.width, 640);
  EXPECT_EQ(intrinsics.height, 480);
  EXPECT_TRUE(intrinsics.distortion.isZero());

  // The configuration carries no image size: without one it cannot describe a camera.
  const InputError error = expectInputError([&] { pcl::cad_tracking::loadVispCameraXml(path); }, path);
  EXPECT_TRUE(contains(error, "must be given")) << error.what();
}

TEST_F(CameraIntrinsicsIoTest, VispTrackerConfigCastel)
{
  const CameraIntrinsics intrinsics =
      pcl::cad_tracking::loadCameraIntrinsics(visp_mbt_dir + "/castel/chateau_depth.xml", 640, 480);
  EXPECT_DOUBLE_EQ(intrinsics.fx, 476.0536193848);
  EXPECT_DOUBLE_EQ(intrinsics.fy, 476.0534973145);
  EXPECT_DOUBLE_EQ(intrinsics.cx, 311.4845581055);
  EXPECT_DOUBLE_EQ(intrinsics.cy, 246.2832336426);
  EXPECT_TRUE(intrinsics.distortion.isZero());
}

TEST_F(CameraIntrinsicsIoTest, VispParserCameraFile)
{
  const std::string path = camera_data_dir + "/visp_camera.xml";
  // Both models present: the one without distortion unless asked otherwise.
  const CameraIntrinsics plain = pcl::cad_tracking::loadVispCameraXml(path);
  EXPECT_DOUBLE_EQ(plain.fx, 582.7315);
  EXPECT_DOUBLE_EQ(plain.fy, 580.6412);
  EXPECT_DOUBLE_EQ(plain.cx, 326.6087);
  EXPECT_DOUBLE_EQ(plain.cy, 215.0127);
  EXPECT_EQ(plain.width, 640);
  EXPECT_EQ(plain.height, 480);
  EXPECT_TRUE(plain.distortion.isZero());

  const CameraIntrinsics distorted = pcl::cad_tracking::loadVispCameraXml(path, 0, 0, VispCameraModel::with_distortion);
  EXPECT_DOUBLE_EQ(distorted.fx, 561.2043);
  EXPECT_DOUBLE_EQ(distorted.cx, 327.3116);
  EXPECT_DOUBLE_EQ(distorted.distortion.k1, -0.2147); // kud; kdu is ViSP's approximate inverse and unused
  EXPECT_EQ(distorted.distortion.k2, 0.0);
  EXPECT_EQ(distorted.distortion.p1, 0.0);
  EXPECT_EQ(distorted.distortion.p2, 0.0);
  EXPECT_EQ(distorted.distortion.k3, 0.0);
  // ViSP's forward model u = u0 + px x (1 + kud r^2) is reproduced exactly.
  const Eigen::Vector2d xy(0.3, -0.2);
  const Eigen::Vector2d xy_distorted = distorted.distortion.distort(xy);
  const double r2 = 0.3 * 0.3 + 0.2 * 0.2;
  EXPECT_NEAR(distorted.cx + distorted.fx * xy_distorted.x(), 327.3116 + 561.2043 * 0.3 * (1.0 - 0.2147 * r2), 1e-12);

  // The size in the file must agree with the one asked for.
  EXPECT_EQ(pcl::cad_tracking::loadCameraIntrinsics(path, 640, 480).fx, 582.7315);
  const InputError error = expectInputError([&] { pcl::cad_tracking::loadVispCameraXml(path, 320, 240); }, path);
  EXPECT_TRUE(contains(error, "640 x 480")) << error.what();
}

TEST_F(CameraIntrinsicsIoTest, VispParserCameraFileVariants)
{
  const std::string camera = R"(<camera><name>c</name><image_width>%W</image_width><image_height>%H</image_height>
    <model><type>perspectiveProjWithDistortion</type><px>%P</px><py>500</py><u0>160</u0><v0>120</v0>
    <kud>-0.1</kud><kdu>0.1</kdu></model></camera>)";
  const auto cameraXml = [&camera](const std::string& width, const std::string& height, const std::string& px) {
    return replaced(replaced(replaced(camera, "%W", width), "%H", height), "%P", px);
  };
  // Only the distortion model present: it is taken even though the plain one is preferred.
  const std::string two_sizes =
      write("two_sizes.xml", "<root>" + cameraXml("320", "240", "250") + cameraXml("640", "480", "500") + "</root>");
  const CameraIntrinsics small = pcl::cad_tracking::loadVispCameraXml(two_sizes, 320, 240);
  EXPECT_DOUBLE_EQ(small.fx, 250.0);
  EXPECT_DOUBLE_EQ(small.distortion.k1, -0.1);
  EXPECT_DOUBLE_EQ(pcl::cad_tracking::loadVispCameraXml(two_sizes, 640, 480).fx, 500.0);
  EXPECT_TRUE(contains(expectInputError([&] { pcl::cad_tracking::loadVispCameraXml(two_sizes); }, two_sizes),
                       "2 <camera> elements"));

  const std::string not_number = write("not_number.xml", "<root>" + cameraXml("640", "480", "abc") + "</root>");
  EXPECT_TRUE(
      contains(expectInputError([&] { pcl::cad_tracking::loadVispCameraXml(not_number); }, not_number), "<px>"));

  const std::string kannala = write("kannala.xml", "<root><camera><image_width>640</image_width>"
                                                   "<image_height>480</image_height><model>"
                                                   "<type>ProjWithKannalaBrandtDistortion</type><px>500</px></model>"
                                                   "</camera></root>");
  EXPECT_TRUE(contains(expectInputError([&] { pcl::cad_tracking::loadVispCameraXml(kannala); }, kannala),
                       "ProjWithKannalaBrandtDistortion"));
}

TEST_F(CameraIntrinsicsIoTest, VispBadInput)
{
  const std::string missing = (dir_ / "missing.xml").string();
  expectInputError([&] { pcl::cad_tracking::loadVispCameraXml(missing, 640, 480); }, missing);
  const std::string empty = write("empty.xml", "");
  expectInputError([&] { pcl::cad_tracking::loadVispCameraXml(empty, 640, 480); }, empty);

  const std::string malformed = write("malformed.xml", "<?xml version=\"1.0\"?>\n<conf>\n  <camera>\n"
                                                       "    <px>700</px>\n  </conf>\n");
  const InputError error =
      expectInputError([&] { pcl::cad_tracking::loadVispCameraXml(malformed, 640, 480); }, malformed);
  EXPECT_GT(error.line(), 0) << error.what();
  EXPECT_TRUE(contains(error, "malformed XML")) << error.what();

  const std::string no_py = write("no_py.xml", "<conf><camera><px>700</px><u0>320</u0><v0>240</v0></camera></conf>");
  EXPECT_TRUE(
      contains(expectInputError([&] { pcl::cad_tracking::loadVispCameraXml(no_py, 640, 480); }, no_py), "<py>"));

  const std::string zero_px =
      write("zero_px.xml", "<conf><camera><px>0</px><py>700</py><u0>320</u0><v0>240</v0></camera></conf>");
  EXPECT_TRUE(
      contains(expectInputError([&] { pcl::cad_tracking::loadVispCameraXml(zero_px, 640, 480); }, zero_px), "focal"));

  const std::string other = write("other.xml", "<settings><camera/></settings>");
  expectInputError([&] { pcl::cad_tracking::loadVispCameraXml(other, 640, 480); }, other);
}

TEST_F(CameraIntrinsicsIoTest, DispatchOnExtension)
{
  EXPECT_DOUBLE_EQ(pcl::cad_tracking::loadCameraIntrinsics(camera_data_dir + "/ros_camera_info.yaml").fx, 571.26012);
  const std::string upper = write("CALIB.YML", valid_ros_yaml);
  EXPECT_DOUBLE_EQ(pcl::cad_tracking::loadCameraIntrinsics(upper).fx, 525.0);
  EXPECT_TRUE(contains(expectInputError([&] { pcl::cad_tracking::loadCameraIntrinsics(upper, 320, 240); }, upper),
                       "640 x 480"));
  // .txt is rs-enumerate-devices' output: a ROS file under that name is rejected as such.
  const std::string text = write("calib.txt", valid_ros_yaml);
  EXPECT_TRUE(contains(expectInputError([&] { pcl::cad_tracking::loadCameraIntrinsics(text); }, text),
                       "rs-enumerate-devices -c"));
  const std::string unknown = write("calib.ini", valid_ros_yaml);
  const InputError error = expectInputError([&] { pcl::cad_tracking::loadCameraIntrinsics(unknown); }, unknown);
  EXPECT_TRUE(contains(error, "unknown calibration file extension '.ini'")) << error.what();
  for (const char* format : {"ROS camera_info", "OpenCV FileStorage", "ViSP", "Open3D", "RealSense", ".txt"})
    EXPECT_TRUE(contains(error, format)) << format << ": " << error.what();
}

// ---------------------------------------------------------------------------------------------------------------
// ROS YAML as the tools write it, through yaml-cpp

TEST_F(CameraIntrinsicsIoTest, RosBlockSequencesAsPyYamlWritesThem)
{
  // yaml.safe_dump of a camera_info dictionary: sorted keys, block sequences ("- 385.09...") for every matrix.
  const std::string path = camera_data_dir + "/ros_camera_info_pyyaml.yaml";
  const CameraIntrinsics intrinsics = pcl::cad_tracking::loadRosCameraInfoYaml(path);
  EXPECT_EQ(intrinsics.width, 640);
  EXPECT_EQ(intrinsics.height, 480);
  EXPECT_DOUBLE_EQ(intrinsics.fx, 385.0913391113281);
  EXPECT_DOUBLE_EQ(intrinsics.fy, 385.0913391113281);
  EXPECT_DOUBLE_EQ(intrinsics.cx, 321.3558044433594);
  EXPECT_DOUBLE_EQ(intrinsics.cy, 237.2817840576172);
  EXPECT_DOUBLE_EQ(intrinsics.distortion.k1, 0.0021);
  EXPECT_DOUBLE_EQ(intrinsics.distortion.k2, -0.0158);
  EXPECT_DOUBLE_EQ(intrinsics.distortion.p1, 0.00037);
  EXPECT_DOUBLE_EQ(intrinsics.distortion.p2, -0.00042);
  EXPECT_DOUBLE_EQ(intrinsics.distortion.k3, 0.0);
  EXPECT_DOUBLE_EQ(pcl::cad_tracking::loadCameraIntrinsics(path, 640, 480).cy, 237.2817840576172);
}

TEST_F(CameraIntrinsicsIoTest, RosAsCameraCalibrationParsersWritesIt)
{
  // writeCalibrationYml(): yaml-cpp's emitter, flow sequences on one line, integers where the value is whole.
  const std::string path = camera_data_dir + "/ros_camera_info_parsers.yaml";
  const CameraIntrinsics intrinsics = pcl::cad_tracking::loadCameraIntrinsics(path);
  EXPECT_EQ(intrinsics.width, 1280);
  EXPECT_EQ(intrinsics.height, 720);
  EXPECT_DOUBLE_EQ(intrinsics.fx, 912.34173583984375);
  EXPECT_DOUBLE_EQ(intrinsics.fy, 911.01593017578125);
  EXPECT_DOUBLE_EQ(intrinsics.cx, 645.27911376953125);
  EXPECT_DOUBLE_EQ(intrinsics.cy, 363.4852294921875);
  EXPECT_DOUBLE_EQ(intrinsics.distortion.k1, 0.12241);
  EXPECT_DOUBLE_EQ(intrinsics.distortion.k2, -0.25634);
  EXPECT_DOUBLE_EQ(intrinsics.distortion.p1, 0.00071);
  EXPECT_DOUBLE_EQ(intrinsics.distortion.p2, -0.00113);
  EXPECT_DOUBLE_EQ(intrinsics.distortion.k3, 0.11252);
  const InputError error = expectInputError([&] { pcl::cad_tracking::loadCameraIntrinsics(path, 640, 480); }, path);
  EXPECT_TRUE(contains(error, "1280 x 720")) << error.what();
  EXPECT_TRUE(contains(error, "640 x 480")) << error.what();
}

TEST_F(CameraIntrinsicsIoTest, RosYamlFeaturesTheHandParserRejected)
{
  // A %YAML 1.2 directive, document markers, an anchor and alias, flow mappings, block sequences, comments.
  const std::string path = write("features.yaml", "%YAML 1.2\n"
                                                  "---\n"
                                                  "image_width: 320\n"
                                                  "image_height: 240\n"
                                                  "camera_matrix: {rows: 3, cols: 3, data: [262, 0, 159.5, 0, 262,\n"
                                                  "                                         119.5, 0, 0, 1]}\n"
                                                  "distortion_model: plumb_bob\n"
                                                  "distortion_coefficients:\n"
                                                  "  rows: 1\n"
                                                  "  cols: 5\n"
                                                  "  data:\n"
                                                  "    - -0.02  # k1\n"
                                                  "    - 4.5e-3\n"
                                                  "    - 0\n"
                                                  "    - 0\n"
                                                  "    - 0\n"
                                                  "rectification_matrix: &identity\n"
                                                  "  rows: 3\n"
                                                  "  cols: 3\n"
                                                  "  data: [1, 0, 0, 0, 1, 0, 0, 0, 1]\n"
                                                  "unused_copy: *identity\n"
                                                  "...\n");
  const CameraIntrinsics intrinsics = pcl::cad_tracking::loadRosCameraInfoYaml(path);
  EXPECT_EQ(intrinsics.width, 320);
  EXPECT_EQ(intrinsics.height, 240);
  EXPECT_DOUBLE_EQ(intrinsics.fx, 262.0);
  EXPECT_DOUBLE_EQ(intrinsics.fy, 262.0);
  EXPECT_DOUBLE_EQ(intrinsics.cx, 159.5);
  EXPECT_DOUBLE_EQ(intrinsics.cy, 119.5);
  EXPECT_DOUBLE_EQ(intrinsics.distortion.k1, -0.02);
  EXPECT_DOUBLE_EQ(intrinsics.distortion.k2, 0.0045);

  // rational_polynomial whose k4, k5, k6 are zero is plumb_bob exactly.
  const std::string rational =
      write("rational_zero.yaml",
            replaced(replaced(valid_ros_yaml, "plumb_bob", "rational_polynomial"), "  cols: 5\n  data: [0, 0, 0, 0, 0]",
                     "  cols: 8\n  data: [0.1, -0.2, 0, 0, 0.3, 0, 0, 0]"));
  const CameraIntrinsics from_rational = pcl::cad_tracking::loadRosCameraInfoYaml(rational);
  EXPECT_DOUBLE_EQ(from_rational.distortion.k1, 0.1);
  EXPECT_DOUBLE_EQ(from_rational.distortion.k2, -0.2);
  EXPECT_DOUBLE_EQ(from_rational.distortion.k3, 0.3);
}

TEST_F(CameraIntrinsicsIoTest, RosWrongTypesAndNonNumbers)
{
  const std::string k_data = "[525, 0, 319.5, 0, 525, 239.5, 0, 0, 1]";

  // Numbers only: a quoted '525' is a string in YAML.
  const std::string quoted =
      write("quoted.yaml", replaced(valid_ros_yaml, k_data, "['525', 0, 319.5, 0, 525, 239.5, 0, 0, 1]"));
  InputError error = expectInputError([&] { pcl::cad_tracking::loadRosCameraInfoYaml(quoted); }, quoted);
  EXPECT_TRUE(contains(error, "'camera_matrix.data' value 1 must be a finite number, got the string \"525\""))
      << error.what();
  EXPECT_EQ(error.line(), 7);

  const std::string nan =
      write("nan.yaml", replaced(valid_ros_yaml, k_data, "[.nan, 0, 319.5, 0, 525, 239.5, 0, 0, 1]"));
  error = expectInputError([&] { pcl::cad_tracking::loadRosCameraInfoYaml(nan); }, nan);
  EXPECT_TRUE(contains(error, "'camera_matrix.data' value 1 must be a finite number, got '.nan'")) << error.what();

  const std::string inf =
      write("inf.yaml", replaced(valid_ros_yaml, k_data, "[525, 0, 1e999, 0, 525, 239.5, 0, 0, 1]"));
  EXPECT_TRUE(contains(expectInputError([&] { pcl::cad_tracking::loadRosCameraInfoYaml(inf); }, inf), "'1e999'"));

  // A mapping where the sequence belongs, a sequence where the mapping belongs.
  const std::string map_data = write("map_data.yaml", replaced(valid_ros_yaml, k_data, "{a: 1}"));
  error = expectInputError([&] { pcl::cad_tracking::loadRosCameraInfoYaml(map_data); }, map_data);
  EXPECT_TRUE(contains(error, "'camera_matrix.data' must be a sequence of numbers, got a mapping")) << error.what();
  EXPECT_EQ(error.line(), 7);

  const std::string seq_matrix =
      write("seq_matrix.yaml", replaced(valid_ros_yaml, "camera_matrix:\n  rows: 3\n  cols: 3\n  data: " + k_data,
                                        "camera_matrix: " + k_data));
  error = expectInputError([&] { pcl::cad_tracking::loadRosCameraInfoYaml(seq_matrix); }, seq_matrix);
  EXPECT_TRUE(contains(error, "'camera_matrix' must be a mapping with rows, cols and data, got a sequence"))
      << error.what();
  EXPECT_EQ(error.line(), 4);

  const std::string list_width =
      write("list_width.yaml", replaced(valid_ros_yaml, "image_width: 640", "image_width: [640]"));
  EXPECT_TRUE(contains(expectInputError([&] { pcl::cad_tracking::loadRosCameraInfoYaml(list_width); }, list_width),
                       "'image_width' must be an integer, got a sequence"));

  const std::string top_sequence = write("top_sequence.yaml", "- 1\n- 2\n");
  EXPECT_TRUE(contains(expectInputError([&] { pcl::cad_tracking::loadRosCameraInfoYaml(top_sequence); }, top_sequence),
                       "must hold a YAML mapping"));

  const std::string two_documents = write("two_documents.yaml", std::string(valid_ros_yaml) + "---\n" + valid_ros_yaml);
  EXPECT_TRUE(
      contains(expectInputError([&] { pcl::cad_tracking::loadRosCameraInfoYaml(two_documents); }, two_documents),
               "second YAML document"));

  const std::string camera_name =
      write("camera_name.yaml", replaced(valid_ros_yaml, "camera_name: depth", "camera_name: {a: b}"));
  EXPECT_TRUE(contains(expectInputError([&] { pcl::cad_tracking::loadRosCameraInfoYaml(camera_name); }, camera_name),
                       "'camera_name' must be a single value"));
}

// ---------------------------------------------------------------------------------------------------------------
// OpenCV FileStorage

TEST_F(CameraIntrinsicsIoTest, OpenCvYamlAsCameraCalibrationWritesIt)
{
  // The tutorial's camera_calibration.cpp (OpenCV 4): %YAML:1.0, ---, calibration_time, nr_of_frames, flags with
  // its comment, fisheye_model: 0, !!opencv-matrix K and a 5 x 1 distortion, then errors, extrinsics and points.
  const std::string path = camera_data_dir + "/opencv_camera_calibration.yml";
  for (const CameraIntrinsics& intrinsics :
       {pcl::cad_tracking::loadOpenCvCameraFile(path), pcl::cad_tracking::loadCameraIntrinsics(path, 640, 480)}) {
    EXPECT_EQ(intrinsics.width, 640);
    EXPECT_EQ(intrinsics.height, 480);
    EXPECT_DOUBLE_EQ(intrinsics.fx, 618.32467937469482);
    EXPECT_DOUBLE_EQ(intrinsics.fy, 617.71514892578125);
    EXPECT_DOUBLE_EQ(intrinsics.cx, 321.97357177734375); // OpenCV's pixel centres are ours: no shift
    EXPECT_DOUBLE_EQ(intrinsics.cy, 242.39944458007812);
    EXPECT_DOUBLE_EQ(intrinsics.distortion.k1, 0.11826340518295765);
    EXPECT_DOUBLE_EQ(intrinsics.distortion.k2, -0.24911063271951933);
    EXPECT_DOUBLE_EQ(intrinsics.distortion.p1, -0.0012107335090306075);
    EXPECT_DOUBLE_EQ(intrinsics.distortion.p2, 0.00068740467436872617);
    EXPECT_DOUBLE_EQ(intrinsics.distortion.k3, 0.1031722993850708);
    EXPECT_DOUBLE_EQ(intrinsics.depth_scale_m_per_unit, 0.001);
  }
  const InputError error = expectInputError([&] { pcl::cad_tracking::loadCameraIntrinsics(path, 1280, 720); }, path);
  EXPECT_TRUE(contains(error, "640 x 480")) << error.what();
  EXPECT_TRUE(contains(error, "1280 x 720")) << error.what();
}

TEST_F(CameraIntrinsicsIoTest, OpenCvXmlAsCalibrationSampleWritesIt)
{
  // samples/cpp/calibration.cpp with an .xml output name: <opencv_storage>, type_id="opencv-matrix", data as text.
  const std::string path = camera_data_dir + "/opencv_calibration.xml";
  for (const CameraIntrinsics& intrinsics :
       {pcl::cad_tracking::loadOpenCvCameraFile(path), pcl::cad_tracking::loadCameraIntrinsics(path)}) {
    EXPECT_EQ(intrinsics.width, 1280);
    EXPECT_EQ(intrinsics.height, 720);
    EXPECT_DOUBLE_EQ(intrinsics.fx, 920.41836547851562);
    EXPECT_DOUBLE_EQ(intrinsics.fy, 919.44622802734375);
    EXPECT_DOUBLE_EQ(intrinsics.cx, 640.36541748046875);
    EXPECT_DOUBLE_EQ(intrinsics.cy, 361.73648071289062);
    EXPECT_DOUBLE_EQ(intrinsics.distortion.k1, 0.14571305364370346);
    EXPECT_DOUBLE_EQ(intrinsics.distortion.k2, -0.47521743178367615);
    EXPECT_DOUBLE_EQ(intrinsics.distortion.p1, -0.00081628764746710658);
    EXPECT_DOUBLE_EQ(intrinsics.distortion.p2, 0.0012071429099887609);
    EXPECT_DOUBLE_EQ(intrinsics.distortion.k3, 0.41730180382728577);
  }
  const InputError error = expectInputError([&] { pcl::cad_tracking::loadCameraIntrinsics(path, 640, 480); }, path);
  EXPECT_TRUE(contains(error, "1280 x 720")) << error.what();
}

namespace {

/** An OpenCV YAML file with the given matrix names, distortion shape and data. */
std::string
opencvYaml(const std::string& k_name, const std::string& d_name, const std::string& d_shape, const std::string& d_data,
           const std::string& extra = "image_width: 640\nimage_height: 480\n")
{
  return "%YAML:1.0\n---\n" + extra + k_name +
         ": !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ 5.25e+02, 0., 3.195e+02, 0., 5.25e+02,\n"
         "       2.395e+02, 0., 0., 1. ]\n" +
         d_name + ": !!opencv-matrix\n" + d_shape + "   dt: d\n   data: [ " + d_data + " ]\n";
}

} // namespace

TEST_F(CameraIntrinsicsIoTest, OpenCvVariantsOfTheSamples)
{
  // The OpenCV 2.4 tutorial: no "---", capitalised keys, three-digit exponents.
  const std::string old_tutorial =
      write("out_camera_data.yml",
            "%YAML:1.0\ncalibration_Time: \"08/19/11 20:44:38\"\nnrOfFrames: 8\nimage_Width: 640\nimage_Height: 480\n"
            "flagValue: 14\nCamera_Matrix: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n"
            "   data: [ 6.5746697810243404e+002, 0., 3.1950000000000000e+002, 0.,\n"
            "       6.5746697810243404e+002, 2.3950000000000000e+002, 0., 0., 1. ]\n"
            "Distortion_Coefficients: !!opencv-matrix\n   rows: 5\n   cols: 1\n   dt: d\n"
            "   data: [ -4.1802327018241026e-001, 5.0715243805833121e-001, 0., 0.,\n"
            "       -5.7843596847939704e-001 ]\n");
  CameraIntrinsics intrinsics = pcl::cad_tracking::loadCameraIntrinsics(old_tutorial);
  EXPECT_DOUBLE_EQ(intrinsics.fx, 657.46697810243404);
  EXPECT_DOUBLE_EQ(intrinsics.cx, 319.5);
  EXPECT_DOUBLE_EQ(intrinsics.cy, 239.5);
  EXPECT_DOUBLE_EQ(intrinsics.distortion.k1, -0.41802327018241026);
  EXPECT_DOUBLE_EQ(intrinsics.distortion.k3, -0.57843596847939704);

  // cameraMatrix / distCoeffs with OpenCV's 4-coefficient layout k1, k2, p1, p2.
  const std::string four = write(
      "four.yml", opencvYaml("cameraMatrix", "distCoeffs", "   rows: 1\n   cols: 4\n", "-0.1, 0.05, 1e-3, -2e-3"));
  intrinsics = pcl::cad_tracking::loadOpenCvCameraFile(four);
  EXPECT_DOUBLE_EQ(intrinsics.fx, 525.0);
  EXPECT_DOUBLE_EQ(intrinsics.distortion.k1, -0.1);
  EXPECT_DOUBLE_EQ(intrinsics.distortion.k2, 0.05);
  EXPECT_DOUBLE_EQ(intrinsics.distortion.p1, 0.001);
  EXPECT_DOUBLE_EQ(intrinsics.distortion.p2, -0.002);
  EXPECT_DOUBLE_EQ(intrinsics.distortion.k3, 0.0);

  // 8 coefficients with k4..k6 = 0 (calibration.cpp allocates 8 and fixes k4, k5) are Brown-Conrady exactly.
  const std::string eight =
      write("eight.yml", opencvYaml("camera_matrix", "distortion_coefficients", "   rows: 8\n   cols: 1\n",
                                    "0.1, -0.2, 0., 0., 0.3, 0., 0., 0."));
  EXPECT_DOUBLE_EQ(pcl::cad_tracking::loadCameraIntrinsics(eight).distortion.k3, 0.3);

  // stereo_calib's intrinsics.yml: M1 / D1, no image size (then it must be given).
  const std::string stereo =
      write("intrinsics.yml", opencvYaml("M1", "D1", "   rows: 1\n   cols: 5\n", "0.01, 0., 0., 0., 0.", ""));
  intrinsics = pcl::cad_tracking::loadCameraIntrinsics(stereo, 640, 480);
  EXPECT_EQ(intrinsics.width, 640);
  EXPECT_DOUBLE_EQ(intrinsics.distortion.k1, 0.01);
  EXPECT_TRUE(
      contains(expectInputError([&] { pcl::cad_tracking::loadCameraIntrinsics(stereo); }, stereo), "must be given"));

  // cv::Size written as image_size: [w, h].
  const std::string sized =
      write("sized.yml", opencvYaml("camera_matrix", "distortion_coefficients", "   rows: 1\n   cols: 5\n",
                                    "0., 0., 0., 0., 0.", "image_size: [ 640, 480 ]\n"));
  EXPECT_EQ(pcl::cad_tracking::loadOpenCvCameraFile(sized).height, 480);

  // FileStorage's JSON: the same structure with "type_id".
  const std::string json = write(
      "camera.json",
      "{\n    \"image_width\": 640,\n    \"image_height\": 480,\n    \"camera_matrix\": {\n        \"type_id\": "
      "\"opencv-matrix\",\n        \"rows\": 3,\n        \"cols\": 3,\n        \"dt\": \"d\",\n        \"data\": [ "
      "5.25e+02, 0., 3.195e+02, 0., 5.25e+02, 2.395e+02, 0., 0., 1. ]\n    },\n    \"distortion_coefficients\": {\n "
      "       \"type_id\": \"opencv-matrix\",\n        \"rows\": 5,\n        \"cols\": 1,\n        \"dt\": \"d\",\n   "
      "     \"data\": [ 0.2, 0., 0., 0., 0. ]\n    }\n}\n");
  EXPECT_DOUBLE_EQ(pcl::cad_tracking::loadCameraIntrinsics(json).distortion.k1, 0.2);
}

TEST_F(CameraIntrinsicsIoTest, OpenCvRejections)
{
  const std::string rational =
      write("rational.yml", opencvYaml("camera_matrix", "distortion_coefficients", "   rows: 8\n   cols: 1\n",
                                       "0.1, -0.2, 0., 0., 0.3, 0.01, 0., 0."));
  InputError error = expectInputError([&] { pcl::cad_tracking::loadOpenCvCameraFile(rational); }, rational);
  EXPECT_TRUE(contains(error, "k4 = 0.01")) << error.what();
  EXPECT_TRUE(contains(error, "rational model")) << error.what();

  const std::string tilted =
      write("tilted.yml", opencvYaml("camera_matrix", "distortion_coefficients", "   rows: 1\n   cols: 14\n",
                                     "0.1, 0., 0., 0., 0., 0., 0., 0., 0., 0., 0., 0., 0., 0.002"));
  EXPECT_TRUE(contains(expectInputError([&] { pcl::cad_tracking::loadOpenCvCameraFile(tilted); }, tilted),
                       "tilted sensor model"));

  const std::string six = write("six.yml", opencvYaml("camera_matrix", "distortion_coefficients",
                                                      "   rows: 1\n   cols: 6\n", "0., 0., 0., 0., 0., 0."));
  EXPECT_TRUE(contains(expectInputError([&] { pcl::cad_tracking::loadOpenCvCameraFile(six); }, six), "6 coefficients"));

  const std::string fisheye =
      write("fisheye.yml", opencvYaml("camera_matrix", "distortion_coefficients", "   rows: 4\n   cols: 1\n",
                                      "0.1, 0.01, 0., 0.", "image_width: 640\nimage_height: 480\nfisheye_model: 1\n"));
  error = expectInputError([&] { pcl::cad_tracking::loadOpenCvCameraFile(fisheye); }, fisheye);
  EXPECT_TRUE(contains(error, "fisheye (Kannala-Brandt)")) << error.what();
  EXPECT_EQ(error.line(), 5);

  // OpenCV writes NaN as .Nan.
  const std::string nan = write("nan.yml", opencvYaml("camera_matrix", "distortion_coefficients",
                                                      "   rows: 1\n   cols: 5\n", ".Nan, 0., 0., 0., 0."));
  error = expectInputError([&] { pcl::cad_tracking::loadOpenCvCameraFile(nan); }, nan);
  EXPECT_TRUE(contains(error, "'distortion_coefficients.data' value 1 must be a finite number, got '.Nan'"))
      << error.what();
  EXPECT_EQ(error.line(), 15);

  const std::string short_d = write("short_d.yml", opencvYaml("camera_matrix", "distortion_coefficients",
                                                              "   rows: 1\n   cols: 5\n", "0., 0., 0., 0."));
  EXPECT_TRUE(contains(expectInputError([&] { pcl::cad_tracking::loadOpenCvCameraFile(short_d); }, short_d),
                       "'distortion_coefficients.data' has 4 values, expected 5"));

  const std::string no_d = write("no_d.yml", "%YAML:1.0\n---\nimage_width: 640\nimage_height: 480\n"
                                             "camera_matrix: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n"
                                             "   data: [ 525., 0., 319.5, 0., 525., 239.5, 0., 0., 1. ]\n");
  EXPECT_TRUE(contains(expectInputError([&] { pcl::cad_tracking::loadOpenCvCameraFile(no_d); }, no_d),
                       "missing key 'distortion_coefficients'"));

  const std::string no_k = write("no_k.yml", "%YAML:1.0\n---\nimage_width: 640\n");
  EXPECT_TRUE(
      contains(expectInputError([&] { pcl::cad_tracking::loadOpenCvCameraFile(no_k); }, no_k), "no camera matrix"));

  const std::string both =
      write("both.yml",
            opencvYaml("camera_matrix", "distortion_coefficients", "   rows: 1\n   cols: 5\n", "0., 0., 0., 0., 0.") +
                "M1: !!opencv-matrix\n   rows: 1\n   cols: 1\n   dt: d\n   data: [ 1. ]\n");
  EXPECT_TRUE(contains(expectInputError([&] { pcl::cad_tracking::loadOpenCvCameraFile(both); }, both),
                       "several camera matrices"));

  const std::string scalar_k = write("scalar_k.yml", "%YAML:1.0\n---\ncamera_matrix: 5\ndistortion_coefficients: 0\n");
  EXPECT_TRUE(contains(expectInputError([&] { pcl::cad_tracking::loadOpenCvCameraFile(scalar_k); }, scalar_k),
                       "'camera_matrix' must be an opencv-matrix mapping"));

  const std::string xml_text =
      "<?xml version=\"1.0\"?>\n<opencv_storage>\n<image_width>640</image_width>\n"
      "<image_height>480</image_height>\n<camera_matrix type_id=\"opencv-matrix\">\n"
      "  <rows>3</rows>\n  <cols>3</cols>\n  <dt>d</dt>\n"
      "  <data>525. 0. 319.5 0. 525. 239.5 0. 0. 1.</data></camera_matrix>\n"
      "<distortion_coefficients type_id=\"opencv-matrix\">\n  <rows>5</rows>\n"
      "  <cols>1</cols>\n  <dt>d</dt>\n  <data>0. 0. 0. 0. 0.</data></distortion_coefficients>\n"
      "</opencv_storage>\n";
  EXPECT_DOUBLE_EQ(pcl::cad_tracking::loadCameraIntrinsics(write("ok.xml", xml_text)).cy, 239.5);
  const std::string xml_nan =
      write("nan.xml", replaced(xml_text, "<data>0. 0. 0. 0. 0.</data>", "<data>0. nan 0. 0. 0.</data>"));
  error = expectInputError([&] { pcl::cad_tracking::loadCameraIntrinsics(xml_nan); }, xml_nan);
  EXPECT_TRUE(contains(error, "<distortion_coefficients><data> value 2 must be a finite number, got 'nan'"))
      << error.what();
  const std::string xml_count =
      write("count.xml", replaced(xml_text, "<data>0. 0. 0. 0. 0.</data>", "<data>0. 0.</data>"));
  EXPECT_TRUE(contains(expectInputError([&] { pcl::cad_tracking::loadCameraIntrinsics(xml_count); }, xml_count),
                       "has 2 values, expected 5"));
  const std::string xml_skew = write("skew.xml", replaced(xml_text, "525. 0. 319.5", "525. 1. 319.5"));
  EXPECT_TRUE(
      contains(expectInputError([&] { pcl::cad_tracking::loadCameraIntrinsics(xml_skew); }, xml_skew), "no skew"));
}

// ---------------------------------------------------------------------------------------------------------------
// RealSense

TEST_F(CameraIntrinsicsIoTest, RealSenseEnumerateDevicesText)
{
  // rs-enumerate-devices -c of a D435: device info, stream profiles, then Depth, Color and Infrared intrinsics at
  // two sizes each, and extrinsics.
  const std::string path = camera_data_dir + "/realsense_enumerate_devices.txt";
  const CameraIntrinsics vga = pcl::cad_tracking::loadRealSenseIntrinsics(path, 640, 480);
  EXPECT_EQ(vga.width, 640);
  EXPECT_EQ(vga.height, 480);
  EXPECT_DOUBLE_EQ(vga.fx, 385.091339111328);
  EXPECT_DOUBLE_EQ(vga.fy, 385.091339111328);
  EXPECT_DOUBLE_EQ(vga.cx, 321.355804443359); // librealsense's pixel centres are ours: no shift
  EXPECT_DOUBLE_EQ(vga.cy, 237.281784057617);
  EXPECT_TRUE(vga.distortion.isZero());
  EXPECT_DOUBLE_EQ(vga.depth_scale_m_per_unit, 0.001);

  const CameraIntrinsics hd = pcl::cad_tracking::loadCameraIntrinsics(path, 1280, 720);
  EXPECT_EQ(hd.width, 1280);
  EXPECT_EQ(hd.height, 720);
  EXPECT_DOUBLE_EQ(hd.fx, 641.818908691406);
  EXPECT_DOUBLE_EQ(hd.cx, 642.259643554688);
  EXPECT_DOUBLE_EQ(hd.cy, 355.469635009766);

  const CameraIntrinsics ir = pcl::cad_tracking::loadRealSenseIntrinsics(path, 640, 480, "Infrared 1");
  EXPECT_DOUBLE_EQ(ir.fx, 385.091339111328);

  // Two Depth sizes and none asked for: no guess.
  InputError error = expectInputError([&] { pcl::cad_tracking::loadCameraIntrinsics(path); }, path);
  EXPECT_TRUE(contains(error, "640 x 480 (line 33), 1280 x 720 (line 44)")) << error.what();
  EXPECT_TRUE(contains(error, "pass the image width and height")) << error.what();

  error = expectInputError([&] { pcl::cad_tracking::loadRealSenseIntrinsics(path, 424, 240); }, path);
  EXPECT_TRUE(contains(error, "no \"Depth\" intrinsics for 424 x 240")) << error.what();
  EXPECT_TRUE(contains(error, "640 x 480")) << error.what();
  EXPECT_TRUE(contains(error, "1280 x 720")) << error.what();

  // The colour stream's Inverse Brown Conrady coefficients are not Brown-Conrady.
  error = expectInputError([&] { pcl::cad_tracking::loadRealSenseIntrinsics(path, 640, 480, "Color"); }, path);
  EXPECT_TRUE(contains(error, "unsupported distortion model 'Inverse Brown Conrady'")) << error.what();
  EXPECT_EQ(error.line(), 62);

  error = expectInputError([&] { pcl::cad_tracking::loadRealSenseIntrinsics(path, 640, 480, "Fisheye"); }, path);
  EXPECT_TRUE(contains(error, "\"Color\", \"Infrared 1\", \"Infrared 2\"")) << error.what();
}

namespace {

std::string
realSenseBlock(const std::string& name, const std::string& distortion, const std::string& coeffs,
               const std::string& fx = "385.091339111328")
{
  return " Intrinsic of \"" + name +
         "\" / 640x480 / {Z16}\n  Width:      \t640\n  Height:     \t480\n"
         "  PPX:        \t321.355804443359\n  PPY:        \t237.281784057617\n  Fx:         \t" +
         fx + "\n  Fy:         \t385.091339111328\n  Distortion: \t" + distortion + "\n  Coeffs:     \t" + coeffs +
         "\n\n";
}

} // namespace

TEST_F(CameraIntrinsicsIoTest, RealSenseTextVariantsAndRejections)
{
  // An older librealsense: no FOV line; the only Depth size is taken without being asked for.
  const std::string brown =
      write("brown.txt", realSenseBlock("Depth", "Brown Conrady", "0.1  \t-0.05  \t0.001  \t0.002  \t0.01  "));
  const CameraIntrinsics intrinsics = pcl::cad_tracking::loadCameraIntrinsics(brown);
  EXPECT_DOUBLE_EQ(intrinsics.distortion.k1, 0.1);
  EXPECT_DOUBLE_EQ(intrinsics.distortion.k2, -0.05);
  EXPECT_DOUBLE_EQ(intrinsics.distortion.p1, 0.001);
  EXPECT_DOUBLE_EQ(intrinsics.distortion.p2, 0.002);
  EXPECT_DOUBLE_EQ(intrinsics.distortion.k3, 0.01);

  // Other extensions are recognised by content; zero coefficients make any Brown-Conrady variant exact.
  const std::string log =
      write("devices.log",
            "Intrinsic Parameters:\n\n" + realSenseBlock("Depth", "Inverse Brown Conrady", "0  \t0  \t0  \t0  \t0  "));
  EXPECT_TRUE(pcl::cad_tracking::loadCameraIntrinsics(log).distortion.isZero());

  const std::string nan = write("nan.txt", realSenseBlock("Depth", "Brown Conrady", "0  \t0  \t0  \t0  \t0  ", "nan"));
  InputError error = expectInputError([&] { pcl::cad_tracking::loadCameraIntrinsics(nan); }, nan);
  EXPECT_TRUE(contains(error, "'Fx:' must be a finite number, got 'nan'")) << error.what();
  EXPECT_EQ(error.line(), 6);

  const std::string kannala =
      write("kannala.txt", realSenseBlock("Depth", "Kannala Brandt4", "0  \t0  \t0  \t0  \t0  "));
  EXPECT_TRUE(contains(expectInputError([&] { pcl::cad_tracking::loadCameraIntrinsics(kannala); }, kannala),
                       "unsupported distortion model 'Kannala Brandt4'"));

  const std::string four = write("four.txt", realSenseBlock("Depth", "Brown Conrady", "0  \t0  \t0  \t0  "));
  EXPECT_TRUE(contains(expectInputError([&] { pcl::cad_tracking::loadCameraIntrinsics(four); }, four),
                       "'Coeffs:' must hold 5 numbers"));

  const std::string no_fx = write("no_fx.txt", replaced(realSenseBlock("Depth", "None", "0  \t0  \t0  \t0  \t0  "),
                                                        "  Fx:         \t385.091339111328\n", ""));
  EXPECT_TRUE(
      contains(expectInputError([&] { pcl::cad_tracking::loadCameraIntrinsics(no_fx); }, no_fx), "missing 'Fx:'"));

  const std::string contradiction = write(
      "contradiction.txt", replaced(realSenseBlock("Depth", "None", "0  \t0  \t0  \t0  \t0  "), "\t640\n", "\t320\n"));
  EXPECT_TRUE(contains(expectInputError([&] { pcl::cad_tracking::loadCameraIntrinsics(contradiction); }, contradiction),
                       "contradict the block's header 640 x 480"));

  const std::string unavailable =
      write("unavailable.txt", " Intrinsic of \"Depth\" / 640x480 / {Z16}\nIntrinsic NOT available!\n\n");
  EXPECT_TRUE(contains(expectInputError([&] { pcl::cad_tracking::loadCameraIntrinsics(unavailable); }, unavailable),
                       "Intrinsic NOT available!"));
}

TEST_F(CameraIntrinsicsIoTest, RealSenseJsonLayouts)
{
  // A script's json.dump of pyrealsense2.intrinsics for two streams: the one named like the stream is taken.
  const std::string path = camera_data_dir + "/realsense_intrinsics.json";
  for (const CameraIntrinsics& intrinsics :
       {pcl::cad_tracking::loadRealSenseIntrinsics(path), pcl::cad_tracking::loadCameraIntrinsics(path, 848, 480)}) {
    EXPECT_EQ(intrinsics.width, 848);
    EXPECT_EQ(intrinsics.height, 480);
    EXPECT_DOUBLE_EQ(intrinsics.fx, 426.17779541015625);
    EXPECT_DOUBLE_EQ(intrinsics.fy, 426.17779541015625);
    EXPECT_DOUBLE_EQ(intrinsics.cx, 425.68511962890625);
    EXPECT_DOUBLE_EQ(intrinsics.cy, 237.28178405761719);
    EXPECT_TRUE(intrinsics.distortion.isZero());
  }
  InputError error = expectInputError([&] { pcl::cad_tracking::loadRealSenseIntrinsics(path, 0, 0, "Color"); }, path);
  EXPECT_TRUE(contains(error, "'Inverse Brown Conrady'")) << error.what();
  EXPECT_EQ(error.line(), 22);
  error = expectInputError([&] { pcl::cad_tracking::loadCameraIntrinsics(path, 640, 480); }, path);
  EXPECT_TRUE(contains(error, "no intrinsics for 640 x 480")) << error.what();
  EXPECT_TRUE(contains(error, "'depth' 848 x 480")) << error.what();

  // rs2_intrinsics fields at the top level, the model as rs2_distortion's integer (4 = Brown Conrady).
  const std::string flat = write("flat.json", R"({"width": 640, "height": 480, "ppx": 321.5, "ppy": 237.25,
    "fx": 385.125, "fy": 385.0, "model": 4, "coeffs": [0.1, -0.2, 0.001, 0.002, 0.05]})");
  CameraIntrinsics intrinsics = pcl::cad_tracking::loadCameraIntrinsics(flat);
  EXPECT_DOUBLE_EQ(intrinsics.fx, 385.125);
  EXPECT_DOUBLE_EQ(intrinsics.cx, 321.5);
  EXPECT_DOUBLE_EQ(intrinsics.distortion.k1, 0.1);
  EXPECT_DOUBLE_EQ(intrinsics.distortion.k2, -0.2);
  EXPECT_DOUBLE_EQ(intrinsics.distortion.p1, 0.001);
  EXPECT_DOUBLE_EQ(intrinsics.distortion.p2, 0.002);
  EXPECT_DOUBLE_EQ(intrinsics.distortion.k3, 0.05);

  // librealsense's DDS "stream-options" message (realdds ICD): no model = brown, no coefficients = zero.
  const std::string realdds = write("stream_options.json", R"({
    "id": "stream-options",
    "intrinsics": {"width": 1280, "height": 720, "principal-point": [640.2379150390625, 357.3431396484375],
                   "focal-length": [631.3428955078125, 631.3428955078125]},
    "options": [["Backlight Compensation", 0.0, 0.0, 1.0, 1.0, 0.0, "Enable / disable backlight compensation"]],
    "stream-name": "Depth"})");
  intrinsics = pcl::cad_tracking::loadRealSenseIntrinsics(realdds, 1280, 720);
  EXPECT_DOUBLE_EQ(intrinsics.fx, 631.3428955078125);
  EXPECT_DOUBLE_EQ(intrinsics.cx, 640.2379150390625);
  EXPECT_DOUBLE_EQ(intrinsics.cy, 357.3431396484375);
  EXPECT_TRUE(intrinsics.distortion.isZero());

  // realdds' legacy array [width, height, ppx, ppy, fx, fy, model, c0..c4].
  const std::string legacy =
      write("legacy.json", "[640, 480, 320.25, 240.5, 600.5, 601.0, 2, 0.0, 0.0, 0.0, 0.0, 0.0]");
  intrinsics = pcl::cad_tracking::loadCameraIntrinsics(legacy);
  EXPECT_DOUBLE_EQ(intrinsics.fy, 601.0);
  EXPECT_DOUBLE_EQ(intrinsics.cy, 240.5);

  // Rejections: wrong types, quoted numbers, JSON's non-numbers, coefficients without a model.
  const std::string map_coeffs = write("map_coeffs.json", R"({"width": 640, "height": 480, "ppx": 321.5,
    "ppy": 237.25, "fx": 385.0, "fy": 385.0, "model": "Brown Conrady", "coeffs": {"k1": 0.1}})");
  error = expectInputError([&] { pcl::cad_tracking::loadCameraIntrinsics(map_coeffs); }, map_coeffs);
  EXPECT_TRUE(contains(error, "'coeffs' must be a sequence of numbers, got a mapping")) << error.what();
  EXPECT_EQ(error.line(), 2);
  const std::string quoted = write("quoted.json", R"({"width": 640, "height": 480, "ppx": "321.5", "ppy": 237.25,
    "fx": 385.0, "fy": 385.0})");
  EXPECT_TRUE(contains(expectInputError([&] { pcl::cad_tracking::loadCameraIntrinsics(quoted); }, quoted),
                       "'ppx' must be a finite number, got the string \"321.5\""));
  const std::string nan = write("nan.json", R"({"width": 640, "height": 480, "ppx": 321.5, "ppy": 237.25,
    "fx": NaN, "fy": 385.0})");
  EXPECT_TRUE(contains(expectInputError([&] { pcl::cad_tracking::loadCameraIntrinsics(nan); }, nan),
                       "'fx' must be a finite number, got 'NaN'"));
  const std::string no_model = write("no_model.json", R"({"width": 640, "height": 480, "ppx": 321.5, "ppy": 237.25,
    "fx": 385.0, "fy": 385.0, "coeffs": [0.1, 0, 0, 0, 0]})");
  EXPECT_TRUE(
      contains(expectInputError([&] { pcl::cad_tracking::loadCameraIntrinsics(no_model); }, no_model), "no 'model'"));
  const std::string missing =
      write("missing.json", R"({"depth": {"width": 640, "height": 480, "ppx": 321.5, "fx": 385.0}})");
  EXPECT_TRUE(contains(expectInputError([&] { pcl::cad_tracking::loadCameraIntrinsics(missing); }, missing),
                       "missing key 'ppy' in 'depth'"));
  const std::string nothing = write("nothing.json", R"({"serial": "815412070341"})");
  EXPECT_TRUE(contains(expectInputError([&] { pcl::cad_tracking::loadCameraIntrinsics(nothing); }, nothing),
                       "no RealSense intrinsics"));
}

// ---------------------------------------------------------------------------------------------------------------
// Open3D

TEST_F(CameraIntrinsicsIoTest, Open3dPinholeCameraIntrinsicJson)
{
  // As o3d.io.write_pinhole_camera_intrinsic writes it (jsoncpp, tab indentation, K column-major).
  const std::string path = camera_data_dir + "/open3d_intrinsic.json";
  for (const CameraIntrinsics& intrinsics :
       {pcl::cad_tracking::loadOpen3dIntrinsicJson(path), pcl::cad_tracking::loadCameraIntrinsics(path, 640, 480)}) {
    EXPECT_EQ(intrinsics.width, 640);
    EXPECT_EQ(intrinsics.height, 480);
    EXPECT_DOUBLE_EQ(intrinsics.fx, 385.09133911132812);
    EXPECT_DOUBLE_EQ(intrinsics.fy, 385.09133911132812);
    EXPECT_DOUBLE_EQ(intrinsics.cx, 321.35580444335938);
    EXPECT_DOUBLE_EQ(intrinsics.cy, 237.28178405761719);
    EXPECT_TRUE(intrinsics.distortion.isZero());
  }
  InputError error = expectInputError([&] { pcl::cad_tracking::loadCameraIntrinsics(path, 320, 240); }, path);
  EXPECT_TRUE(contains(error, "640 x 480")) << error.what();
  EXPECT_TRUE(contains(error, "320 x 240")) << error.what();

  // PinholeCameraParameters (write_pinhole_camera_parameters) nests the same object as "intrinsic".
  const std::string parameters = write("parameters.json", R"({"class_name": "PinholeCameraParameters",
    "extrinsic": [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1],
    "intrinsic": {"height": 480, "intrinsic_matrix": [525.0, 0.0, 0.0, 0.0, 525.0, 0.0, 319.5, 239.5, 1.0],
                  "width": 640}, "version_major": 1, "version_minor": 0})");
  const CameraIntrinsics nested = pcl::cad_tracking::loadCameraIntrinsics(parameters);
  EXPECT_DOUBLE_EQ(nested.fx, 525.0);
  EXPECT_DOUBLE_EQ(nested.cx, 319.5);
  EXPECT_DOUBLE_EQ(nested.cy, 239.5);

  const std::string row_major = write("row_major.json", R"({"width": 640, "height": 480,
    "intrinsic_matrix": [525.0, 0.0, 319.5, 0.0, 525.0, 239.5, 0.0, 0.0, 1.0]})");
  error = expectInputError([&] { pcl::cad_tracking::loadOpen3dIntrinsicJson(row_major); }, row_major);
  EXPECT_TRUE(contains(error, "row-major")) << error.what();
  EXPECT_EQ(error.line(), 2);
  const std::string eight =
      write("eight.json", R"({"width": 640, "height": 480, "intrinsic_matrix": [1, 2, 3, 4, 5, 6, 7, 8]})");
  EXPECT_TRUE(contains(expectInputError([&] { pcl::cad_tracking::loadOpen3dIntrinsicJson(eight); }, eight),
                       "'intrinsic_matrix' has 8 values, expected 9"));
  const std::string bad_width = write(
      "bad_width.json",
      R"({"width": "640", "height": 480, "intrinsic_matrix": [525.0, 0.0, 0.0, 0.0, 525.0, 0.0, 319.5, 239.5, 1.0]})");
  EXPECT_TRUE(contains(expectInputError([&] { pcl::cad_tracking::loadOpen3dIntrinsicJson(bad_width); }, bad_width),
                       "'width' must be an integer, got the string \"640\""));
  const std::string unset =
      write("unset.json", R"({"width": -1, "height": -1, "intrinsic_matrix": [0, 0, 0, 0, 0, 0, 0, 0, 1]})");
  expectInputError([&] { pcl::cad_tracking::loadOpen3dIntrinsicJson(unset); }, unset);
  const std::string malformed = write("malformed.json", "{\"width\": 640,\n \"height\": [480,\n");
  EXPECT_TRUE(contains(expectInputError([&] { pcl::cad_tracking::loadOpen3dIntrinsicJson(malformed); }, malformed),
                       "malformed JSON"));
}

// ---------------------------------------------------------------------------------------------------------------
// Hostile input: every reader fails with an InputError, never a crash.

TEST_F(CameraIntrinsicsIoTest, HostileInputIsRejectedCleanly)
{
  const std::vector<std::function<void(const std::string&)>> readers = {
      [](const std::string& p) { pcl::cad_tracking::loadCameraIntrinsics(p, 640, 480); },
      [](const std::string& p) { pcl::cad_tracking::loadRosCameraInfoYaml(p); },
      [](const std::string& p) { pcl::cad_tracking::loadOpenCvCameraFile(p, 640, 480); },
      [](const std::string& p) { pcl::cad_tracking::loadRealSenseIntrinsics(p, 640, 480); },
      [](const std::string& p) { pcl::cad_tracking::loadOpen3dIntrinsicJson(p); },
      [](const std::string& p) { pcl::cad_tracking::loadVispCameraXml(p, 640, 480); }};
  const auto rejectedByAll = [&](const std::string& path, const std::string& problem) {
    for (const auto& reader : readers) {
      const InputError error = expectInputError([&] { reader(path); }, path);
      EXPECT_TRUE(contains(error, problem)) << error.what();
    }
  };
  rejectedByAll(write("empty.yaml", ""), "empty");
  rejectedByAll(write("blank.json", " \n\t\n"), "empty");
  rejectedByAll(dir_.string(), "is a directory");
  rejectedByAll("/dev/zero", "not a regular file");
  rejectedByAll(write("huge.yaml", std::string((1 << 20) + 1, '#')),
                "more than the 1 MiB (max_calibration_file_bytes) a calibration file may have");

  // Nesting that would exhaust the stack of a recursive parser.
  const std::string deep_yaml = write("deep.yaml", std::string(200000, '['));
  EXPECT_TRUE(contains(expectInputError([&] { pcl::cad_tracking::loadCameraIntrinsics(deep_yaml); }, deep_yaml),
                       "nested too deeply"));
  const std::string deep_json = write("deep.json", std::string(200000, '{'));
  EXPECT_TRUE(contains(expectInputError([&] { pcl::cad_tracking::loadCameraIntrinsics(deep_json); }, deep_json),
                       "malformed JSON"));
  std::string nested_xml;
  for (int i = 0; i < 100000; ++i)
    nested_xml += "<a>";
  const std::string deep_xml = write("deep.xml", nested_xml);
  EXPECT_TRUE(contains(expectInputError([&] { pcl::cad_tracking::loadCameraIntrinsics(deep_xml); }, deep_xml),
                       "XML nested deeper than 256 elements"));

  // Mappings of aliases of mappings: 20 kB that would be 300^5 nodes walked as a tree.
  std::string aliases = "l0: &l0 {k: 0}\n";
  for (int level = 1; level <= 5; ++level) {
    aliases += "l" + std::to_string(level) + ": &l" + std::to_string(level) + " {";
    for (int i = 0; i < 300; ++i)
      aliases += (i == 0 ? "k" : ", k") + std::to_string(i) + ": *l" + std::to_string(level - 1);
    aliases += "}\n";
  }
  const std::string bomb = write("aliases.json", aliases);
  EXPECT_TRUE(contains(expectInputError([&] { pcl::cad_tracking::loadCameraIntrinsics(bomb); }, bomb),
                       "no RealSense intrinsics"));

  // An alias inside its own anchor (a cycle in yaml-cpp's graph), binary garbage.
  const std::string cycle = write("cycle.yaml", "image_width: &a [*a]\n");
  expectInputError([&] { pcl::cad_tracking::loadRosCameraInfoYaml(cycle); }, cycle);
  std::vector<std::uint8_t> garbage(4096);
  for (std::size_t i = 0; i < garbage.size(); ++i)
    garbage[i] = static_cast<std::uint8_t>((i * 2654435761u) >> 13);
  for (const char* name : {"garbage.yaml", "garbage.json", "garbage.xml", "garbage.txt"}) {
    const std::string path = write(name, garbage);
    expectInputError([&] { pcl::cad_tracking::loadCameraIntrinsics(path, 640, 480); }, path);
  }
}

TEST_F(CameraIntrinsicsIoTest, DispatchOnContent)
{
  // .yaml holding FileStorage's header goes to the OpenCV reader, .xml with <opencv_storage> likewise.
  const std::string yaml = write("calib.yaml", opencvYaml("camera_matrix", "distortion_coefficients",
                                                          "   rows: 5\n   cols: 1\n", "0.3, 0., 0., 0., 0."));
  EXPECT_DOUBLE_EQ(pcl::cad_tracking::loadCameraIntrinsics(yaml).distortion.k1, 0.3);
  // The ROS reader would reject calibrateCamera's 5 x 1 column: the dispatch matters.
  EXPECT_TRUE(contains(expectInputError([&] { pcl::cad_tracking::loadRosCameraInfoYaml(yaml); }, yaml),
                       "'distortion_coefficients' must be 1 x 5, got rows 5, cols 1"));

  // A ROS file whose name says nothing, and one without the header whose matrices carry the OpenCV tag.
  const std::string tagged = write("tagged.yml", opencvYaml("camera_matrix", "distortion_coefficients",
                                                            "   rows: 1\n   cols: 5\n", "0., 0., 0., 0., 0.1")
                                                     .substr(14));
  EXPECT_DOUBLE_EQ(pcl::cad_tracking::loadCameraIntrinsics(tagged).distortion.k3, 0.1);

  EXPECT_THROW(pcl::cad_tracking::loadCameraIntrinsics(yaml, -1, 480), std::invalid_argument);
  EXPECT_THROW(pcl::cad_tracking::loadOpen3dIntrinsicJson(yaml, 640, -1), std::invalid_argument);
}
