#pragma once

#include <pcl/cad_tracking/depth/depth_frame.h>

#include <cstddef>
#include <string>
#include <vector>

namespace pcl {
namespace cad_tracking {

/** \brief How a depth sensor's frames differ from the CAD model rendered at the tracked pose, inside the model's
 * silhouette: the statistics by which a simulated sensor is compared with a real one (pcl_cad_simulation_realism).
 *
 * Each frame pairs the rendered model (ideal depth, NaN off the model) with the raw frame. The residual of a pixel is
 * raw - rendered, in metres, where both have depth; residuals beyond `coarse_limit_m` (the first paper's coarse
 * outliers, 50 mm) are counted apart and kept out of the spreads. A pixel's distance to the silhouette is the
 * Chebyshev distance, in pixels, to the nearest pixel that is off the model or across a depth step of more than 5 %
 * (a self-occlusion edge): distance 1 is the model's outermost ring. */
class SensorRealismStatistics
{
public:
  /** \param[in] depth_bin_edges_m increasing edges of the rendered-depth bins, metres (at least two)
   *  \param[in] max_silhouette_distance_px distances 1..max are profiled; deeper pixels count as max + 1
   *  \param[in] coarse_limit_m residuals beyond this are coarse outliers, metres */
  SensorRealismStatistics(std::vector<double> depth_bin_edges_m, int max_silhouette_distance_px = 8,
                          double coarse_limit_m = 0.05);

  /** \brief Adds one frame. \throws std::invalid_argument when the two frames differ in size */
  void accumulate(const DepthFrame& rendered_model, const DepthFrame& raw);

  /** \brief Summary of one group of pixels (a depth bin or a silhouette distance). */
  struct Group
  {
    std::size_t pixels = 0;          ///< model pixels in the group
    std::size_t invalid = 0;         ///< of which the raw frame has no depth
    std::size_t coarse = 0;          ///< of which the residual exceeds the coarse limit
    double invalid_ratio = 0.0;      ///< invalid / pixels
    double median_m = 0.0;           ///< median signed residual of the non-coarse pairs
    double robust_sigma_m = 0.0;     ///< 1.4826 x median absolute deviation of the non-coarse pairs
    double p90_abs_m = 0.0;          ///< 90th percentile of |residual| of the non-coarse pairs
  };

  std::size_t frames() const
  {
    return frames_;
  }
  const std::vector<double>& depthBinEdges() const
  {
    return edges_m_;
  }
  /** \brief One Group per depth bin. */
  std::vector<Group> byDepth() const;
  /** \brief One Group per silhouette distance 1..max+1 (index 0 is distance 1; the last holds deeper pixels). */
  std::vector<Group> bySilhouetteDistance() const;
  /** \brief All model pixels. */
  Group overall() const;
  /** \brief Per accumulated frame: its invalid ratio and robust sigma over all model pixels. */
  const std::vector<double>& perFrameInvalidRatio() const
  {
    return per_frame_invalid_;
  }
  const std::vector<double>& perFrameRobustSigmaM() const
  {
    return per_frame_sigma_;
  }
  /** \brief Normalized histogram (sum 1) of non-coarse residuals over `bins` bins across +-coarse limit. */
  std::vector<double> residualHistogram(int bins) const;

private:
  struct Pixels
  {
    std::size_t pixels = 0, invalid = 0, coarse = 0;
    std::vector<float> residuals_m;
  };
  static Group summarize(const Pixels& pixels);

  std::vector<double> edges_m_;
  int max_distance_px_;
  double coarse_limit_m_;
  std::size_t frames_ = 0;
  std::vector<Pixels> by_depth_;
  std::vector<Pixels> by_distance_;
  Pixels all_;
  std::vector<double> per_frame_invalid_, per_frame_sigma_;
};

} // namespace cad_tracking
} // namespace pcl
