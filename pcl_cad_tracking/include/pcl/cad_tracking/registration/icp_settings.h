#pragma once

// Every setting of the coarse-to-fine projective ICP, stored once: ProjectiveIcp's setters write one IcpSettings, and
// both of its back ends (FusedProjectiveIcp and the modular PCL components) read that object during a run.

#include <pcl/pcl_macros.h>

#include <cstddef>
#include <limits>
#include <vector>

namespace pcl {
namespace cad_tracking {

/** \brief The settings of ProjectiveIcp and FusedProjectiveIcp, with the paper's defaults (Korkalo & Kahn 2016,
 * Section 3.4, after KinectFusion). Each field is documented here only; the setters of both classes write these
 * fields and validate() checks every range.
 *
 * The robustness settings (search windows, Tukey's weighting, a cap on source points, holding unconstrained
 * directions) are off by default, so that a default run is the paper's ICP; TrackerOptions::icp turns them on for
 * the tracker (IcpSettings::forTracking()). */
struct PCL_EXPORTS IcpSettings
{
  /** ICP iterations per pyramid level, coarsest level first; its size must equal the number of pyramid levels, and
   * zero skips a level. {10, 5, 4}: the paper's, after KinectFusion. */
  std::vector<int> iterations_per_level = {10, 5, 4};
  /** Iterations of a single-level run (one source and one target cloud, no pyramids): the one rule is that pyramids
   * run iterations_per_level and single clouds run max_iterations. pcl::Registration's setMaximumIterations() writes
   * it in ProjectiveIcp, so that a pipeline that sets PCL's maximum gets it; 10 is PCL's default. A one-entry
   * iterations_per_level must equal it (validate() refuses the mismatch; ProjectiveIcp::setIterationsPerLevel({n})
   * sets both). */
  int max_iterations = 10;
  /** Distance gate, metres: pairs whose points are this far apart or farther are rejected. 0.05: the paper's 50 mm. */
  double max_distance_m = 0.05;
  /** Normal gate, degrees in [0, 180]: pairs whose normals differ by more are rejected, anti-parallel, NaN and zero
   * normals included. 20: the paper's. */
  double max_angle_deg = 20.0;
  /** A level stops early when an increment's translation is below this, metres. 1e-6 m is far below the sensor's
   * noise, so the iteration counts rather than the epsilon bound a tracked frame's cost. */
  double epsilon_translation_m = 1e-6;
  /** ... and its rotation below this, degrees (1e-5 deg: the rotation that moves a point 1 m away by 0.17 um). */
  double epsilon_rotation_deg = 1e-5;
  /** PCL's relative-MSE criterion (setEuclideanFitnessEpsilon()): a level also stops when the inliers' mean squared
   * point-to-plane residual changes by less than this fraction between two iterations. <= 0: off, as in the paper. */
  double relative_mse_epsilon = 0.0;
  /** Fewer inliers in an iteration fail the run: a 6-DOF point-to-plane system needs several pairs per direction, and
   * fewer than 30 means the model is out of view. */
  std::size_t min_inliers = 30;
  /** Smallest reciprocal condition number of the dimensionless 6x6 system (PointToPlaneConstraints), in [0, 1]: a
   * direction below it counts as unconstrained. 1e-6 flags exact degeneracy only (rendered normals are exact; a
   * two-face cube's edge direction has about 1e-10) and leaves weakly constrained directions free to move. */
  double min_reciprocal_condition = 1e-6;
  /** The same threshold for a run whose levels never switched an association window on (the estimate near the
   * solution throughout); negative: min_reciprocal_condition everywhere. At most 1. */
  double near_min_reciprocal_condition = -1.0;
  /** Unconstrained directions are held at zero increment and the others solved (the subspace solve of Zhang, Kaess
   * and Singh 2016) instead of failing the run as degenerate; off: the paper's ICP, which fails it. */
  bool hold_unconstrained_directions = false;
  /** Tukey's biweight on the point-to-plane residuals (scale = max(1.4826 median |r|, tukey_min_scale_m), weight
   * (1 - u^2)^2 for u = r / (4.685 scale) inside the bound): robust to parts of the scene the model lacks. Off: the
   * paper's least squares. */
  bool tukey_weighting = false;
  /** Floor of Tukey's residual scale, metres, >= 0: below it exact data would down-weight the millimetre residuals of
   * the first iterations. */
  double tukey_min_scale_m = 1e-4;
  /** Tukey's weighting only at pyramid levels 0 .. tukey_max_level (0 = full resolution only): far from the solution
   * the median residual is that of pairs still wrong, and the biweight would discard the few right ones. Default:
   * every level. */
  int tukey_max_level = std::numeric_limits<int>::max();
  /** Association window half-size per level, coarsest first, pixels in [0, kMaxSearchRadiusPx] (see
   * FusedProjectiveIcp::setSearchRadiusPerLevel()); missing entries are 0. Empty: the paper's projective
   * association everywhere. Needs the fused back end; the modular one refuses a non-zero window. */
  std::vector<int> search_radius_px_per_level;
  /** At most this many source points per level (every k-th valid point beyond it, k = ceil(valid / max)); 0 = all,
   * the paper's. The fused back end only; the modular one uses every point. */
  std::size_t max_source_points = 0;

  /** \brief Largest association window half-size, pixels. */
  static constexpr int kMaxSearchRadiusPx = 16;

  /** \brief The tracker's settings (TrackerOptions::icp starts from them): the paper's gates and iterations, with
   * - tukey_weighting on, tukey_max_level 1: CAD models rarely hold everything the camera sees, and least squares lets
   *   the unmodelled part pull the pose (Castle-simu's `.cao` lacks a fifth of the scene); level 2 stays least
   *   squares because far off the median residual is that of the pairs still wrong;
   * - search_radius_px_per_level {10, 2, 0}: plain projective association loses starts a few centimetres off, whose
   *   points project onto other surfaces; a level switches its window on only when its first plain step moves the
   *   image by 3 px or more, or fails, so tracking at a steady pace runs the paper's association;
   * - max_source_points 65536: bounds the update of an object that fills the view (every point of Castle-simu, a
   *   quarter of a VGA frame);
   * - near_min_reciprocal_condition 3e-4 and hold_unconstrained_directions: near the solution a direction the view
   *   barely constrains would be estimated from the sensor's noise, so it is held (and reported) instead; a frame
   *   that needed a window keeps 1e-6, or far starts would be reported tracked while off.
   * The measurements behind each value: docs/ACCURACY.md, "The tracker's ICP defaults and the measurements behind
   * them". */
  static IcpSettings forTracking();

  /** \brief Checks every field's range; `who` prefixes the message.
   * \throws std::invalid_argument naming the first field out of range and its value */
  void validate(const char* who = "pcl::cad_tracking::IcpSettings") const;
};

} // namespace cad_tracking
} // namespace pcl
