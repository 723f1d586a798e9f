#pragma once

#include <pcl/cad_tracking/depth/depth_frame.h>
#include <pcl/cad_tracking/model/triangle_mesh.h>

#include <Eigen/Geometry>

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
    std::size_t pixels = 0;      ///< model pixels in the group
    std::size_t invalid = 0;     ///< of which the raw frame has no depth
    std::size_t coarse = 0;      ///< of which the residual exceeds the coarse limit
    double invalid_ratio = 0.0;  ///< invalid / pixels
    double median_m = 0.0;       ///< median signed residual of the non-coarse pairs
    double robust_sigma_m = 0.0; ///< 1.4826 x median absolute deviation of the non-coarse pairs
    double p90_abs_m = 0.0;      ///< 90th percentile of |residual| of the non-coarse pairs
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

class DepthSequence;
struct DepthSensorModel;

/** \brief Real frames and their simulation side by side, each split into the frames a sensor model's parameters
 * were chosen on (even indices) and the frames held out to judge it (odd indices). */
struct SensorRealismComparison
{
  std::vector<SensorRealismStatistics> real;      ///< [0] even frames, [1] odd frames
  std::vector<SensorRealismStatistics> simulated; ///< the same frames simulated
  int frames = 0;
  int tracked_frames = 0;
};

/** \brief Tracks `sequence` against `model` (CadModelTracker with its defaults, software renderer, from the
 * sequence's initial pose), then simulates every frame with `sensor` (the model plus `unmodelled` rendered at the
 * tracked pose, the sequence's pinhole intrinsics, the sensor's distortion) and accumulates both against the model
 * rendered at the tracked pose.
 * \param[in] depth_bin_edges_m as SensorRealismStatistics takes them
 * \throws whatever the sequence, the tracker or the simulator throws for bad input */
SensorRealismComparison compareSimulationWithSequence(const DepthSequence& sequence, const TriangleMesh& model,
                                                      const TriangleMesh& unmodelled, const DepthSensorModel& sensor,
                                                      const std::vector<double>& depth_bin_edges_m);

} // namespace cad_tracking
} // namespace pcl
