#pragma once

#include <pcl/memory.h>
#include <pcl/cad_tracking/camera/camera_intrinsics.h>
#include <pcl/cad_tracking/depth/vertex_normal_map.h>
#include <pcl/cad_tracking/registration/projective_icp_result.h>

#include <pcl/pcl_macros.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <Eigen/Core>

#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

namespace pcl {
namespace cad_tracking {

class DepthPyramid;

/** \brief ProjectiveIcp with its default components, fused into one pass over the source per iteration: the same
 * result without building a transformed cloud, a correspondence vector and two rejector outputs every iteration.
 *
 * Per iteration, every source point is moved by the current estimate (point and normal, in float, with the same
 * operation order as pcl::transformPointCloudWithNormals), projected with the level's intrinsics and rounded to the
 * nearest target pixel (CorrespondenceEstimationProjective), kept when its squared distance is below the square of
 * getMaxCorrespondenceDistanceM() (CorrespondenceRejectorDistance) and its normal is within getMaxNormalAngleDeg() of
 * the target's (CorrespondenceRejectorNormalAngle), and added straight into the 6x6 point-to-plane normal equations
 * (TransformationEstimationPointToPlaneCholesky: rows [s x n, n], residual n . (d - s), accumulated in double). The
 * system is then checked for conditioning and solved by LDLT, and the increment composed onto the estimate, exactly
 * as ProjectiveIcp does; the report (ProjectiveIcpResult) and its failure reasons are the same. Only the order in
 * which the per-pair terms are summed differs (per chunk of source points, then chunks in order), so the systems agree
 * to rounding and the results do not depend on the number of threads.
 *
 * Beyond ProjectiveIcp's modular path, and off by default so that both agree: association windows at chosen levels
 * (setSearchRadiusPerLevel), Tukey's weighting at the finer levels only (setTukeyMaxLevel), a cap on the source points
 * per level (setMaxSourcePoints) and the subspace solve of unconstrained directions (setHoldUnconstrainedDirections).
 *
 * Each level first compacts its valid source points (in order; most pixels of a frame are usually background without
 * depth). Each iteration is then two steps per chunk of 512 of them: the association and the gates write the
 * inliers' moved points, target normals and residuals into compact arrays (the projection is a separate, vectorized
 * loop); then the 21 + 6 sums are accumulated from those arrays in double, four pairs at a time (vector lanes; AVX2
 * where the CPU has it, chosen at run time). Tukey's biweight needs the median |r| before any weight is known: the
 * first step runs for all chunks, the median is selected from the compact residuals by a radix histogram (exact,
 * linear time), and the second step then reads the compact arrays only.
 * With OpenMP (compiled with -fopenmp, i.e. _OPENMP defined) chunks run in parallel; without it the same code runs
 * serially. Sums are combined per chunk and then in chunk order, so results do not depend on the number of threads.
 *
 * Input, either way:
 * - setInputSourcePyramid(const DepthPyramid&) / setInputTargetPyramid(const DepthPyramid&) read the pyramids'
 *   VertexNormalMap planes in place: nothing is copied, and the pyramids must stay alive and unchanged until align()
 *   returns (the tracker's case);
 * - the cloud setters copy pcl::PointNormal clouds into owned planes (ProjectiveIcp's case).
 * Every buffer is kept and reused while the sizes repeat, so steady-state tracking allocates nothing. The target is
 * seen by its own camera: camera_from_target is the identity (the target cloud in the target camera's frame), which is
 * how the tracker uses ProjectiveIcp. Not thread-safe; use one object per stream. */
class PCL_EXPORTS FusedProjectiveIcp
{
public:
  using Ptr = pcl::shared_ptr<FusedProjectiveIcp>;
  using ConstPtr = pcl::shared_ptr<const FusedProjectiveIcp>;

  using Cloud = pcl::PointCloud<pcl::PointNormal>;

  /** \brief ProjectiveIcp's defaults: 50 mm and 20 degree gates, iterations {10, 5, 4}, least squares. */
  FusedProjectiveIcp();

  /** \brief The source pyramid (level 0 = full resolution), the raw frame's points and normals in its camera frame,
   * metres; copied. */
  void setInputSourcePyramid(const std::vector<Cloud::ConstPtr>& levels);

  /** \brief The target pyramid (level 0 = full resolution), organized, in the target camera's frame, metres; copied.
   */
  void setInputTargetPyramid(const std::vector<Cloud::ConstPtr>& levels);

  /** \brief The raw frame's pyramid as the source, read in place (VertexNormalMap planes, level 0 = full
   * resolution): not copied, so it must outlive the next align() unchanged. */
  void setInputSourcePyramid(const DepthPyramid& pyramid);

  /** \brief The rendered frame's pyramid as the target, read in place; see setInputSourcePyramid(const DepthPyramid&).
   */
  void setInputTargetPyramid(const DepthPyramid& pyramid);

  /** \brief Full-resolution intrinsics of the camera that sees the target; level l uses scaledToLevel(l).
   * \throws std::invalid_argument when the intrinsics are invalid (CameraIntrinsics::validate()) */
  void setTargetIntrinsics(const CameraIntrinsics& intrinsics);

  /** \brief Iterations per pyramid level, coarsest level first (default {10, 5, 4}); its size must equal the number
   * of levels. Zero skips a level. \throws std::invalid_argument for a negative count */
  void setIterationsPerLevel(const std::vector<int>& iterations_coarse_to_fine);

  const std::vector<int>& getIterationsPerLevel() const
  {
    return iterations_per_level_;
  }

  /** \brief Iterations when both pyramids have a single level (default 10), as ProjectiveIcp takes them from
   * pcl::Registration::setMaximumIterations() in that case. */
  void setMaximumIterations(int iterations)
  {
    max_iterations_ = iterations;
  }

  /** \brief Distance gate, metres (default 0.05): pairs whose squared distance is not below its square (in float, as
   * CorrespondenceRejectorDistance stores it) are rejected. */
  void setMaxCorrespondenceDistanceM(double max_distance_m)
  {
    max_distance_m_ = max_distance_m;
  }

  double getMaxCorrespondenceDistanceM() const
  {
    return max_distance_m_;
  }

  /** \brief Normal gate, degrees in [0, 180] (default 20): pairs whose normals differ more are rejected, as are NaN
   * and zero normals. \throws std::invalid_argument outside [0, 180] */
  void setMaxNormalAngleDeg(double max_angle_deg);

  double getMaxNormalAngleDeg() const
  {
    return max_angle_deg_;
  }

  /** \brief Convergence: a level stops when the increment is below `translation_m` metres and `rotation_deg`
   * degrees (defaults 1e-6 m and 1e-5 degrees). */
  void setIncrementEpsilons(double translation_m, double rotation_deg)
  {
    epsilon_translation_m_ = translation_m;
    epsilon_rotation_deg_ = rotation_deg;
  }

  /** \brief PCL's relative-MSE criterion (ProjectiveIcp maps setEuclideanFitnessEpsilon() here): a level also stops
   * when the inliers' mean squared point-to-plane residual changes by less than this fraction between two
   * iterations. <= 0 (the default): off. */
  void setRelativeMseEpsilon(double relative_epsilon)
  {
    relative_mse_epsilon_ = relative_epsilon;
  }

  /** \brief Minimum inliers per iteration (default 30); fewer makes the result invalid. */
  void setMinInliers(std::size_t min_inliers)
  {
    min_inliers_ = min_inliers;
  }

  /** \brief Smallest reciprocal condition number of the normalized system (dimensionless, default 1e-6), as
   * TransformationEstimationPointToPlaneCholesky::setMinimumReciprocalConditionNumber().
   * \throws std::invalid_argument outside [0, 1] */
  void setMinimumReciprocalConditionNumber(double min_reciprocal_condition);

  /** \brief The same threshold for an align() whose levels never switched an association window on
   * (setSearchRadiusPerLevel()), the estimate then near the solution throughout; negative (the default):
   * setMinimumReciprocalConditionNumber()'s everywhere. Far off, a weakly constrained direction must move (the
   * windows correct it, and the rest of that align() keeps the low threshold); near the solution its step is mostly
   * sensor noise, better held.
   * \throws std::invalid_argument above 1 */
  void setNearMinimumReciprocalConditionNumber(double min_reciprocal_condition);

  /** \brief Solve in the constrained subspace instead of failing on unconstrained directions, as
   * TransformationEstimationPointToPlaneCholesky::setHoldUnconstrainedDirections() (off by default). */
  void setHoldUnconstrainedDirections(bool hold)
  {
    hold_unconstrained_directions_ = hold;
  }

  /** \brief Tukey's biweight on the point-to-plane residuals (off by default), as
   * TransformationEstimationPointToPlaneCholesky::setTukeyWeighting(): scale = max(1.4826 median |r|, min_scale_m)
   * metres, weight (1 - u^2)^2 for u = r / (4.685 scale) inside the bound, 0 outside. Costs a second pass. */
  void setTukeyWeighting(bool enabled, double min_scale_m = 1e-4)
  {
    tukey_weighting_ = enabled;
    tukey_min_scale_m_ = min_scale_m;
  }

  /** \brief At most this many source points per level (0, the default: all): a level with more valid points uses
   * every k-th of them, k = ceil(valid / max), which spreads them evenly over the image. A full-resolution frame of
   * an object that fills the view has 250000 points, and four iterations over all of them cost 20 ms on two cores;
   * the pose they determine hardly changes with a quarter of them. The level report's source_stride says k. */
  void setMaxSourcePoints(std::size_t max_points)
  {
    max_source_points_ = max_points;
  }

  /** \brief Largest window half-size setSearchRadiusPerLevel() takes, pixels. */
  static constexpr int kMaxSearchRadiusPx = 16;

  /** \brief Association window per pyramid level, coarsest first (default: none, the paper's projective association).
   * With radius r > 0 at a level, a source point is paired not with the target pixel it projects to but with the
   * nearest target point (Euclidean, after the move) within r pixels (Chebyshev) of that pixel whose normal passes the
   * angle gate; the projected pixel when none does. Far from the solution a point projects onto another surface of the
   * model, its pair is gated away, and the directions only such surfaces constrain are lost (docs/ACCURACY.md, the
   * 34 mm case); the window finds the surface it belongs to. The search grows through windows of radius 1, 2, 4, ...
   * r and stops once the best candidate is nearer than the next window could offer; a projected pixel that already
   * is a compatible surface within two pixel footprints is kept without a search. A level probes first: its first
   * iteration associates plainly, and only when that step moves the image by 3 px or more, or fails, is it dropped
   * and redone with the window; the window is dropped again once a step moves the image by under half a pixel.
   * A list shorter than the pyramid leaves the remaining (finer) levels at 0.
   * \throws std::invalid_argument for a radius outside [0, kMaxSearchRadiusPx] */
  void setSearchRadiusPerLevel(const std::vector<int>& radius_px_coarse_to_fine);

  /** \brief Tukey's weighting (setTukeyWeighting) applies at the levels 0 .. max_level only; coarser levels solve
   * plain least squares (default: every level). Far from the solution the median residual is dominated by pairs that
   * are still wrong, and the biweight then discards the few right ones that would pull the estimate in. */
  void setTukeyMaxLevel(int max_level)
  {
    tukey_max_level_ = max_level;
  }

  /** \brief Runs the coarse-to-fine ICP from `guess` (maps source points into the target frame).
   * \return getResult().valid; on failure getFinalTransformation() is the guess */
  bool align(const Eigen::Matrix4f& guess = Eigen::Matrix4f::Identity());

  /** \brief target_from_source after the last align(). */
  const Eigen::Matrix4f& getFinalTransformation() const
  {
    return final_transformation_;
  }

  bool hasConverged() const
  {
    return result_.valid;
  }

  /** \brief Report of the last align(), as ProjectiveIcp::getResult(). */
  const ProjectiveIcpResult& getResult() const
  {
    return result_;
  }

private:
  /** One pyramid level as the passes read it: planes of a VertexNormalMap, owned here or by a DepthPyramid. */
  struct Level
  {
    bool present = false; ///< false for a null cloud
    bool organized = false;
    int width = 0;
    int height = 0;
    std::size_t size = 0;  ///< points
    std::size_t valid = 0; ///< points with finite x, y, z
    const float *x = nullptr, *y = nullptr, *z = nullptr;
    const float *nx = nullptr, *ny = nullptr, *nz = nullptr;
  };

  /** The per-row sums of one pass: the upper triangle of A (column-major order), b, and the statistics. */
  struct Sums
  {
    double a[21];
    double b[6];
    double sum_squared_residual_m2;        ///< n . (d - s) squared, as the transformation estimation sums it
    double sum_squared_report_residual_m2; ///< component-wise residual, as ProjectiveIcp's report sums it
    double sum_source_m[3];
    double sum_squared_source_norm_m2;
    std::size_t correspondences; ///< pairs before the distance and normal gates
    std::size_t inliers;
    void clear();
    void add(const Sums& other);
  };

  /** The inliers of one iteration, compact per chunk of source points: chunk c's pairs are
   * [c * chunk, c * chunk + count[c]). */
  struct Pairs
  {
    std::vector<float> sx, sy, sz;    ///< source point moved by the estimate, metres
    std::vector<float> nx, ny, nz;    ///< target normal
    std::vector<double> residual_m;   ///< n . (d - s), metres
    std::vector<std::size_t> count;   ///< pairs per chunk
    std::size_t chunk = 0;            ///< source points per chunk
    void resize(std::size_t points, std::size_t chunks);
  };

  static void viewOf(const VertexNormalMap& map, bool organized, Level& level);
  static void copyLevel(const Cloud::ConstPtr& cloud, VertexNormalMap& storage, Level& level);
  static void copyLevels(const std::vector<Cloud::ConstPtr>& clouds, std::vector<VertexNormalMap>& storage,
                         std::vector<Level>& levels);
  static void viewLevels(const DepthPyramid& pyramid, std::vector<Level>& levels);
  /** Reserves the per-pair buffers for a level of `points` source points. */
  void reserveForPoints(std::size_t points);
  /** The finite points of `level` and their normals, in order, as one row. */
  void compactValidPoints(const Level& level, VertexNormalMap& compact);
  bool alignLevel(int level, int iterations, Eigen::Matrix4f& estimate);
  /** Association and gates for every row; the compact pairs and the statistics, and the system too when
   * `accumulate_least_squares` (then weight 1, in the same sweep over the rows). */
  void associate(const Level& source, const Level& target, const CameraIntrinsics& intrinsics,
                 const Eigen::Matrix4f& estimate, bool accumulate_least_squares);
  /** The system from the compact pairs with Tukey weights for `tukey_bound_m`; the statistics stay. */
  void accumulateTukey(double tukey_bound_m);
  /** The median |residual| of the compact pairs (exact). */
  double medianAbsResidualM();

  std::vector<Level> source_levels_;
  std::vector<Level> target_levels_;
  CameraIntrinsics target_intrinsics_;
  bool has_intrinsics_ = false;
  std::vector<int> iterations_per_level_ = {10, 5, 4};
  int max_iterations_ = 10;
  double max_distance_m_ = 0.05;
  double max_angle_deg_ = 20.0;
  double min_cosine_ = 0.0; ///< cos(max_angle_deg_), set by setMaxNormalAngleDeg()
  double epsilon_translation_m_ = 1e-6;
  double epsilon_rotation_deg_ = 1e-5;
  double relative_mse_epsilon_ = 0.0;
  std::size_t min_inliers_ = 30;
  double min_reciprocal_condition_ = 1e-6;
  bool hold_unconstrained_directions_ = false;
  std::vector<int> search_radius_per_level_;
  double near_min_reciprocal_condition_ = -1.0; ///< negative: min_reciprocal_condition_
  bool window_used_ = false; ///< some level of this align() switched its window on (the estimate was far off)
  int search_radius_px_ = 0; ///< the level being aligned
  std::size_t max_source_points_ = 0;
  std::size_t last_source_stride_ = 1;
  int tukey_max_level_ = std::numeric_limits<int>::max();
  bool tukey_weighting_ = false;
  double tukey_min_scale_m_ = 1e-4;

  // Reused between iterations and calls.
  std::vector<VertexNormalMap> source_storage_; ///< the cloud setters' copies
  std::vector<VertexNormalMap> target_storage_;
  VertexNormalMap compact_source_storage_; ///< the valid source points of the level being aligned
  std::vector<std::size_t> block_offsets_;  ///< compactValidPoints(): where each block's points go
  std::vector<Sums> row_sums_; ///< one per chunk of source points (a row when organized)
  Pairs pairs_;
  std::vector<std::int32_t> target_index_; ///< per source point, the target pixel it projects to or -1
  std::vector<std::uint32_t> median_histogram_; ///< radix bins of the median selection
  std::vector<double> median_candidates_m_;
  Sums total_;

  Eigen::Matrix4f final_transformation_ = Eigen::Matrix4f::Identity();
  ProjectiveIcpResult result_;
};

} // namespace cad_tracking
} // namespace pcl
