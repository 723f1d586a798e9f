// The evaluation plots (Korkalo & Kahn Figures 5-7 and generic per-frame curves): written as PNG files of the requested
// size that hold a drawing, not a blank page, without a DISPLAY (Xvfb through OffscreenDisplay), with clear errors.
#include <pcl/cad_tracking/renderer/offscreen_display.h>
#include <pcl/cad_tracking/visualization/plots.h>

#include "test_support.h"

#include <gtest/gtest.h>
#include <png.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

using namespace pcl::cad_tracking;

namespace {

struct DecodedPng
{
  int ihdr_width = 0;
  int ihdr_height = 0;
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> rgb;
};

std::uint32_t
bigEndian32(const std::vector<std::uint8_t>& bytes, std::size_t offset)
{
  return (std::uint32_t(bytes[offset]) << 24) | (std::uint32_t(bytes[offset + 1]) << 16) |
         (std::uint32_t(bytes[offset + 2]) << 8) | std::uint32_t(bytes[offset + 3]);
}

/** Reads the size from the IHDR chunk's bytes, then decodes the pixels with libpng (to RGB, whatever the file holds).
 */
DecodedPng
readPng(const std::string& path)
{
  DecodedPng decoded;
  std::ifstream file(path, std::ios::binary);
  const std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(file)), std::istreambuf_iterator<char>());
  const std::vector<std::uint8_t> signature = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
  if (bytes.size() < 33 || !std::equal(signature.begin(), signature.end(), bytes.begin()) ||
      std::string(bytes.begin() + 12, bytes.begin() + 16) != "IHDR") {
    ADD_FAILURE() << path << " is not a PNG file";
    return decoded;
  }
  decoded.ihdr_width = static_cast<int>(bigEndian32(bytes, 16));
  decoded.ihdr_height = static_cast<int>(bigEndian32(bytes, 20));

  png_image image{};
  image.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_memory(&image, bytes.data(), bytes.size())) {
    ADD_FAILURE() << path << ": " << image.message;
    return decoded;
  }
  image.format = PNG_FORMAT_RGB;
  decoded.rgb.resize(PNG_IMAGE_SIZE(image));
  if (!png_image_finish_read(&image, nullptr, decoded.rgb.data(), 0, nullptr)) {
    ADD_FAILURE() << path << ": " << image.message;
    decoded.rgb.clear();
    return decoded;
  }
  decoded.width = static_cast<int>(image.width);
  decoded.height = static_cast<int>(image.height);
  return decoded;
}

std::size_t
distinctColours(const DecodedPng& png)
{
  std::set<std::uint32_t> colours;
  for (std::size_t i = 0; i + 2 < png.rgb.size(); i += 3)
    colours.insert((std::uint32_t(png.rgb[i]) << 16) | (std::uint32_t(png.rgb[i + 1]) << 8) | png.rgb[i + 2]);
  return colours.size();
}

std::size_t
differingPixels(const DecodedPng& a, const DecodedPng& b)
{
  if (a.rgb.size() != b.rgb.size())
    return std::numeric_limits<std::size_t>::max();
  std::size_t differing = 0;
  for (std::size_t i = 0; i + 2 < a.rgb.size(); i += 3)
    differing += (a.rgb[i] != b.rgb[i] || a.rgb[i + 1] != b.rgb[i + 1] || a.rgb[i + 2] != b.rgb[i + 2]) ? 1 : 0;
  return differing;
}

/** Pixels of a colour close to `rgb` (within 40 per channel): how much of a given series' colour was drawn. */
std::size_t
pixelsNear(const DecodedPng& png, int r, int g, int b)
{
  std::size_t count = 0;
  for (std::size_t i = 0; i + 2 < png.rgb.size(); i += 3)
    count += (std::abs(png.rgb[i] - r) < 40 && std::abs(png.rgb[i + 1] - g) < 40 && std::abs(png.rgb[i + 2] - b) < 40)
                 ? 1
                 : 0;
  return count;
}

/** Checks a written plot: a PNG of the requested size whose IHDR and decoded pixels agree, with a real drawing on a
 * white page (many colours from text and lines, mostly white background). */
DecodedPng
expectPlot(const std::string& path, int width_px, int height_px)
{
  EXPECT_TRUE(std::filesystem::exists(path)) << path;
  const DecodedPng png = readPng(path);
  EXPECT_EQ(png.ihdr_width, width_px);
  EXPECT_EQ(png.ihdr_height, height_px);
  EXPECT_EQ(png.width, width_px);
  EXPECT_EQ(png.height, height_px);
  EXPECT_GT(distinctColours(png), 50u) << path;
  const std::size_t white = pixelsNear(png, 255, 255, 255);
  EXPECT_GT(white, png.rgb.size() / 3 / 2) << path << ": the background should be mostly white";
  EXPECT_LT(white, png.rgb.size() / 3) << path;
  return png;
}

std::vector<double>
wave(std::size_t count, double offset, double amplitude, double period)
{
  std::vector<double> values(count);
  for (std::size_t i = 0; i < count; ++i)
    values[i] = offset + amplitude * std::sin(2.0 * 3.14159265358979 * static_cast<double>(i) / period);
  return values;
}

DifferenceHistogram
exampleHistogram()
{
  DepthFrame ground_truth(100, 100);
  DepthFrame estimate(100, 100);
  for (int v = 0; v < 100; ++v)
    for (int u = 0; u < 100; ++u) {
      ground_truth.at(u, v) = 1.0f;
      // A spread of differences over -12..+12 mm plus a band of coarse outliers.
      estimate.at(u, v) = static_cast<float>(1.0 + (u < 95 ? 0.00025 * (u - 47) * std::cos(0.1 * v) : 0.1));
    }
  return metricA(ground_truth, estimate);
}

class PlotsTest : public pcl::cad_tracking::test::ScratchDirectoryTest
{
};

template <typename Exception, typename Function>
void
expectErrorNaming(const Function& function, const std::string& path)
{
  try {
    function();
    ADD_FAILURE() << "no exception for " << path;
  } catch (const Exception& error) {
    EXPECT_NE(std::string(error.what()).find(std::filesystem::path(path).filename().string()), std::string::npos)
        << error.what();
  } catch (const std::exception& error) {
    ADD_FAILURE() << "wrong exception type for " << path << ": " << error.what();
  }
}

} // namespace

TEST_F(PlotsTest, ErrorsPerFrameWritesTheRequestedSizeAndShowsResets)
{
  const std::vector<double> translation_mm = wave(300, 12.0, 6.0, 80.0);
  std::vector<double> rotation_deg = wave(300, 0.6, 0.3, 120.0);
  rotation_deg[150] = std::numeric_limits<double>::quiet_NaN(); // a gap, not an error

  const PlotSize size{900, 640};
  plotErrorsPerFrame(path("with_resets.png"), translation_mm, rotation_deg, {60, 200}, "Sequence: errors", size);
  plotErrorsPerFrame(path("no_resets.png"), translation_mm, rotation_deg, {}, "Sequence: errors", size);
  const DecodedPng with_resets = expectPlot(path("with_resets.png"), 900, 640);
  const DecodedPng no_resets = expectPlot(path("no_resets.png"), 900, 640);

  // Both series are drawn in their colours (red above, blue below).
  EXPECT_GT(pixelsNear(no_resets, 214, 39, 40), 400u);
  EXPECT_GT(pixelsNear(no_resets, 31, 119, 180), 400u);
  // Two dashed lines across two charts plus a legend entry each: hundreds of pixels differ.
  EXPECT_GT(differingPixels(with_resets, no_resets), 300u);
}

TEST_F(PlotsTest, PositionErrorsByMethodDrawEachMethodAndItsResetsInItsColour)
{
  // Figure 5 of the paper with three methods: red, green and blue lines, each method's resets in its own colour.
  const std::vector<double> model_mm = wave(200, 3.0, 1.0, 40.0);
  std::vector<double> baseline_mm(200);
  for (std::size_t i = 0; i < baseline_mm.size(); ++i)
    baseline_mm[i] = 0.2 * static_cast<double>(i % 90);      // drifts, reset every 90 frames
  std::vector<double> third_mm = wave(150, 10.0, 4.0, 25.0); // fewer frames: the axis spans the longest method
  third_mm[70] = std::numeric_limits<double>::quiet_NaN();   // a gap
  const PlotSize size{1000, 600};
  std::vector<MethodErrorSeries> methods = {
      {"model-based", model_mm, {}}, {"frame-to-frame", baseline_mm, {90, 180}}, {"third", third_mm, {}}};
  plotPositionErrorsByMethod(path("methods.png"), methods, "Sequence: sensor position error", size);
  const DecodedPng with_resets = expectPlot(path("methods.png"), 1000, 600);
  EXPECT_GT(pixelsNear(with_resets, 214, 39, 40), 400u);  // red: model-based
  EXPECT_GT(pixelsNear(with_resets, 44, 160, 44), 400u);  // green: frame-to-frame
  EXPECT_GT(pixelsNear(with_resets, 31, 119, 180), 400u); // blue: the third

  // The baseline's two resets are green dashed lines across the chart (and a legend entry): green pixels grow by
  // a good part of two chart heights, and no other colour does.
  methods[1].reset_frames.clear();
  plotPositionErrorsByMethod(path("methods_no_resets.png"), methods, "Sequence: sensor position error", size);
  const DecodedPng no_resets = expectPlot(path("methods_no_resets.png"), 1000, 600);
  EXPECT_GT(pixelsNear(with_resets, 44, 160, 44), pixelsNear(no_resets, 44, 160, 44) + 400u);
  EXPECT_LT(pixelsNear(with_resets, 214, 39, 40), pixelsNear(no_resets, 214, 39, 40) + 100u);
  EXPECT_GT(differingPixels(with_resets, no_resets), 400u);

  const std::string file = path("bad_methods.png");
  expectErrorNaming<std::invalid_argument>([&] { plotPositionErrorsByMethod(file, {}, "t"); }, file);
  expectErrorNaming<std::invalid_argument>([&] { plotPositionErrorsByMethod(file, {{"a", {}, {}}}, "t"); }, file);
  expectErrorNaming<std::invalid_argument>(
      [&] {
        plotPositionErrorsByMethod(file, {{"a", {1.0, 2.0}, {2}}}, "t");
      },
      file);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  expectErrorNaming<std::invalid_argument>(
      [&] {
        plotPositionErrorsByMethod(file, {{"a", {1.0}, {}}, {"b", {nan}, {}}}, "t");
      },
      file);
  EXPECT_FALSE(std::filesystem::exists(file));
}

TEST_F(PlotsTest, HistogramWritesBarsAndAnEmptyHistogramStillPlots)
{
  const DifferenceHistogram histogram = exampleHistogram();
  ASSERT_GT(histogram.coarse_outliers, 0u);
  plotHistogram(path("histogram.png"), histogram, "Error metric A", PlotSize{800, 600});
  const DecodedPng bars = expectPlot(path("histogram.png"), 800, 600);
  EXPECT_GT(pixelsNear(bars, 31, 119, 180), 5000u);

  // All coarse outliers, or no pixels at all: an empty chart that says so, not an error.
  plotHistogram(path("empty.png"), DifferenceHistogram(), "Error metric A, nothing rendered", PlotSize{800, 600});
  const DecodedPng empty = expectPlot(path("empty.png"), 800, 600);
  EXPECT_LT(pixelsNear(empty, 31, 119, 180), 1000u); // only the legend swatch
  EXPECT_GT(differingPixels(bars, empty), 5000u);
}

TEST_F(PlotsTest, SeriesPlotDrawsEveryCurve)
{
  const std::vector<std::vector<double>> timings_ms = {
      wave(100, 20.0, 3.0, 30.0), wave(80, 8.0, 1.0, 20.0), {4.0, 5.0, 4.5}};
  plotSeries(path("series.png"), timings_ms, {"render", "ICP", "preprocess"}, "frame number", "time (ms)",
             "Per-step timing", PlotSize{1000, 500});
  const DecodedPng png = expectPlot(path("series.png"), 1000, 500);
  EXPECT_GT(pixelsNear(png, 214, 39, 40), 300u);
  EXPECT_GT(pixelsNear(png, 31, 119, 180), 200u);
  EXPECT_GT(pixelsNear(png, 44, 160, 44), 20u);
}

TEST_F(PlotsTest, BadInputNamesTheFile)
{
  const std::string file = path("bad.png");
  expectErrorNaming<std::invalid_argument>([&] { plotErrorsPerFrame(file, {}, {}, {}, "t"); }, file);
  expectErrorNaming<std::invalid_argument>([&] { plotErrorsPerFrame(file, {1.0, 2.0}, {1.0}, {}, "t"); }, file);
  expectErrorNaming<std::invalid_argument>([&] { plotErrorsPerFrame(file, {1.0, 2.0}, {1.0, 2.0}, {2}, "t"); }, file);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  expectErrorNaming<std::invalid_argument>([&] { plotErrorsPerFrame(file, {nan}, {nan}, {}, "t"); }, file);
  expectErrorNaming<std::invalid_argument>([&] { plotSeries(file, {}, {}, "x", "y", "t"); }, file);
  expectErrorNaming<std::invalid_argument>([&] { plotSeries(file, {{1.0}}, {"a", "b"}, "x", "y", "t"); }, file);
  expectErrorNaming<std::invalid_argument>([&] { plotSeries(file, {{1.0}, {}}, {"a", "b"}, "x", "y", "t"); }, file);
  expectErrorNaming<std::invalid_argument>([&] { plotSeries(file, {{1.0}}, {"a"}, "x", "y", "t", {100, 100}); }, file);
  DifferenceHistogram no_bins;
  no_bins.counts.clear();
  expectErrorNaming<std::invalid_argument>([&] { plotHistogram(file, no_bins, "t"); }, file);
  EXPECT_FALSE(std::filesystem::exists(file)) << "bad input is refused before anything is written";

  const std::string unwritable = path("no_such_directory/plot.png");
  expectErrorNaming<std::runtime_error>(
      [&] {
        plotSeries(unwritable, {{1.0, 2.0}}, {"a"}, "x", "y", "t");
      },
      unwritable);
  expectErrorNaming<std::runtime_error>([&] { plotHistogram(unwritable, exampleHistogram(), "t"); }, unwritable);
}

TEST_F(PlotsTest, WorksWithoutADisplay)
{
  const char* outer = std::getenv("DISPLAY");
  if (outer != nullptr)
    GTEST_SKIP() << "a DISPLAY is set (" << outer << "); this test is about running without one";
  plotSeries(path("headless.png"), {wave(50, 1.0, 0.5, 10.0)}, {"a"}, "frame number", "value (mm)", "Headless",
             PlotSize{640, 480});
  expectPlot(path("headless.png"), 640, 480);
  // The Xvfb the plot started has been stopped again.
  EXPECT_EQ(std::getenv("DISPLAY"), nullptr);
}

TEST_F(PlotsTest, CurvesAgainstSharedXValuesAreDrawnAndBadXIsRefused)
{
  const std::string png = path("curves.png");
  pcl::cad_tracking::plotCurves(png, {0.25, 0.3, 0.35}, {{1.0, 2.0, 1.5}, {0.5, 1.0}}, {"a", "b"}, "depth (m)",
                                "sigma (mm)", "curves");
  EXPECT_GT(std::filesystem::file_size(png), 1000u);
  EXPECT_THROW(pcl::cad_tracking::plotCurves(path("bad.png"), {0.3, 0.2}, {{1.0, 2.0}}, {"a"}, "x", "y", "t"),
               std::invalid_argument);
  EXPECT_THROW(pcl::cad_tracking::plotCurves(path("bad.png"), {0.1}, {{1.0, 2.0}}, {"a"}, "x", "y", "t"),
               std::invalid_argument);
}

namespace {

/** Metric B of `differences_m` (one pixel each: estimate depth 1 m + d against raw depth 1 m), binned as the pooled
 * histograms of evaluateTracking() are: 1 um bins over the paper's +-50 mm. */
DifferenceHistogram
histogramOf(const std::vector<double>& differences_m)
{
  DepthFrame estimate(static_cast<int>(differences_m.size()), 1), raw(static_cast<int>(differences_m.size()), 1);
  for (std::size_t i = 0; i < differences_m.size(); ++i) {
    raw.depth_m[i] = 1.0f;
    estimate.depth_m[i] = static_cast<float>(1.0 + differences_m[i]);
  }
  return metricB(estimate, raw, 1e-6, 0.05);
}

/** Differences spread evenly over [-half_width_m, half_width_m], plus `outliers` at 0.2 m (coarse outliers). */
std::vector<double>
spread(int count, double half_width_m, int outliers)
{
  std::vector<double> values;
  for (int i = 0; i < count; ++i)
    values.push_back(-half_width_m + 2.0 * half_width_m * (i + 0.5) / count);
  for (int i = 0; i < outliers; ++i)
    values.push_back(0.2);
  return values;
}

double
sum(const std::vector<double>& values)
{
  double total = 0.0;
  for (const double value : values)
    total += value;
  return total;
}

} // namespace

TEST(HistogramView, SubMillimetreDataGetsSubMillimetreBinsAndCountsAddUp)
{
  // 0.3 mm wide bulk (float depth around 1 m resolves about 0.06 um), 10 coarse outliers in 2010 pixels.
  const DifferenceHistogram histogram = histogramOf(spread(2000, 0.3e-3, 10));
  const HistogramView view = makeHistogramView(histogram, HistogramBinning::from_data);
  // The 99.5th percentile is just below 0.3 mm: range 0.3 mm (a nice number), 50 bins of 12 um.
  EXPECT_NEAR(view.range_m, 0.3e-3, 1e-9);
  EXPECT_NEAR(view.bin_width_m, 12e-6, 1e-12);
  ASSERT_EQ(view.counts.size(), 50u);
  EXPECT_NEAR(view.centres_m.front(), -0.3e-3 + 6e-6, 1e-9);
  EXPECT_DOUBLE_EQ(sum(view.counts) + view.below_range + view.above_range + static_cast<double>(view.coarse_outliers),
                   2010.0);
  EXPECT_EQ(view.pixels, 2010u);
  EXPECT_EQ(view.coarse_outliers, 10u);
  // Evenly spread: every bin holds 2000 / 50 pixels (one either way where a value sits on a float-rounded edge).
  for (const double count : view.counts)
    EXPECT_NEAR(count, 40.0, 2.0);

  // Wider data: 7 mm -> 8 mm range, 0.32 mm bins; the bulk spans 7 / 8 of the 50 bins.
  const HistogramView wide = makeHistogramView(histogramOf(spread(5000, 7e-3, 0)));
  EXPECT_NEAR(wide.range_m, 8e-3, 1e-9);
  EXPECT_NEAR(wide.bin_width_m, 0.32e-3, 1e-12);
  EXPECT_DOUBLE_EQ(sum(wide.counts), 5000.0);
}

TEST(HistogramView, AFewPerCentOfTailDoNotCrushTheBulk)
{
  // Castle-simu's metric B in miniature: 96 % of the pixels within +-0.02 mm, 4 % at depth edges 2-4 mm off. The
  // 0.5 / 99.5 percentiles lie in the tail; Tukey's fences (quartiles -/+ 3 IQR = +-0.07 mm) bound the view.
  std::vector<double> values = spread(9600, 0.02e-3, 0);
  for (int i = 0; i < 400; ++i)
    values.push_back((i % 2 == 0 ? -1.0 : 1.0) * (2e-3 + 2e-3 * i / 400.0));
  const HistogramView view = makeHistogramView(histogramOf(values));
  // 0.08 mm rounded to whole 1 um source bins (the view regroups them exactly): 0.081 mm in 3 um bins.
  EXPECT_GE(view.range_m, 0.07e-3);
  EXPECT_LE(view.range_m, 0.1e-3);
  EXPECT_LE(view.bin_width_m, 4e-6);
  EXPECT_DOUBLE_EQ(sum(view.counts), 9600.0);
  EXPECT_DOUBLE_EQ(view.below_range + view.above_range, 400.0); // counted, and the legend says so
  EXPECT_NE(histogramLegend(view).find("400 beyond"), std::string::npos) << histogramLegend(view);
}

TEST(HistogramView, PaperBinningIsTwoMillimetreBinsOverFiftyMillimetres)
{
  const DifferenceHistogram histogram = histogramOf(spread(2000, 0.3e-3, 10));
  const HistogramView view = makeHistogramView(histogram, HistogramBinning::paper);
  EXPECT_NEAR(view.range_m, 0.05, 1e-12);
  EXPECT_NEAR(view.bin_width_m, 0.002, 1e-12);
  ASSERT_EQ(view.counts.size(), 50u);
  EXPECT_DOUBLE_EQ(view.below_range + view.above_range, 0.0);
  // All 2000 in-range pixels within +-0.3 mm: the two bars either side of 0.
  EXPECT_DOUBLE_EQ(view.counts[24] + view.counts[25], 2000.0);
  EXPECT_DOUBLE_EQ(sum(view.counts), 2000.0);
  // The paper's own histogram (2 mm bins) gives the same view.
  DifferenceHistogram paper = metricB(DepthFrame(), DepthFrame());
  EXPECT_EQ(makeHistogramView(paper, HistogramBinning::paper).counts.size(), 50u);
}

TEST(HistogramView, LegendPrintsTheSummarysCoarseOutlierPercentage)
{
  const DifferenceHistogram histogram = histogramOf(spread(2000, 0.3e-3, 10));
  // pcl_cad_track's summary prints 100 * coarse_outlier_ratio as "%.3f %%": 10 / 2010 = 0.498 %.
  char summary[32];
  std::snprintf(summary, sizeof(summary), "%.3f %%", 100.0 * histogram.coarse_outlier_ratio);
  EXPECT_EQ(std::string(summary), "0.498 %");
  for (const HistogramBinning binning : {HistogramBinning::from_data, HistogramBinning::paper}) {
    const std::string legend = histogramLegend(makeHistogramView(histogram, binning));
    EXPECT_NE(legend.find(std::string("coarse outliers ") + summary + " (|d| > 50 mm)"), std::string::npos) << legend;
    EXPECT_NE(legend.find("2010 pixels"), std::string::npos) << legend;
  }
}

TEST_F(PlotsTest, HistogramOfCountsAndSinglePointSeriesDrawWithoutVtkErrors)
{
  const DifferenceHistogram histogram = histogramOf(spread(2000, 0.3e-3, 10));
  testing::internal::CaptureStderr();
  plotHistogram(path("from_data.png"), histogram, "sub-mm", HistogramBinning::from_data, PlotSize{640, 480});
  plotHistogram(path("paper.png"), histogram, "paper", HistogramBinning::paper, PlotSize{640, 480});
  // One frame: one value per series.
  plotSeries(path("one.png"), {{3.0}, {1.0}}, {"a", "b"}, "frame number", "time (ms)", "one frame", PlotSize{640, 480});
  plotCurves(path("one_curve.png"), {7.0}, {{3.0}}, {"a"}, "frame number", "time (ms)", "one frame",
             PlotSize{640, 480});
  plotErrorsPerFrame(path("one_error.png"), {1.0}, {0.1}, {}, "one frame", PlotSize{640, 480});
  const std::string errors = testing::internal::GetCapturedStderr();
  EXPECT_EQ(errors.find("Attempted to paint"), std::string::npos) << errors;
  EXPECT_EQ(errors.find("ERROR: In"), std::string::npos) << errors;
  for (const char* name : {"one.png", "one_curve.png", "one_error.png"})
    expectPlot(path(name), 640, 480);
  // Evenly spread data fills much of the chart with bars: not "mostly white", but drawn at the size asked.
  for (const char* name : {"from_data.png", "paper.png"}) {
    const DecodedPng png = readPng(path(name));
    EXPECT_EQ(png.width, 640) << name;
    EXPECT_EQ(png.height, 480) << name;
    EXPECT_GT(distinctColours(png), 50u) << name;
  }
}
