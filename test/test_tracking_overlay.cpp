// The per-frame debugging images (pcl_cad_track -overlay): on ViSP's Castle-simu frames (real data with exact ground
// truth) the model's outline drawn at a pose must lie where the ground truth puts it, and the residual must read
// "zero" at the ground truth and show the sign of an error; the program writes them for the poses it tracks.
// (Castle-simu's frames also show surfaces the dataset's CAD files lack, so the raw depth's own outline is not the
// model's: the reference is the model rendered at the ground truth.)
#include <pcl/cad_tracking/io/visp_castle_simu.h>
#include <pcl/cad_tracking/model/cad_model_io.h>
#include <pcl/cad_tracking/model/mesh_primitives.h>
#include <pcl/cad_tracking/renderer/depth_renderer.h>
#include <pcl/cad_tracking/visualization/tracking_overlay.h>
#include <pcl/cad_tracking/visualization/tracking_viewer.h>

#include <gtest/gtest.h>
#include <png.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>
#include <sys/wait.h>
#include <unistd.h>

using namespace pcl::cad_tracking;

namespace {

bool
isWhite(const RgbImage& image, int u, int v)
{
  const std::uint8_t* p = &image.rgb[(static_cast<std::size_t>(v) * image.width + u) * 3];
  return p[0] == 255 && p[1] == 255 && p[2] == 255;
}

/** Pixels with depth that have a 4-neighbour without: the outline of what `depth` shows. */
bool
onOutline(const DepthFrame& depth, int u, int v)
{
  if (!std::isfinite(depth.at(u, v)))
    return false;
  const int du[4] = {1, -1, 0, 0}, dv[4] = {0, 0, 1, -1};
  for (int n = 0; n < 4; ++n) {
    const int x = u + du[n], y = v + dv[n];
    if (x < 0 || y < 0 || x >= depth.width || y >= depth.height || !std::isfinite(depth.at(x, y)))
      return true;
  }
  return false;
}

/** Share of the overlay's white (model outline) pixels within 1 pixel of the outline of `reference`. */
double
outlineAgreement(const RgbImage& overlay, const DepthFrame& reference, std::size_t& white_pixels)
{
  std::size_t near = 0;
  white_pixels = 0;
  for (int v = 0; v < reference.height; ++v)
    for (int u = 0; u < reference.width; ++u) {
      if (!isWhite(overlay, u, v))
        continue;
      ++white_pixels;
      bool found = false;
      for (int dv = -1; dv <= 1 && !found; ++dv)
        for (int du = -1; du <= 1 && !found; ++du) {
          const int x = u + du, y = v + dv;
          found = x >= 0 && y >= 0 && x < reference.width && y < reference.height && onOutline(reference, x, y);
        }
      near += found ? 1 : 0;
    }
  return white_pixels > 0 ? static_cast<double>(near) / static_cast<double>(white_pixels) : 0.0;
}

/** Share of the pixels where both have depth whose residual colour is within 16 of white in every channel. */
double
neutralShare(const RgbImage& residual, const DepthFrame& raw, const DepthFrame& model)
{
  std::size_t both = 0, neutral = 0;
  for (int v = 0; v < raw.height; ++v)
    for (int u = 0; u < raw.width; ++u)
      if (std::isfinite(raw.at(u, v)) && std::isfinite(model.at(u, v))) {
        ++both;
        const std::uint8_t* p = &residual.rgb[(static_cast<std::size_t>(v) * residual.width + u) * 3];
        neutral += p[0] >= 239 && p[1] >= 239 && p[2] >= 239 ? 1 : 0;
      }
  return both > 0 ? static_cast<double>(neutral) / static_cast<double>(both) : 0.0;
}

RgbImage
readPng(const std::string& path)
{
  png_image image{};
  image.version = PNG_IMAGE_VERSION;
  RgbImage result;
  if (!png_image_begin_read_from_file(&image, path.c_str())) {
    ADD_FAILURE() << path << ": " << image.message;
    return result;
  }
  image.format = PNG_FORMAT_RGB;
  result = RgbImage(static_cast<int>(image.width), static_cast<int>(image.height));
  if (!png_image_finish_read(&image, nullptr, result.rgb.data(), 0, nullptr))
    ADD_FAILURE() << path << ": " << image.message;
  return result;
}

class TrackingOverlayTest : public ::testing::Test
{
protected:
  static void SetUpTestSuite()
  {
    dataset_ = new CastleSimuDataset();
    renderer_ = new DepthRenderer(DepthRendererBackend::SOFTWARE);
    renderer_->setIntrinsics(dataset_->depthIntrinsics());
    renderer_->setModel(loadCadModel(dataset_->modelParts()));
  }
  static void TearDownTestSuite()
  {
    delete renderer_;
    delete dataset_;
  }
  static CastleSimuDataset* dataset_;
  static DepthRenderer* renderer_;
};
CastleSimuDataset* TrackingOverlayTest::dataset_ = nullptr;
DepthRenderer* TrackingOverlayTest::renderer_ = nullptr;

} // namespace

TEST_F(TrackingOverlayTest, TheOutlineLandsOnTheObjectAtTheGroundTruthAndOffItWhenThePoseIsOff)
{
  for (const int frame : {0, 20, 39}) {
    SCOPED_TRACE("frame " + std::to_string(frame));
    const DepthFrame raw = dataset_->loadDepth(frame);
    const Eigen::Isometry3d truth = dataset_->depthCameraFromModel(frame);
    const DepthFrame at_truth = renderer_->render(truth);
    std::size_t white = 0;
    EXPECT_DOUBLE_EQ(outlineAgreement(trackingOverlay(raw, at_truth), at_truth, white), 1.0);
    EXPECT_GT(white, 300u);
    // Where the raw depth has no surface the outline is still drawn (it is the model's, not the frame's).
    std::size_t white_on_nothing = 0;
    const RgbImage overlay = trackingOverlay(raw, at_truth);
    for (int v = 0; v < raw.height; ++v)
      for (int u = 0; u < raw.width; ++u)
        white_on_nothing += isWhite(overlay, u, v) && !std::isfinite(raw.at(u, v)) ? 1 : 0;
    EXPECT_LT(white_on_nothing, white); // most of it lies on raw surface

    Eigen::Isometry3d off = truth;
    off.translation() += Eigen::Vector3d(0.02, -0.01, 0.0);
    EXPECT_LT(outlineAgreement(trackingOverlay(raw, renderer_->render(off)), at_truth, white), 0.5);
  }
}

TEST_F(TrackingOverlayTest, TheResidualReadsZeroAtTheGroundTruthAndShowsTheSignOfAnError)
{
  const DepthFrame raw = dataset_->loadDepth(20);
  const Eigen::Isometry3d truth = dataset_->depthCameraFromModel(20);
  const DepthFrame at_truth = renderer_->render(truth);
  double range_mm = 0.0;
  const RgbImage exact = signedResidualImage(raw, at_truth, range_mm);
  EXPECT_EQ(exact.width, raw.width + residualColourBarWidthPx());
  EXPECT_EQ(exact.height, raw.height);
  // The range is the 95th percentile of |raw - model|, rounded up to 1, 2 or 5 times a power of ten.
  std::vector<double> magnitudes_mm;
  for (std::size_t i = 0; i < raw.depth_m.size(); ++i)
    if (std::isfinite(raw.depth_m[i]) && std::isfinite(at_truth.depth_m[i]))
      magnitudes_mm.push_back(std::abs(raw.depth_m[i] - at_truth.depth_m[i]) * 1000.0);
  std::sort(magnitudes_mm.begin(), magnitudes_mm.end());
  const double p95_mm = magnitudes_mm[magnitudes_mm.size() * 95 / 100];
  EXPECT_GE(range_mm, p95_mm);
  EXPECT_LE(range_mm, 2.5 * std::max(p95_mm, 0.1));
  const double mantissa = range_mm / std::pow(10.0, std::floor(std::log10(range_mm) + 1e-9));
  EXPECT_TRUE(std::abs(mantissa - 1.0) < 1e-9 || std::abs(mantissa - 2.0) < 1e-9 || std::abs(mantissa - 5.0) < 1e-9)
      << range_mm;
  // At a 10 mm range the ground truth reads white (within 0.6 mm) on most of the model: 88 % on this frame, where
  // the frame differs from the dataset's CAD files at two windows and an inclined face (a few mm there).
  TrackingOverlayOptions ten_mm;
  ten_mm.residual_range_mm = 10.0;
  EXPECT_GT(neutralShare(signedResidualImage(raw, at_truth, range_mm, ten_mm), raw, at_truth), 0.85);

  // The model 5 mm farther from the camera than the raw surface: raw - model < 0, blue, at a fixed 10 mm range.
  Eigen::Isometry3d farther = truth;
  farther.translation() += Eigen::Vector3d(0.0, 0.0, 0.005);
  const DepthFrame model_farther = renderer_->render(farther);
  TrackingOverlayOptions options;
  options.residual_range_mm = 10.0;
  const RgbImage off = signedResidualImage(raw, model_farther, range_mm, options);
  EXPECT_DOUBLE_EQ(range_mm, 10.0);
  std::size_t both = 0, blue = 0;
  for (int v = 0; v < raw.height; ++v)
    for (int u = 0; u < raw.width; ++u)
      if (std::isfinite(raw.at(u, v)) && std::isfinite(model_farther.at(u, v))) {
        ++both;
        const std::uint8_t* p = &off.rgb[(static_cast<std::size_t>(v) * off.width + u) * 3];
        std::uint8_t expected[3];
        residualColour(-5.0, 10.0, expected);
        blue += p[2] == 255 && std::abs(p[0] - expected[0]) <= 40 ? 1 : 0;
      }
  EXPECT_GT(static_cast<double>(blue) / static_cast<double>(both), 0.8);

  // The colour bar: red at the top, white in the middle, blue at the bottom.
  const int bar_u = raw.width + 10;
  const std::uint8_t* top = &exact.rgb[(static_cast<std::size_t>(12) * exact.width + bar_u) * 3];
  const std::uint8_t* middle = &exact.rgb[(static_cast<std::size_t>((12 + raw.height - 24) / 2) * exact.width + bar_u) * 3];
  const std::uint8_t* bottom = &exact.rgb[(static_cast<std::size_t>(raw.height - 24) * exact.width + bar_u) * 3];
  EXPECT_EQ(top[0], 255);
  EXPECT_LT(top[2], 10);
  EXPECT_GT(middle[0], 245);
  EXPECT_GT(middle[1], 245);
  EXPECT_GT(middle[2], 245);
  EXPECT_EQ(bottom[2], 255);
  EXPECT_LT(bottom[0], 10);
}

TEST_F(TrackingOverlayTest, SizesMustAgree)
{
  const DepthFrame raw = dataset_->loadDepth(0);
  double range_mm = 0.0;
  EXPECT_THROW(trackingOverlay(raw, DepthFrame(320, 240)), std::invalid_argument);
  EXPECT_THROW(signedResidualImage(raw, DepthFrame(320, 240), range_mm), std::invalid_argument);
}

TEST_F(TrackingOverlayTest, PclCadTrackWritesTheImagesOfEveryFrame)
{
  const std::filesystem::path bin = std::filesystem::read_symlink("/proc/self/exe").parent_path();
  const std::filesystem::path out =
      std::filesystem::temp_directory_path() / ("pcl_cad_overlay_test_" + std::to_string(getpid()));
  std::filesystem::remove_all(out);
  const std::string command = (bin / "pcl_cad_track").string() + " -sequence castle-simu -frames 2 -no_auto_init -out " +
                              (out / "track").string() + " -overlay " + (out / "overlay").string() + " > " +
                              (out.string() + ".log") + " 2>&1";
  const int status = std::system(command.c_str());
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << command;
  for (const int frame : {0, 1}) {
    char name[32];
    std::snprintf(name, sizeof(name), "%05d.png", frame);
    const RgbImage overlay = readPng((out / "overlay" / ("overlay_" + std::string(name))).string());
    const RgbImage residual = readPng((out / "overlay" / ("residual_" + std::string(name))).string());
    const DepthFrame raw = dataset_->loadDepth(frame);
    ASSERT_EQ(overlay.width, raw.width);
    ASSERT_EQ(overlay.height, raw.height);
    EXPECT_EQ(residual.width, raw.width + residualColourBarWidthPx());
    std::size_t white = 0;
    // The tracked pose is within 0.1 mm of the truth: its outline lies where the ground truth puts the model's.
    const DepthFrame at_truth = renderer_->render(dataset_->depthCameraFromModel(frame));
    EXPECT_GT(outlineAgreement(overlay, at_truth, white), 0.97);
    EXPECT_GT(white, 300u);
    // Residual pixels inside the model are coloured (not the grey of "raw only", not black).
    std::size_t coloured = 0, inside = 0;
    for (int v = 0; v < raw.height; ++v)
      for (int u = 0; u < raw.width; ++u)
        if (std::isfinite(raw.at(u, v)) && std::isfinite(at_truth.at(u, v))) {
          ++inside;
          const std::uint8_t* p = &residual.rgb[(static_cast<std::size_t>(v) * residual.width + u) * 3];
          coloured += (p[0] == 255 || p[2] == 255) ? 1 : 0;
        }
    EXPECT_GT(static_cast<double>(coloured) / static_cast<double>(inside), 0.95);
  }
  std::filesystem::remove_all(out);
  std::filesystem::remove(out.string() + ".log");
}

TEST_F(TrackingOverlayTest, PclCadTrackShowsTheViewerAndSavesItsScreenshots)
{
  // The window opens on the library's Xvfb when there is no DISPLAY; its screenshots are what a user would see.
  const std::filesystem::path bin = std::filesystem::read_symlink("/proc/self/exe").parent_path();
  const std::filesystem::path out =
      std::filesystem::temp_directory_path() / ("pcl_cad_viewer_test_" + std::to_string(getpid()));
  std::filesystem::remove_all(out);
  const std::string log = out.string() + ".log";
  const std::string command = (bin / "pcl_cad_track").string() + " -sequence castle-simu -frames 2 -no_auto_init -out " +
                              (out / "track").string() + " -view -view_screenshots " + (out / "view").string() +
                              " > " + log + " 2>&1";
  const int status = std::system(command.c_str());
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << command;
  for (const int frame : {0, 1}) {
    char name[32];
    std::snprintf(name, sizeof(name), "view_%05d.png", frame);
    const RgbImage view = readPng((out / "view" / name).string());
    ASSERT_EQ(view.width, 1024);
    ASSERT_EQ(view.height, 768);
    // Raw points on the model at the tracked pose are drawn white (zero residual), those the model does not cover
    // grey (Castle-simu's frames show more than its CAD files); none is orange (rejected by the distance gate).
    std::size_t white = 0, grey = 0, orange = 0;
    for (std::size_t i = 0; i < view.rgb.size(); i += 3) {
      const std::uint8_t r = view.rgb[i], g = view.rgb[i + 1], b = view.rgb[i + 2];
      white += r > 235 && g > 235 && b > 235 ? 1 : 0;
      grey += r == 110 && g == 110 && b == 110 ? 1 : 0;
      orange += r > 235 && g > 120 && g < 160 && b < 20 ? 1 : 0;
    }
    EXPECT_GT(white, 5000u) << name;
    EXPECT_GT(grey, 500u) << name;
    EXPECT_LT(orange, 50u) << name;
  }
  std::ifstream printed(log);
  const std::string text((std::istreambuf_iterator<char>(printed)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("wrote 2 view_NNNNN.png"), std::string::npos) << text;
  EXPECT_EQ(text.find("deprecated"), std::string::npos) << text;
  std::filesystem::remove_all(out);
  std::filesystem::remove(log);
}

TEST_F(TrackingOverlayTest, TheViewersKeysPauseStepAndClose)
{
  // The keys go through the window's VTK interactor and PCL's interactor style, as a keyboard's do.
  const CameraIntrinsics intrinsics = dataset_->depthIntrinsics();
  const Eigen::Isometry3d truth = dataset_->depthCameraFromModel(0);
  const DepthFrame raw = dataset_->loadDepth(0);
  const DepthFrame model_depth = renderer_->render(truth);
  TrackingViewer viewer(loadCadModel(dataset_->modelParts()), intrinsics);
  EXPECT_FALSE(viewer.paused());
  EXPECT_TRUE(viewer.show(0, raw, model_depth, truth, TrackingState::tracking, ""));
  viewer.pressKey("space");
  EXPECT_TRUE(viewer.paused());
  // Paused, show() would wait for a key; n lets exactly one frame through and the viewer stays paused.
  viewer.pressKey("n");
  EXPECT_TRUE(viewer.show(1, raw, model_depth, truth, TrackingState::tracking, ""));
  EXPECT_TRUE(viewer.paused());
  viewer.pressKey("space");
  EXPECT_FALSE(viewer.paused());
  EXPECT_TRUE(viewer.show(2, raw, model_depth, truth, TrackingState::tracking, ""));
  // q closes the window: show() says so, and pcl_cad_track then stops showing.
  viewer.pressKey("q");
  EXPECT_FALSE(viewer.show(3, raw, model_depth, truth, TrackingState::tracking, ""));
}

TEST(TrackingOverlayObjects, EachObjectIsOutlinedInItsOwnColourAlsoWhereTwoTouch)
{
  // Two boxes side by side, touching, in front of a wall that plays the support plane (id 2 = num_objects).
  CameraIntrinsics intrinsics;
  intrinsics.fx = intrinsics.fy = 525.0;
  intrinsics.cx = 159.5;
  intrinsics.cy = 119.5;
  intrinsics.width = 320;
  intrinsics.height = 240;
  DepthRenderer renderer(DepthRendererBackend::SOFTWARE);
  renderer.setIntrinsics(intrinsics);
  const TriangleMesh box = makeBoxMesh(Eigen::Vector3d(-0.05, -0.05, -0.05), Eigen::Vector3d(0.05, 0.05, 0.05));
  renderer.setModels({box, box, makePlaneMesh(2.0, 2.0)});
  const std::vector<Eigen::Isometry3d> poses = {Eigen::Isometry3d(Eigen::Translation3d(-0.05, 0.0, 0.8)),
                                                Eigen::Isometry3d(Eigen::Translation3d(0.05, 0.0, 0.8)),
                                                Eigen::Isometry3d(Eigen::Translation3d(0.0, 0.0, 1.2))};
  DepthFrame depth;
  ObjectIdImage ids;
  renderer.render(poses, depth, ids);
  const RgbImage overlay = trackingOverlay(depth, depth, ids, 2);
  std::uint8_t first[3], second[3];
  objectOverlayColour(0, first);
  objectOverlayColour(1, second);
  const auto colourAt = [&](int u, int v, const std::uint8_t rgb[3]) {
    const std::uint8_t* p = &overlay.rgb[(static_cast<std::size_t>(v) * overlay.width + u) * 3];
    return p[0] == rgb[0] && p[1] == rgb[1] && p[2] == rgb[2];
  };
  // Every pixel of an object with a 4-neighbour of another id is drawn in its object's colour, the contact line
  // included; nothing of the plane is drawn, and an object's inside shows the raw depth's colour.
  std::size_t outlined[2] = {0, 0}, contact[2] = {0, 0};
  for (int v = 1; v + 1 < depth.height; ++v)
    for (int u = 1; u + 1 < depth.width; ++u) {
      const std::uint16_t id = ids.at(u, v);
      if (id >= 2) {
        EXPECT_FALSE(colourAt(u, v, first) || colourAt(u, v, second)) << u << ", " << v;
        continue;
      }
      const bool border = ids.at(u - 1, v) != id || ids.at(u + 1, v) != id || ids.at(u, v - 1) != id ||
                          ids.at(u, v + 1) != id;
      const bool touches_other = ids.at(u - 1, v) == 1 - id || ids.at(u + 1, v) == 1 - id;
      EXPECT_EQ(colourAt(u, v, id == 0 ? first : second), border) << u << ", " << v;
      outlined[id] += border ? 1 : 0;
      contact[id] += touches_other ? 1 : 0;
    }
  EXPECT_GT(outlined[0], 200u);
  EXPECT_GT(outlined[1], 200u);
  EXPECT_GT(contact[0], 50u); // the contact line, drawn on both sides
  EXPECT_GT(contact[1], 50u);
  EXPECT_FALSE(first[0] == second[0] && first[1] == second[1] && first[2] == second[2]);
  EXPECT_THROW(trackingOverlay(depth, depth, ObjectIdImage(10, 10), 2), std::invalid_argument);
}

TEST_F(TrackingOverlayTest, TheViewerOfSeveralObjectsShowsThemInTheCamerasFrame)
{
  // Castle-simu's castle as two objects (its two parts), each at the truth: the raw points on them are drawn white
  // (zero residual against the joint render), in the camera's frame.
  const CastleSimuDataset& dataset = *dataset_;
  const std::vector<CadModelPart> parts = dataset.modelParts();
  ASSERT_EQ(parts.size(), 2u);
  const TriangleMesh castle = loadCadModel(std::vector<CadModelPart>{parts[0]});
  const TriangleMesh cube = loadCadModel(std::vector<CadModelPart>{parts[1]});
  const Eigen::Isometry3d truth = dataset.depthCameraFromModel(0);
  DepthRenderer renderer(DepthRendererBackend::SOFTWARE);
  renderer.setIntrinsics(dataset.depthIntrinsics());
  renderer.setModels({castle, cube});
  DepthFrame joint;
  ObjectIdImage ids;
  renderer.render(std::vector<Eigen::Isometry3d>{truth, truth}, joint, ids);
  const DepthFrame raw = dataset.loadDepth(0);
  const std::filesystem::path out =
      std::filesystem::temp_directory_path() / ("pcl_cad_viewer_objects_" + std::to_string(getpid()));
  std::filesystem::create_directories(out);
  TrackingViewerOptions options;
  options.screenshot_dir = out.string();
  TrackingViewer viewer({{"castle", castle}, {"cube", cube}}, dataset.depthIntrinsics(), options);
  EXPECT_THROW(viewer.show(0, raw, joint, truth, TrackingState::tracking, ""), std::logic_error);
  EXPECT_THROW(viewer.showObjects(0, raw, joint, {truth}, {true}, {TrackingState::tracking}), std::invalid_argument);
  EXPECT_TRUE(viewer.showObjects(0, raw, joint, {truth, truth}, {true, true},
                                 {TrackingState::tracking, TrackingState::uncertain}));
  EXPECT_EQ(viewer.screenshotsWritten(), 1);
  const RgbImage view = readPng((out / "view_00000.png").string());
  ASSERT_EQ(view.width, 1024);
  ASSERT_EQ(view.height, 768);
  std::size_t white = 0;
  for (std::size_t i = 0; i < view.rgb.size(); i += 3)
    white += view.rgb[i] > 235 && view.rgb[i + 1] > 235 && view.rgb[i + 2] > 235 ? 1 : 0;
  EXPECT_GT(white, 5000u);
  // An object without a pose is not drawn; q closes the window.
  EXPECT_TRUE(viewer.showObjects(1, raw, joint, {truth, truth}, {true, false},
                                 {TrackingState::tracking, TrackingState::lost}));
  viewer.pressKey("q");
  EXPECT_FALSE(viewer.showObjects(2, raw, joint, {truth, truth}, {true, true},
                                  {TrackingState::tracking, TrackingState::tracking}));
  std::filesystem::remove_all(out);
}
