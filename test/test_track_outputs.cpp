// What pcl_cad_track and pcl_cad_render write for people to look at, checked on the real programs (built beside this
// test, in the build's bin/) run as subprocesses: a 1-frame run draws its plots without VTK errors and its "wrote" line
// names only files that exist; a TUM sequence with an unreadable frame keeps that frame's timestamp in the trajectory
// and gets its ground truth in the same format; pcl_cad_render's false-colour image carries a colour bar.
#include <pcl/cad_tracking/io/depth_frame_io.h>
#include <pcl/cad_tracking/model/cad_model_io.h>
#include <pcl/cad_tracking/renderer/depth_renderer.h>
#include <pcl/cad_tracking/visualization/image_export.h>

#include "test_support.h"

#include <gtest/gtest.h>
#include <png.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <sys/wait.h>

using namespace pcl::cad_tracking;

namespace {

const std::string visp_data_dir = PCL_CAD_TRACKING_VISP_DATA_DIR;
const std::string unit_cube = std::string(PCL_CAD_TRACKING_TEST_DATA_DIR) + "/models/unit_cube.obj";

std::string
readFile(const std::filesystem::path& path)
{
  std::ifstream file(path, std::ios::binary);
  std::ostringstream text;
  text << file.rdbuf();
  return text.str();
}

struct ProgramRun
{
  int status = -1;
  std::string output; ///< stdout and stderr together
};

/** Runs `program` from this test's folder with `arguments` (words without spaces or quotes) through the shell. */
ProgramRun
runProgram(const std::string& program, const std::string& arguments, const std::filesystem::path& log)
{
  const std::filesystem::path executable = std::filesystem::read_symlink("/proc/self/exe").parent_path() / program;
  ProgramRun run;
  if (!std::filesystem::exists(executable)) {
    ADD_FAILURE() << executable << " is missing: build the programs before this test";
    return run;
  }
  const std::string command = executable.string() + " " + arguments + " > " + log.string() + " 2>&1";
  const int status = std::system(command.c_str());
  run.status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  run.output = readFile(log);
  return run;
}

/** The files of pcl_cad_track's "wrote DIR/{a, b}" line, as paths. */
std::vector<std::filesystem::path>
wroteFiles(const std::string& output)
{
  std::istringstream lines(output);
  std::string line;
  std::vector<std::filesystem::path> files;
  while (std::getline(lines, line)) {
    const std::size_t open = line.find("/{"), close = line.rfind('}');
    if (line.rfind("wrote ", 0) != 0 || open == std::string::npos || close == std::string::npos)
      continue;
    const std::string dir = line.substr(6, open - 6);
    std::istringstream names(line.substr(open + 2, close - open - 2));
    std::string name;
    while (std::getline(names, name, ',')) {
      name.erase(0, name.find_first_not_of(' '));
      files.push_back(std::filesystem::path(dir) / name);
    }
  }
  return files;
}

std::vector<std::vector<double>>
readNumberLines(const std::filesystem::path& path)
{
  std::ifstream file(path);
  std::string line;
  std::vector<std::vector<double>> rows;
  while (std::getline(file, line)) {
    if (line.empty() || line[0] == '#')
      continue;
    std::istringstream fields(line);
    std::vector<double> row;
    double value = 0.0;
    while (fields >> value)
      row.push_back(value);
    rows.push_back(row);
  }
  return rows;
}

struct RgbPng
{
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> rgb;
};

RgbPng
readRgbPng(const std::string& path)
{
  RgbPng decoded;
  png_image image{};
  image.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_file(&image, path.c_str())) {
    ADD_FAILURE() << path << ": " << image.message;
    return decoded;
  }
  image.format = PNG_FORMAT_RGB;
  decoded.width = static_cast<int>(image.width);
  decoded.height = static_cast<int>(image.height);
  decoded.rgb.resize(PNG_IMAGE_SIZE(image));
  if (!png_image_finish_read(&image, nullptr, decoded.rgb.data(), 0, nullptr))
    ADD_FAILURE() << path << ": " << image.message;
  return decoded;
}

/** The green channel of column `u` from row `top` to row `bottom`: viridis' green rises monotonically with depth. */
void
expectColourBarColumn(const RgbPng& image, int u, int top, int bottom)
{
  ASSERT_GT(image.width, u);
  int previous_green = 256;
  int changes = 0;
  for (int v = top; v <= bottom; ++v) {
    const std::size_t pixel = (static_cast<std::size_t>(v) * image.width + u) * 3;
    const int green = image.rgb[pixel + 1];
    EXPECT_LE(green, previous_green) << "row " << v;
    changes += green < previous_green ? 1 : 0;
    previous_green = green;
  }
  EXPECT_GT(changes, 100) << "the bar should run through the ramp, not stand in one colour";
  const std::size_t first = (static_cast<std::size_t>(top) * image.width + u) * 3;
  const std::size_t last = (static_cast<std::size_t>(bottom) * image.width + u) * 3;
  EXPECT_GT(image.rgb[first + 1], 220); // far: yellow
  EXPECT_LT(image.rgb[last + 1], 20);   // near: dark purple
}

class TrackOutputsTest : public pcl::cad_tracking::test::ScratchDirectoryTest
{
};

} // namespace

TEST_F(TrackOutputsTest, OneFrameRunPlotsWithoutVtkErrorsAndNamesOnlyWrittenFiles)
{
  if (!std::filesystem::exists(visp_data_dir + "/mbt-depth/Castle-simu"))
    GTEST_SKIP() << "visp-images-data is not installed";
  const ProgramRun run = runProgram("pcl_cad_track", "-frames 1 -no_auto_init -renderer software -out " + path("track"),
                                    path("track.log"));
  ASSERT_EQ(run.status, 0) << run.output;
  EXPECT_EQ(run.output.find("Attempted to paint"), std::string::npos) << run.output;
  EXPECT_EQ(run.output.find("ERROR: In"), std::string::npos) << run.output;
  const std::vector<std::filesystem::path> files = wroteFiles(run.output);
  EXPECT_GE(files.size(), 6u) << run.output; // trajectory, ground truth, frames.csv and plots
  for (const std::filesystem::path& file : files)
    EXPECT_TRUE(std::filesystem::is_regular_file(file)) << file << " is named on the 'wrote' line\n" << run.output;
  const std::string summary_a = "metric A (GT render - estimate render): coarse outliers ";
  EXPECT_NE(run.output.find(summary_a), std::string::npos) << run.output;
  // Castle-simu has ground truth: its file holds the one frame at the trajectory's timestamp.
  const auto trajectory = readNumberLines(path("track") + "/trajectory_tum.txt");
  const auto ground_truth = readNumberLines(path("track") + "/ground_truth_tum.txt");
  ASSERT_EQ(trajectory.size(), 1u);
  ASSERT_EQ(ground_truth.size(), 1u);
  EXPECT_EQ(trajectory[0][0], ground_truth[0][0]);
  // Tracked from the ground truth on noise-free depth: the two camera positions agree to a millimetre.
  for (int k = 1; k <= 3; ++k)
    EXPECT_NEAR(trajectory[0][k], ground_truth[0][k], 1e-3) << k;
}

TEST_F(TrackOutputsTest, SummaryAndFramesCsvReportAddAddSFourPointApeAndRpe)
{
  if (!std::filesystem::exists(visp_data_dir + "/mbt-depth/Castle-simu"))
    GTEST_SKIP() << "visp-images-data is not installed";
  const ProgramRun run = runProgram("pcl_cad_track", "-frames 5 -no_auto_init -renderer software -out " + path("track"),
                                    path("track.log"));
  ASSERT_EQ(run.status, 0) << run.output;
  // The summary in the field's terms: tracked from the ground truth on noise-free depth, every frame under 0.1 d.
  EXPECT_NE(run.output.find("object pose (5 frames with ground truth, 2000 model points by area"), std::string::npos)
      << run.output;
  EXPECT_NE(run.output.find("tracked-frame ratio 100.0 %"), std::string::npos) << run.output;
  const auto number_after = [&](const std::string& text) {
    const std::size_t at = run.output.find(text);
    EXPECT_NE(at, std::string::npos) << "no '" << text << "' in\n" << run.output;
    return at == std::string::npos ? std::nan("") : std::stod(run.output.substr(at + text.size()));
  };
  const double add_mean_mm = number_after("ADD   mean ");
  EXPECT_GT(add_mean_mm, 0.0);
  EXPECT_LT(add_mean_mm, 0.5);
  EXPECT_GT(number_after("mm over the tracked frames, AUC (0-10 cm) "), 0.99);
  EXPECT_NE(run.output.find("below 0.1 d (39.2 mm) 100.0 %"), std::string::npos) << run.output;
  EXPECT_LT(number_after("criterion): median "), 1.0); // pixels
  EXPECT_LT(number_after("APE RMSE "), 0.5);           // mm
  const double rpe_rmse_mm = number_after("RPE per frame RMSE ");
  EXPECT_TRUE(std::filesystem::is_regular_file(path("track") + "/add_accuracy.png"));

  // frames.csv has the per-frame values, and their mean is the summary's (4 decimals each).
  std::ifstream csv(path("track") + "/frames.csv");
  std::string header, line;
  std::getline(csv, header);
  const std::vector<std::string> names = pcl::cad_tracking::test::csvFields(header);
  const auto column = [&](const std::string& name) {
    const auto at = std::find(names.begin(), names.end(), name);
    EXPECT_NE(at, names.end()) << name << " in " << header;
    return static_cast<std::size_t>(at - names.begin());
  };
  const std::size_t add_column = column("add_mm"), adds_column = column("adds_mm"), four_column = column("four_point_px"),
                    rpe_column = column("rpe_translation_mm");
  EXPECT_EQ(names.back(), "failure");
  double add_sum_mm = 0.0, rpe_square_sum_mm2 = 0.0;
  int rows = 0;
  while (std::getline(csv, line)) {
    const std::vector<std::string> fields = pcl::cad_tracking::test::csvFields(line);
    ASSERT_GT(fields.size(), four_column) << line;
    const double add_mm = std::stod(fields[add_column]), adds_mm = std::stod(fields[adds_column]);
    EXPECT_LE(adds_mm, add_mm + 1e-4) << line;
    EXPECT_LT(std::stod(fields[four_column]), 1.0) << line;
    add_sum_mm += add_mm;
    if (rows == 0) {
      EXPECT_TRUE(fields[rpe_column].empty()) << "the first frame has no previous one: " << line;
    } else {
      const double rpe_mm = std::stod(fields[rpe_column]);
      rpe_square_sum_mm2 += rpe_mm * rpe_mm;
    }
    ++rows;
  }
  EXPECT_EQ(rows, 5);
  EXPECT_NEAR(add_sum_mm / rows, add_mean_mm, 2e-4);
  // The per-frame RPE column is the summary's RPE per frame: its RMSE over the 4 pairs.
  EXPECT_NEAR(std::sqrt(rpe_square_sum_mm2 / 4.0), rpe_rmse_mm, 2e-4);
}

TEST_F(TrackOutputsTest, TumSequenceKeepsTheTimestampOfAnUnreadableFrameAndWritesItsGroundTruth)
{
  // The unit cube ([0, 1]^3) about 2 m in front of a 64 x 48 camera moving 5 mm to the side per frame, rendered by the
  // library; the TUM world is the model's frame, so groundtruth.txt holds model_from_camera.
  CameraIntrinsics intrinsics;
  intrinsics.fx = intrinsics.fy = 60.0;
  intrinsics.cx = 31.5;
  intrinsics.cy = 23.5;
  intrinsics.width = 64;
  intrinsics.height = 48;
  DepthRenderer renderer(DepthRendererBackend::SOFTWARE);
  renderer.setIntrinsics(intrinsics);
  CadModelPart part;
  part.path = unit_cube;
  renderer.setModel(loadCadModel({part}));
  const double t0_s = 1305031102.175304, period_s = 1.0 / 30.0;
  std::filesystem::create_directories(path("sequence/depth"));
  std::string list = "# timestamp filename\n", truth = "# timestamp tx ty tz qx qy qz qw\n";
  std::vector<Eigen::Isometry3d> model_from_camera(4);
  for (int i = 0; i < 4; ++i) {
    Eigen::Isometry3d camera_from_model = Eigen::Isometry3d::Identity();
    camera_from_model.linear() = Eigen::AngleAxisd(0.3, Eigen::Vector3d(1.0, 1.0, 0.0).normalized()).toRotationMatrix();
    camera_from_model.translation() = Eigen::Vector3d(-0.5 + 0.005 * i, -0.5, 1.5);
    model_from_camera[static_cast<std::size_t>(i)] = camera_from_model.inverse();
    DepthFrame depth;
    renderer.render(camera_from_model, depth);
    const std::string name = "depth/" + std::to_string(i) + ".png";
    saveDepthPng(path("sequence/" + name), depth, 5000.0);
    char line[256];
    std::snprintf(line, sizeof(line), "%.6f %s\n", t0_s + i * period_s, name.c_str());
    list += line;
    const Eigen::Isometry3d& pose = model_from_camera[static_cast<std::size_t>(i)];
    const Eigen::Quaterniond q(pose.linear());
    std::snprintf(line, sizeof(line), "%.6f %.9f %.9f %.9f %.9f %.9f %.9f %.9f\n", t0_s + i * period_s,
                  pose.translation().x(), pose.translation().y(), pose.translation().z(), q.x(), q.y(), q.z(), q.w());
    truth += line;
  }
  write("sequence/depth.txt", list);
  write("sequence/groundtruth.txt", truth);
  write("sequence/depth/2.png", "not a PNG file");

  const ProgramRun run =
      runProgram("pcl_cad_track",
                 "-sequence " + path("sequence") + " -model " + unit_cube +
                     " -fx 60 -fy 60 -cx 31.5 -cy 23.5 -no_auto_init -renderer software -out " + path("track"),
                 path("track.log"));
  ASSERT_EQ(run.status, 0) << run.output;
  EXPECT_NE(run.output.find("frame 2: tracking failure"), std::string::npos) << run.output;
  for (const std::filesystem::path& file : wroteFiles(run.output))
    EXPECT_TRUE(std::filesystem::is_regular_file(file)) << file << "\n" << run.output;

  // The unreadable frame is lost: the trajectory leaves it out (the pose held there is the previous frame's, not an
  // estimate of this one), as TUM and evo expect of a trajectory with a gap; the summary says so, and frames.csv
  // keeps the frame, with its timestamp and state.
  const auto trajectory = readNumberLines(path("track") + "/trajectory_tum.txt");
  ASSERT_EQ(trajectory.size(), 3u) << run.output;
  const std::vector<int> trajectory_frames = {0, 1, 3};
  for (std::size_t i = 0; i < 3; ++i)
    EXPECT_NEAR(trajectory[i][0], t0_s + trajectory_frames[i] * period_s, 2e-6) << "frame " << trajectory_frames[i];
  EXPECT_NE(run.output.find("trajectory_tum.txt: 3 poses; left out: 1 lost frame(s) (their held pose is in "
                            "frames.csv)"),
            std::string::npos)
      << run.output;
  std::ifstream csv(path("track") + "/frames.csv");
  std::string header, line;
  std::getline(csv, header);
  const std::vector<std::string> names = pcl::cad_tracking::test::csvFields(header);
  const auto column = [&](const std::string& name) {
    return static_cast<std::size_t>(std::find(names.begin(), names.end(), name) - names.begin());
  };
  std::vector<std::vector<std::string>> rows;
  while (std::getline(csv, line))
    rows.push_back(pcl::cad_tracking::test::csvFields(line));
  ASSERT_EQ(rows.size(), 4u);
  ASSERT_GT(rows[2].size(), std::max(column("state"), column("timestamp_s")));
  EXPECT_EQ(rows[2][column("state")], "lost");
  EXPECT_NEAR(std::stod(rows[2][column("timestamp_s")]), t0_s + 2 * period_s, 2e-6)
      << "the unreadable frame keeps its timestamp";

  const auto ground_truth = readNumberLines(path("track") + "/ground_truth_tum.txt");
  ASSERT_EQ(ground_truth.size(), 4u);
  for (std::size_t i = 0; i < 4; ++i) {
    ASSERT_EQ(ground_truth[i].size(), 8u);
    EXPECT_NEAR(ground_truth[i][0], t0_s + static_cast<double>(i) * period_s, 2e-6) << "the frames' timestamps";
    const Eigen::Isometry3d& pose = model_from_camera[i];
    for (int k = 0; k < 3; ++k)
      EXPECT_NEAR(ground_truth[i][1 + static_cast<std::size_t>(k)], pose.translation()[k], 1e-8) << i;
    const Eigen::Quaterniond expected(pose.linear());
    const Eigen::Quaterniond written(ground_truth[i][7], ground_truth[i][4], ground_truth[i][5], ground_truth[i][6]);
    EXPECT_NEAR(std::abs(expected.dot(written)), 1.0, 1e-8) << i;
  }
  for (std::size_t i = 0; i < 3; ++i)
    EXPECT_EQ(ground_truth[static_cast<std::size_t>(trajectory_frames[i])][0], trajectory[i][0])
        << "same timestamps as the trajectory";
  // Frame 0, tracked from its own ground truth on noise-free depth, in the ground truth's convention: the camera
  // positions agree to a millimetre (an inverted pose would be metres off). The later frames are not compared: on
  // 64 x 48 pixels the tracker does not follow 0.15 px of motion per frame, which is not what this test is about.
  for (std::size_t k = 1; k <= 3; ++k)
    EXPECT_NEAR(trajectory[0][k], ground_truth[0][k], 1e-3);
}

TEST(DepthColourBar, ColumnRunsThroughTheRampFromFarAtTheTopToNearAtTheBottom)
{
  DepthFrame depth(160, 240);
  for (int v = 0; v < 240; ++v)
    for (int u = 0; u < 160; ++u)
      depth.at(u, v) = static_cast<float>(0.5 + 0.001 * u);
  const RgbImage image = addDepthColourBar(falseColourDepth(depth, 0.5, 0.659), 0.5, 0.659);
  EXPECT_EQ(image.width, 160 + kColourBarPanelWidthPx);
  EXPECT_EQ(image.height, 240);
  RgbPng png;
  png.width = image.width;
  png.height = image.height;
  png.rgb = image.rgb;
  expectColourBarColumn(png, 160 + 16, kColourBarMarginPx, 240 - 1 - kColourBarMarginPx);
  EXPECT_THROW(addDepthColourBar(image, 1.0, 1.0), std::invalid_argument);
  EXPECT_THROW(addDepthColourBar(RgbImage(10, 10), 0.0, 1.0), std::invalid_argument);
}

TEST_F(TrackOutputsTest, RenderedFalseColourPngHasAColourBarOfTheValidDepthRange)
{
  const ProgramRun run = runProgram("pcl_cad_render",
                                    "-model " + unit_cube +
                                        " -fx 300 -fy 300 -cx 159.5 -cy 119.5 -width 320 -height 240 -pose "
                                        "0,0,3,0.4,0.5,0 -renderer software -out " +
                                        path("cube"),
                                    path("render.log"));
  ASSERT_EQ(run.status, 0) << run.output;
  const std::size_t bar = run.output.find("colour bar ");
  ASSERT_NE(bar, std::string::npos) << run.output;
  double min_m = 0.0, max_m = 0.0;
  ASSERT_EQ(std::sscanf(run.output.c_str() + bar, "colour bar %lf to %lf m", &min_m, &max_m), 2) << run.output;
  // The cube [0, 1]^3 placed 3 m ahead: its visible depth lies within its diagonal (1.73 m) beyond 3 m, less a margin.
  EXPECT_GT(min_m, 2.0);
  EXPECT_LT(max_m, 3.0 + 1.74);
  EXPECT_LT(min_m + 0.1, max_m);
  const DepthFrame depth = loadDepthPng(path("cube_depth.png"), 1000.0);
  double valid_min = 1e9, valid_max = 0.0;
  for (const float z : depth.depth_m)
    if (std::isfinite(z) && z > 0.0f) {
      valid_min = std::min(valid_min, static_cast<double>(z));
      valid_max = std::max(valid_max, static_cast<double>(z));
    }
  EXPECT_NEAR(min_m, valid_min, 1.5e-3); // the depth PNG rounds to millimetres
  EXPECT_NEAR(max_m, valid_max, 1.5e-3);
  const RgbPng png = readRgbPng(path("cube_false_colour.png"));
  EXPECT_EQ(png.width, 320 + kColourBarPanelWidthPx);
  EXPECT_EQ(png.height, 240);
  expectColourBarColumn(png, 320 + 16, kColourBarMarginPx, 240 - 1 - kColourBarMarginPx);
}
