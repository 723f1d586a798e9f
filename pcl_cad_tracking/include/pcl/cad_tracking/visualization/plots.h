#pragma once

#include <pcl/cad_tracking/evaluation/reprojection_metrics.h>

#include <string>
#include <vector>

namespace pcl {
namespace cad_tracking {

// The plots are drawn with VTK's charts in an offscreen window, which needs an X display: each call acquires
// OffscreenDisplay, so without a DISPLAY each call starts and stops its own Xvfb (about 0.3 s). A program that draws
// many plots holds an OffscreenDisplay::Ptr (or a DepthRenderer, which holds one) for as long as it plots. Like all VTK
// rendering, not thread-safe. Fonts and borders scale with the image; titles too long for the width are set smaller.

/** \brief Size of a plot image, pixels. */
struct PlotSize
{
  int width_px = 1200;
  int height_px = 800;
};

/** \brief Korkalo & Kahn's Figure 5 as a PNG: the translation error (top chart, mm) and rotation error (bottom chart,
 * degrees) against the frame number, one value per frame starting at frame 0, with a dashed vertical line at every
 * frame where the tracker was reset (the paper's "vertical lines denote tracker resets").
 *
 * Drawn with VTK's charts in an offscreen window (an Xvfb display is started when DISPLAY is unset, see
 * OffscreenDisplay). NaN values (frames where no error could be computed) leave gaps in the curves.
 * \param[in] translation_error_mm which translation measure is the caller's choice; the axis says "mm" only, so say
 * which in `title` (e.g. "sensor position error")
 * \param[in] reset_frames frame numbers of the resets, each in [0, number of frames)
 * \throws std::invalid_argument naming the file if the series are empty, differ in length, hold no finite value, or a
 * reset frame is out of range, or the size is not in [200, 8192] pixels
 * \throws std::runtime_error naming the file if it cannot be written */
void plotErrorsPerFrame(const std::string& png_path, const std::vector<double>& translation_error_mm,
                        const std::vector<double>& rotation_error_deg, const std::vector<int>& reset_frames,
                        const std::string& title, const PlotSize& size = {});

/** \brief One tracking method's curve in plotPositionErrorsByMethod(). */
struct MethodErrorSeries
{
  std::string name;              ///< legend label, e.g. "model-based"
  std::vector<double> error_mm;  ///< one value per frame starting at frame 0, millimetres; NaN leaves a gap
  std::vector<int> reset_frames; ///< frames at which this method was reset, each in [0, error_mm.size())
};

/** \brief Korkalo & Kahn's Figure 5 with several methods on one chart: each method's position error per frame as a
 * line of its own colour (in order: red, green, blue, as the paper draws the model-based tracker, KinectFusion and
 * the third method, then further colours of the palette), with a dashed vertical line in the same colour at every
 * frame where that method was reset, and a legend naming each method and its resets.
 *
 * Drawn with VTK's charts in an offscreen window like plotErrorsPerFrame(). Methods may cover different numbers of
 * frames; the frame axis spans the longest.
 * \param[in] methods which position measure is the caller's choice (the paper's is the sensor position error,
 * PoseError::camera_position_m); the axis says "position error (mm)", so say which in `title`
 * \throws std::invalid_argument naming the file if there is no method, a method has no frames or no finite value, a
 * reset frame is out of its method's range, or the size is not in [200, 8192] pixels
 * \throws std::runtime_error naming the file if it cannot be written */
void plotPositionErrorsByMethod(const std::string& png_path, const std::vector<MethodErrorSeries>& methods,
                                const std::string& title, const PlotSize& size = {});

/** \brief How plotHistogram() bins the differences it draws. */
enum class HistogramBinning {
  /** From the data: a symmetric range +-R around 0, R the larger magnitude of the 0.5th and 99.5th percentiles of the
   * in-range differences, but no farther than Tukey's far fences (the quartiles -/+ 3 interquartile ranges) when a
   * tail of a few per cent stretches the percentiles, rounded up to 1, 1.5, 2, 2.5, 3, 4, 5, 6 or 8 times a power of
   * ten, in 50 bins, so that sub-millimetre results get sub-millimetre bins; the legend counts what lies beyond. */
  from_data,
  paper ///< Korkalo & Kahn's view: 2 mm bins over +-50 mm (within the histogram's own range)
};

/** \brief The bins plotHistogram() draws, regrouped from a DifferenceHistogram's bins (whole source bins only, so the
 * counts are exact): counts per view bin, and the in-range pixels the view leaves out on either side. */
struct HistogramView
{
  double range_m = 0.0;                ///< the view covers [-range_m, range_m], metres
  double bin_width_m = 0.0;            ///< metres
  std::vector<double> centres_m;       ///< bin centres, metres
  std::vector<double> counts;          ///< pixels per bin
  double below_range = 0.0;            ///< pixels of the histogram's bins below -range_m (drawn in no bin)
  double above_range = 0.0;            ///< pixels of the histogram's bins above +range_m (drawn in no bin)
  std::size_t pixels = 0;              ///< DifferenceHistogram::pixels
  std::size_t coarse_outliers = 0;     ///< DifferenceHistogram::coarse_outliers: |d| beyond its range_m
  double coarse_outlier_ratio = 0.0;   ///< DifferenceHistogram::coarse_outlier_ratio, the value summaries print
  double coarse_outlier_range_m = 0.0; ///< DifferenceHistogram::range_m, where a coarse outlier begins
};

/** \brief The view of `histogram` that plotHistogram() draws with `binning`. Counts, below_range, above_range and
 * coarse_outliers add up to `pixels`. A histogram with no in-range pixel gets the paper's view.
 * \throws std::invalid_argument if the histogram has no bins */
HistogramView makeHistogramView(const DifferenceHistogram& histogram,
                                HistogramBinning binning = HistogramBinning::from_data);

/** \brief The legend plotHistogram() writes for `view`: pixel count and coarse-outlier percentage, printed "%.3f %%"
 * as pcl_cad_track's summary prints it, and the in-range pixels outside the view. */
std::string histogramLegend(const HistogramView& view);

/** \brief Korkalo & Kahn's Figures 6-7 as a PNG: the histogram of a DifferenceHistogram as bars of pixel counts over
 * the range makeHistogramView() chooses for `binning`, with histogramLegend() as the legend.
 *
 * A histogram whose bins are all empty (no pixels, or only coarse outliers) is a legitimate result of a lost track,
 * so it is drawn as an empty chart whose legend says so, not refused.
 * \throws std::invalid_argument naming the file if the histogram has no bins
 * \throws std::runtime_error naming the file if it cannot be written */
void plotHistogram(const std::string& png_path, const DifferenceHistogram& histogram, const std::string& title,
                   HistogramBinning binning, const PlotSize& size = {});

/** \brief Korkalo & Kahn's Figures 6-7 as a PNG: the normalized histogram (largest bin = 1) of a DifferenceHistogram
 * as bars over [-range, range] mm, the coarse-outlier ratio and pixel count in the legend.
 *
 * A histogram whose bins are all empty (no pixels, or only coarse outliers) is a legitimate result of a lost track,
 * so it is drawn as an empty chart whose legend says so, not refused.
 * \throws std::invalid_argument naming the file if the histogram has no bins or its normalized bins are missing
 * \throws std::runtime_error naming the file if it cannot be written */
void plotHistogram(const std::string& png_path, const DifferenceHistogram& histogram, const std::string& title,
                   const PlotSize& size = {});

/** \brief Generic curves against the frame number (e.g. per-step timings), one line per series, value i at x = i;
 * NaN values leave gaps. Series may differ in length. A series of fewer than 2 values is drawn as markers (VTK cannot
 * draw a line through one point).
 * \param[in] x_label, y_label axis titles; give the unit, e.g. "time (ms)"
 * \throws std::invalid_argument naming the file if there is no series, names and series differ in count, a series is
 * empty, or no value is finite (an empty plot would only hide a bug upstream)
 * \throws std::runtime_error naming the file if it cannot be written */
void plotSeries(const std::string& png_path, const std::vector<std::vector<double>>& series,
                const std::vector<std::string>& names, const std::string& x_label, const std::string& y_label,
                const std::string& title, const PlotSize& size = {});

/** \brief Curves against shared x values (e.g. depth in metres, distance in pixels), one line per series, value i at
 * x[i]; a series may be shorter than x; NaN values leave gaps.
 * \throws std::invalid_argument naming the file as plotSeries() does, and when x is empty, not finite and increasing,
 * or shorter than a series
 * \throws std::runtime_error naming the file if it cannot be written */
void plotCurves(const std::string& png_path, const std::vector<double>& x,
                const std::vector<std::vector<double>>& series, const std::vector<std::string>& names,
                const std::string& x_label, const std::string& y_label, const std::string& title,
                const PlotSize& size = {});

} // namespace cad_tracking
} // namespace pcl
