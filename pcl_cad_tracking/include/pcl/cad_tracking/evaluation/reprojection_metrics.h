#pragma once

#include <pcl/cad_tracking/depth/depth_frame.h>
#include <pcl/cad_tracking/common/rgb_image.h>

#include <cstddef>
#include <vector>

namespace pcl {
namespace cad_tracking {

/** \brief Histogram of per-pixel depth differences d, the form in which Korkalo & Kahn report their 3D reprojection
 * errors (Section 4.2.2: Figures 6-7, Tables 4-5).
 *
 * Differences with |d| <= range_m fall into bins of bin_width_m over [-range_m, range_m]: bin i covers
 * [-range_m + i bin_width_m, -range_m + (i + 1) bin_width_m), the last bin also holds d = +range_m. Differences
 * with |d| > range_m are the paper's coarse outliers: they are left out of the bins (the paper drops them "to
 * emphasize the distribution") and counted in coarse_outliers instead.
 *
 * One histogram can cover one frame or, through accumulate(), a whole sequence, as the paper's figures and tables do.
 * The derived members (normalized, coarse_outlier_ratio, median_abs_m, mean_signed_m) are kept up to date by
 * metricA(), metricB() and accumulate(); they are plain members for easy reading, not to be edited. */
struct DifferenceHistogram
{
  double bin_width_m = 0.002;        ///< bin width, metres (the paper's 2 mm)
  double range_m = 0.05;             ///< bins cover [-range_m, range_m]; beyond is a coarse outlier (the paper's 50 mm)
  std::vector<double> counts;        ///< pixels per bin, 2 range_m / bin_width_m bins (50 by default)
  std::vector<double> normalized;    ///< counts scaled so that the largest bin is 1 (all 0 when every bin is empty)
  std::size_t pixels = 0;            ///< pixels the metric is defined on, in range or not
  std::size_t coarse_outliers = 0;   ///< pixels with |d| > range_m, including those counted as |d| = infinity
  double coarse_outlier_ratio = 0.0; ///< coarse_outliers / pixels (the paper's Tables 4-5); 0 when pixels == 0
  /** Median |d| over all `pixels`, coarse outliers included (so it is +infinity when more than half of the pixels are
   * silhouette mismatches), metres; 0 when pixels == 0. Read from magnitude_counts, hence exact to 0.5 % (relative);
   * |d| below 0.1 um reads as 0. */
  double median_abs_m = 0.0;
  double mean_signed_m = 0.0; ///< mean d over the in-range pixels, metres: the bias; 0 when there are none
  /** Pixels per bin of |d| on a logarithmic scale (0.5 % wide bins from 0.1 um to 10 m, one bin below, one above,
   * infinity included), so that the median of a whole sequence can be found without keeping every pixel. */
  std::vector<double> magnitude_counts;

  /** \brief An empty histogram with the paper's binning (2 mm bins over [-50, 50] mm). */
  DifferenceHistogram();

  /** \brief An empty histogram with other binning.
   * \throws std::invalid_argument unless both are positive and 2 range_m is a whole number of bins. */
  DifferenceHistogram(double bin_width_m, double range_m);

  /** \brief Number of bins, 2 range_m / bin_width_m. */
  std::size_t binCount() const
  {
    return counts.size();
  }

  /** \brief Centre of bin `index`, metres. */
  double binCentre(std::size_t index) const
  {
    return -range_m + (static_cast<double>(index) + 0.5) * bin_width_m;
  }

  /** \brief Pixels with |d| <= range_m, i.e. in the bins. */
  std::size_t inRangePixels() const
  {
    return pixels - coarse_outliers;
  }

  /** \brief Adds another histogram's pixels to this one (e.g. frame after frame of a sequence) and updates the derived
   * members; the sequence's ratio is then the pooled ratio over all its pixels, as the paper tabulates it.
   * \throws std::invalid_argument if the binning differs. */
  void accumulate(const DifferenceHistogram& other);
};

/** \brief Korkalo & Kahn's error metric A: d = (depth rendered at the ground-truth pose) - (depth rendered at the
 * estimated pose), over the pixels where either rendering has a surface.
 *
 * A pixel covered by only one of the renderings is a silhouette misalignment (the estimate sees the model where it is
 * not, or misses it where it is); the paper defines the metric on such pixels too and it is the clearest symptom of a
 * pose error, so it counts as |d| = infinity: a coarse outlier, in `pixels` and `coarse_outliers`, not in the bins.
 * Positive d: the estimated pose sees the surface farther away than the ground truth does.
 * Missing depth is NaN (or any non-finite or non-positive value, which no renderer produces).
 * \throws std::invalid_argument if the frame sizes differ or the binning is invalid. */
DifferenceHistogram metricA(const DepthFrame& rendered_at_ground_truth, const DepthFrame& rendered_at_estimate,
                            double bin_width_m = 0.002, double range_m = 0.05);

/** \brief Korkalo & Kahn's error metric B: d = (depth rendered at the estimated pose) - (raw depth from the sensor),
 * over the pixels where both are valid. Needs no ground truth: it measures how well the model overlays the measured
 * depth, as a 2D reprojection error does, including range-measurement errors.
 *
 * Pixels valid in only one frame are left out: the raw frame misses surfaces for reasons that are not pose errors
 * (reflective or dark materials, out of range, shadows) and holds the clutter around the model. Positive d: the model
 * is rendered behind the measured surface.
 * \throws std::invalid_argument if the frame sizes differ or the binning is invalid. */
DifferenceHistogram metricB(const DepthFrame& rendered_at_estimate, const DepthFrame& raw, double bin_width_m = 0.002,
                            double range_m = 0.05);

/** \brief Colour image of the signed difference a - b, as in the bottom row of Korkalo & Kahn's Figure 1 and their
 * Figure 4: a diverging ramp from blue (a - b <= -range_m) through white (0) to red (a - b >= +range_m), clamped
 * beyond the range; grey where exactly one frame has depth (a silhouette mismatch, metric A's coarse outlier); black
 * where neither has.
 * \param[in] range_m difference mapped to full saturation, metres (e.g. 0.05 for the paper's 50 mm)
 * \throws std::invalid_argument if the sizes differ or range_m is not positive. */
RgbImage differenceImage(const DepthFrame& a, const DepthFrame& b, double range_m);

} // namespace cad_tracking
} // namespace pcl
