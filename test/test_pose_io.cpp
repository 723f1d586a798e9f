// Pose files and pose strings: the ViSP CameraPose text form, and the command-line forms.
#include <pcl/cad_tracking/common/input_error.h>
#include <pcl/cad_tracking/io/pose_io.h>

#include <gtest/gtest.h>

#include <fstream>

using namespace pcl::cad_tracking;

namespace {

std::string
writeFile(const std::string& name, const std::string& content)
{
  const std::string path = ::testing::TempDir() + name;
  std::ofstream(path) << content;
  return path;
}

std::string
errorOf(const std::function<void()>& call)
{
  try {
    call();
  } catch (const std::exception& error) {
    return error.what();
  }
  return "no error";
}

} // namespace

TEST(PoseIo, ReadsTheRealCastleSimuGroundTruth)
{
  const Eigen::Isometry3d pose = loadPoseMatrixText(std::string(PCL_CAD_TRACKING_VISP_DATA_DIR) +
                                                    "/mbt-depth/Castle-simu/CameraPose/Camera_001.txt");
  // Values as printed in the file.
  EXPECT_NEAR(pose.translation().x(), 0.05000004917383194, 1e-12);
  EXPECT_NEAR(pose.translation().y(), 0.10589860379695892, 1e-12);
  EXPECT_NEAR(pose.translation().z(), 0.6010702848434448, 1e-12);
  EXPECT_NEAR(pose.linear()(1, 1), -0.9063078165054321, 1e-7);
  EXPECT_NEAR(pose.linear()(1, 2), 0.4226182699203491, 1e-7);
  EXPECT_NEAR((pose.linear() * pose.linear().transpose() - Eigen::Matrix3d::Identity()).norm(), 0.0, 1e-12);
}

TEST(PoseIo, SaveThenLoadIsExact)
{
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = Eigen::AngleAxisd(1.234, Eigen::Vector3d(0.3, -0.4, 0.5).normalized()).toRotationMatrix();
  pose.translation() = Eigen::Vector3d(0.1, -0.25, 1.75);
  const std::string path = ::testing::TempDir() + "pose_round_trip.txt";
  savePoseMatrixText(path, pose);
  EXPECT_LT((loadPoseMatrixText(path).matrix() - pose.matrix()).cwiseAbs().maxCoeff(), 1e-15);
}

TEST(PoseIo, ParsesMatrixAndAxisAngleStrings)
{
  const Eigen::Isometry3d from_matrix = parsePoseText("0,-1,0,0.1, 1,0,0,0.2, 0,0,1,0.3, 0,0,0,1", "--pose");
  EXPECT_NEAR(from_matrix.translation().y(), 0.2, 1e-15);
  EXPECT_NEAR(from_matrix.linear()(1, 0), 1.0, 1e-15);
  // castel's initial pose as ViSP gives it: translation then axis-angle.
  const Eigen::Isometry3d from_axis_angle =
      parsePoseText("0.04431452054 0.09294637757 0.3357760654 -2.677922443 0.121297639 -0.6028463357", "--pose");
  const Eigen::AngleAxisd rotation(from_axis_angle.linear());
  EXPECT_NEAR(rotation.angle(), Eigen::Vector3d(-2.677922443, 0.121297639, -0.6028463357).norm(), 1e-9);
  EXPECT_NEAR((rotation.axis() * rotation.angle() - Eigen::Vector3d(-2.677922443, 0.121297639, -0.6028463357)).norm(),
              0.0, 1e-9);
  EXPECT_NEAR(from_axis_angle.translation().z(), 0.3357760654, 1e-15);
}

TEST(PoseIo, BadPosesAreRejectedWithFileLineAndReason)
{
  EXPECT_NE(errorOf([] { loadPoseMatrixText("/nonexistent/pose.txt"); }).find("/nonexistent/pose.txt"),
            std::string::npos);
  const std::string empty = writeFile("pose_empty.txt", "");
  EXPECT_NE(errorOf([&] { loadPoseMatrixText(empty); }).find("empty"), std::string::npos);
  const std::string short_file = writeFile("pose_short.txt", "1 0 0 0\n0 1 0 0\n0 0 1 0\n");
  EXPECT_NE(errorOf([&] { loadPoseMatrixText(short_file); }).find("pose_short.txt:3: found 12 numbers"),
            std::string::npos);
  const std::string word = writeFile("pose_word.txt", "1 0 0 0\n0 1 zero 0\n0 0 1 0\n0 0 0 1\n");
  EXPECT_NE(errorOf([&] { loadPoseMatrixText(word); }).find("pose_word.txt:2: 'zero' is not a finite number"),
            std::string::npos);
  const std::string scaled = writeFile("pose_scaled.txt", "2 0 0 0\n0 2 0 0\n0 0 2 0\n0 0 0 1\n");
  EXPECT_NE(errorOf([&] { loadPoseMatrixText(scaled); }).find("not a rotation"), std::string::npos);
  const std::string mirrored = writeFile("pose_mirrored.txt", "-1 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n");
  EXPECT_NE(errorOf([&] { loadPoseMatrixText(mirrored); }).find("not a rotation"), std::string::npos);
  const std::string last_row = writeFile("pose_last_row.txt", "1 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 1 1\n");
  EXPECT_NE(errorOf([&] { loadPoseMatrixText(last_row); }).find("last row"), std::string::npos);
  EXPECT_NE(errorOf([] { parsePoseText("1,2,3", "--pose"); }).find("--pose: expected 16 numbers"), std::string::npos);
  EXPECT_NE(errorOf([] { parsePoseText("1,2,3,nan,0,0", "--pose"); }).find("--pose"), std::string::npos);
}

TEST(PoseIo, RefusesAbsurdPosesWithTheReason)
{
  const auto message = [](const std::string& text) { return errorOf([&] { parsePoseText(text, "--pose"); }); };
  const auto mentions = [](const std::string& text, const std::string& part) {
    return text.find(part) != std::string::npos;
  };
  // Translations: the bound is max_pose_translation_m, 1e6 m, measured without overflow (norm() of 1e300 is inf).
  EXPECT_TRUE(mentions(message("1,0,0,1e300, 0,1,0,0, 0,0,1,0, 0,0,0,1"), "--pose: the translation (1e+300, 0, 0)"));
  EXPECT_TRUE(mentions(message("1,0,0,1e300, 0,1,0,0, 0,0,1,0, 0,0,0,1"), "more than 1e+06 m"));
  EXPECT_TRUE(mentions(message("0,0,-1e300,0,0,0"), "--pose: the translation (0, 0, -1e+300)"));
  EXPECT_TRUE(mentions(message("8e5,8e5,0,0,0,0"), "1.13137e+06 m long"));
  EXPECT_EQ(parsePoseText("0,0,1e6,0,0,0", "--pose").translation().z(), 1e6);
  EXPECT_EQ(parsePoseText("1,0,0,-1e6, 0,1,0,0, 0,0,1,0, 0,0,0,1", "--pose").translation().x(), -1e6);
  // Rotation vectors: finite but so long that the angle has no correct digit left.
  EXPECT_TRUE(mentions(message("0,0,0.5,1e300,0,0"), "--pose: the rotation vector (1e+300, 0, 0)"));
  EXPECT_TRUE(mentions(message("0,0,0.5,0,0,1001"), "more than 1000 rad"));
  const Eigen::Isometry3d turned = parsePoseText("0,0,0.5,0,0,1000", "--pose");
  EXPECT_TRUE(turned.matrix().allFinite());
  EXPECT_NEAR((turned.linear() * turned.linear().transpose() - Eigen::Matrix3d::Identity()).norm(), 0.0, 1e-12);
  // Non-finite values and matrices that are no rotation.
  EXPECT_TRUE(mentions(message("nan,0,0,0,0,0"), "--pose: 'nan' is not a finite number"));
  EXPECT_TRUE(mentions(message("1,0,0,0, 0,1,0,0, 0,0,1,inf, 0,0,0,1"), "--pose: 'inf' is not a finite number"));
  EXPECT_TRUE(
      mentions(message("1e300,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1"), "--pose: the rotation part is not a rotation"));
  EXPECT_TRUE(mentions(message("1,0.01,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1"), "the rotation part is not a rotation"));
  // A file gets the same translation bound.
  const std::string far = writeFile("pose_far.txt", "1 0 0 0\n0 1 0 0\n0 0 1 2e6\n0 0 0 1\n");
  EXPECT_TRUE(mentions(errorOf([&] { loadPoseMatrixText(far); }), "pose_far.txt"));
  EXPECT_TRUE(mentions(errorOf([&] { loadPoseMatrixText(far); }), "more than 1e+06 m (max_pose_translation_m)"));
}
