#pragma once

#include <pcl/memory.h>
#include <pcl/cad_tracking/camera/camera_intrinsics.h>
#include <pcl/cad_tracking/depth/vertex_normal_map.h>
#include <pcl/cad_tracking/registration/icp_settings.h>
#include <pcl/cad_tracking/registration/pixel_ownership.h>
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

  /** \brief IcpSettings' defaults (the paper's ICP). */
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

  /** \brief Every setting at once (IcpSettings documents each).
   * \throws std::invalid_argument when a field is out of range (IcpSettings::validate()); nothing is changed then */
  void setSettings(const IcpSettings& settings);

  /** \brief The settings the plain align(guess) runs with. */
  const IcpSettings& getSettings() const
  {
    return settings_;
  }

  // The setters below each write one field of getSettings() (see IcpSettings for what it does and its default) and
  // throw std::invalid_argument, changing nothing, when the value is out of that field's range.

  void setIterationsPerLevel(const std::vector<int>& iterations_coarse_to_fine);

  const std::vector<int>& getIterationsPerLevel() const
  {
    return settings_.iterations_per_level;
  }

  /** \brief IcpSettings::max_iterations: the iterations when both pyramids have a single level. */
  void setMaximumIterations(int iterations);

  void setMaxCorrespondenceDistanceM(double max_distance_m);

  double getMaxCorrespondenceDistanceM() const
  {
    return settings_.max_distance_m;
  }

  void setMaxNormalAngleDeg(double max_angle_deg);

  double getMaxNormalAngleDeg() const
  {
    return settings_.max_angle_deg;
  }

  /** \brief IcpSettings::epsilon_translation_m and epsilon_rotation_deg. */
  void setIncrementEpsilons(double translation_m, double rotation_deg);

  void setRelativeMseEpsilon(double relative_epsilon);

  void setMinInliers(std::size_t min_inliers);

  /** \brief IcpSettings::min_reciprocal_condition, as
   * TransformationEstimationPointToPlaneCholesky::setMinimumReciprocalConditionNumber(). */
  void setMinimumReciprocalConditionNumber(double min_reciprocal_condition);

  /** \brief IcpSettings::near_min_reciprocal_condition. */
  void setNearMinimumReciprocalConditionNumber(double min_reciprocal_condition);

  void setHoldUnconstrainedDirections(bool hold);

  /** \brief IcpSettings::tukey_weighting and tukey_min_scale_m, as
   * TransformationEstimationPointToPlaneCholesky::setTukeyWeighting(). Costs a second pass over the pairs. */
  void setTukeyWeighting(bool enabled, double min_scale_m = 1e-4);

  /** \brief IcpSettings::max_source_points. A full-resolution frame of an object that fills the view has 250000
   * points; the level report's source_stride says which every k-th point was used. */
  void setMaxSourcePoints(std::size_t max_points);

  /** \brief Largest window half-size setSearchRadiusPerLevel() takes, pixels. */
  static constexpr int kMaxSearchRadiusPx = IcpSettings::kMaxSearchRadiusPx;

  /** \brief Association window per pyramid level, coarsest first (IcpSettings::search_radius_px_per_level; default:
   * none, the paper's projective association).
   * With radius r > 0 at a level, a source point is paired not with the target pixel it projects to but with the
   * nearest target point (Euclidean, after the move) within r pixels (Chebyshev) of that pixel whose normal passes the
   * angle gate; the projected pixel when none does. Far from the solution a point projects onto another surface of the
   * model, its pair is gated away, and the directions only such surfaces constrain are lost (docs/ACCURACY.md, the
   * 34 mm case); the window finds the surface it belongs to. The search grows through windows of radius 1, 2, 4, ...
   * r and stops once the best candidate is nearer than the next window could offer; a projected pixel that already
   * is a compatible surface within two pixel footprints is kept without a search. A level probes first: its first
   * iteration associates plainly, and only when that step moves the image by 3 px or more, or fails, is it dropped
   * and redone with the window; the window is dropped again once a step moves the image by under half a pixel.
   * A list shorter than the pyramid leaves the remaining (finer) levels at 0. */
  void setSearchRadiusPerLevel(const std::vector<int>& radius_px_coarse_to_fine);

  /** \brief IcpSettings::tukey_max_level. */
  void setTukeyMaxLevel(int max_level);

  /** \brief Aligns one object of a target rendered with several (PixelOwnership says which pixels it owns and what
   * that does to the pairs) in the next align()s, until clearOwnership(). The level report's valid_target then counts
   * the object's pixels only, so its inlier ratio is of the object's visible surface. A level whose source and target
   * differ in size, or that has no ids, fails with a reason.
   * \throws std::invalid_argument for object_id kUnowned */
  void setOwnership(const PixelOwnership& ownership);
  /** \brief Back to the whole target (one object). */
  void clearOwnership();

  /** \brief Runs the coarse-to-fine ICP from `guess` (maps source points into the target frame) with getSettings()
   * and the intrinsics of setTargetIntrinsics().
   * \return getResult().valid; on failure getFinalTransformation() is the guess */
  bool align(const Eigen::Matrix4f& guess = Eigen::Matrix4f::Identity());

  /** \brief The same run with the caller's settings and target intrinsics, read in place during the call (nothing is
   * copied: ProjectiveIcp's entry to this back end). `settings` must be valid (IcpSettings::validate()) and
   * `target_intrinsics` too (CameraIntrinsics::validate()); both must outlive the call unchanged. */
  bool align(const IcpSettings& settings, const CameraIntrinsics& target_intrinsics,
             const Eigen::Matrix4f& guess = Eigen::Matrix4f::Identity());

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
  /** The finite points of `level` and their normals, in order, as one row; with `ids` (and `owner_depth_m`, the
   * target's depth of each pixel), only the points PixelOwnership gives `ownership_.object_id`. */
  void compactValidPoints(const Level& level, VertexNormalMap& compact, const std::uint16_t* ids = nullptr,
                          const float* owner_depth_m = nullptr);
  /** `target` with the normals of every pixel not `object_id`'s NaN (so that no gate passes there, windows included)
   * and its valid count the object's, into `owned` (its normal plane in owned_target_nz_). */
  void restrictTargetToObject(const Level& target, const std::uint16_t* ids, std::uint16_t object_id, Level& owned);
  /** Clears the report (keeping its capacity) and sets the final transformation to the guess. */
  void resetResult(const Eigen::Matrix4f& guess);
  /** One level of the run in progress (detail::alignCoarseToFine() calls it). */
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
  IcpSettings settings_; ///< what align(guess) runs with
  PixelOwnership ownership_;            ///< inactive: the whole target
  std::vector<float> owned_target_nz_; ///< restrictTargetToObject()'s normal plane, reused

  // The run in progress (align(settings, intrinsics, guess)): what it reads, and what it derives once per run.
  const IcpSettings* run_settings_ = &settings_;
  const CameraIntrinsics* run_intrinsics_ = &target_intrinsics_;
  double min_cosine_ = 1.0;  ///< cos(max_angle_deg), the expression CorrespondenceRejectorNormalAngle uses
  bool window_used_ = false; ///< some level of this align() switched its window on (the estimate was far off)
  int search_radius_px_ = 0; ///< the level being aligned
  std::size_t last_source_stride_ = 1;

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
