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
 * NaN values leave gaps. Series may differ in length.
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
