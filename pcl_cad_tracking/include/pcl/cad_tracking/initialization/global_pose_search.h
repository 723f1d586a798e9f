#pragma once

#include <pcl/memory.h>
#include <pcl/cad_tracking/camera/camera_intrinsics.h>
#include <pcl/cad_tracking/depth/depth_frame.h>
#include <pcl/cad_tracking/model/triangle_mesh.h>
#include <pcl/cad_tracking/tracker/depth_tracker.h>
#include <pcl/cad_tracking/tracker/relocalization_policy.h>

#include <Eigen/Geometry>

#include <memory>
#include <optional>
#include <string>

namespace pcl {
namespace cad_tracking {

/** \brief How GlobalPoseSearch makes its hypotheses. */
enum class GlobalPoseSearchMethod
{
  /** Views of the model rendered offline (directions x rolls about the line of sight) placed on seed pixels of the
   * frame, ranked by how well their sparse points agree with the raw depth, the best refined by a sparse projective
   * point-to-plane ICP and ranked again: many hypotheses, each cheap, none depending on local descriptors. */
  view_templates,
  /** FPFH descriptors of the frame and of the offline views, pcl::SampleConsensusPrerejective between them: one
   * hypothesis per attempt. Fails on models made of planes (the castle, the cube): their descriptors look alike. */
  fpfh_ransac,
};

/** \brief "view_templates" or "fpfh_ransac". */
const char* globalPoseSearchMethodName(GlobalPoseSearchMethod method);

/** \brief Settings of GlobalPoseSearch. Lengths scale with the model: the voxel is a fraction of its diameter. */
struct GlobalPoseSearchOptions
{
  GlobalPoseSearchMethod method = GlobalPoseSearchMethod::view_templates;
  /** view_templates: directions of the offline views (a Fibonacci sphere) and rolls about each line of sight, so
   * directions x rolls camera rotations; the sparse ICP has to close at most half the spacing (about 14 deg between
   * 100 directions, 15 deg of roll with 12). */
  int template_directions = 100;
  int template_rolls = 12;
  /** view_templates: points of each view (model frame, spread over the visible surface) that score and align a
   * hypothesis; the first template_prescore_points of them score it before the sparse ICP. */
  int template_points = 128;
  int template_prescore_points = 32;
  /** view_templates: a view whose normals spread less than this (the middle eigenvalue of their scatter matrix: 0
   * for one plane, 0.5 for two faces at right angles) shows one plane and makes no hypotheses: it would fit every
   * plane of the background and cannot be verified (three degrees of freedom unconstrained). */
  double template_min_normal_spread = 0.03;
  /** view_templates: the frame's pixels (at pyramid level 2) a view's centroid is put on: a grid whose spacing is
   * template_seed_spacing of the model's projected diameter at the frame's median depth, at most template_max_seeds
   * (the spacing grows until they fit). */
  double template_seed_spacing = 0.1;
  int template_max_seeds = 400;
  /** view_templates: template_icp_hypotheses / seeds rotations of best score on every seed (not the best hypotheses
   * overall, which the planes of a background fill) refined by the sparse ICP (template_icp_iterations each); the
   * template_ranked_candidates best distinct ones ranked again by the model's whole render at level 2 against the
   * frame; the template_candidates best of those refined and verified by the tracker as below. */
  int template_icp_hypotheses = 4000;
  int template_icp_iterations = 12;
  int template_ranked_candidates = 48;
  int template_candidates = 8;
  /** view_templates: a verified candidate whose depth agreement reaches this ends the search; below it, every
   * candidate is verified and the best agreement wins. */
  double template_accept_depth_agreement = 0.9;
  /** Voxel of the clouds the descriptors are computed on, as a fraction of the model's bounding-box diagonal (a
   * 0.3 m object: 12 mm). Finer costs time (descriptors, matching) and brings in more of the sensor's noise. */
  double voxel_fraction_of_diameter = 0.04;
  /** FPFH support radius, in voxels. */
  double feature_radius_voxels = 5.0;
  /** Views of the model rendered offline on a sphere (Fibonacci directions, the camera looking at the model's centre)
   * whose back-projected points, in the model frame, make the model's descriptor cloud: only surfaces a camera can
   * see, sampled as a camera samples them. */
  int num_model_views = 42;
  /** pcl::SampleConsensusPrerejective per attempt: iterations, samples per hypothesis, the k most similar features
   * a sample draws from, the polygon-edge similarity that prerejects, the inlier distance (voxels) and the fraction of
   * the model's descriptor points that must be inliers. A camera sees about half of the model, hence 0.15. */
  int ransac_iterations = 50000;
  int ransac_samples = 3;
  int correspondence_randomness = 4;
  float similarity_threshold = 0.85f;
  double inlier_distance_voxels = 1.5;
  float inlier_fraction = 0.15f;
  /** Attempts (a new random seed each) until one hypothesis passes the verification; the search gives up after this
   * many or after max_time_ms, whichever comes first. */
  int max_attempts = 20;
  double max_time_ms = 1000.0;
  /** Tracking steps of the projective ICP that refine a hypothesis (each renders the model at the current estimate);
   * the last must be reported tracked and hold no sliding direction (one the depth does not constrain), which is the
   * verification: coverage of the model's visible surface
   * (TrackerOptions::min_model_inlier_ratio), the free-space test, enough inliers at every level. */
  int refinement_steps = 3;
  /** A verified pose must also move by less than this in its last refinement step (converged, not sliding). */
  double max_last_step_m = 0.002;
  /** And its depth must agree with the raw frame: of the pixels where the model rendered at the pose has depth, at
   * least min_depth_agreement must have raw depth within depth_agreement_tolerance_m of it: the tracker's own gates
   * (50 mm, 20 deg) pass a symmetric model turned onto itself, whose agreement stays well below a right pose's on real
   * frames (the measurements: docs/ACCURACY.md, "Automatic initialization"). */
  double depth_agreement_tolerance_m = 0.01;
  double min_depth_agreement = 0.75;
  /** And at most this fraction of those pixels may have raw depth more than depth_agreement_tolerance_m in front of
   * the render: a model sunk into a larger surface (the castel castle's front into a wall) agrees on its flat part
   * and hides the rest inside it. Initialization needs the object mostly unoccluded. 0.07 lies between what right
   * poses give and what models sunk into a wall give (docs/ACCURACY.md, "Automatic initialization"). */
  double max_occluded_ratio = 0.07;
  /** And the frame must show its silhouette: of the render's edge pixels with evidence, at least
   * min_silhouette_agreement must have raw depth silhouette_offset_px beyond them that is missing or more than
   * silhouette_tolerance_m behind the edge (see GlobalPoseSearchResult::silhouette_agreement). 0.1 because a model
   * pressed into a larger surface shows almost no silhouette, while a right pose shows one even where the scene
   * continues the object's edge (docs/ACCURACY.md, "Automatic initialization"). */
  int silhouette_offset_px = 3;
  double silhouette_tolerance_m = 0.02;
  double min_silhouette_agreement = 0.1;
  /** Seed of the first attempt (attempt k uses seed + k): the same frame gives the same pose. */
  unsigned int seed = 1;
};

/** \brief The outcome of one search. */
struct GlobalPoseSearchResult
{
  bool found = false;                                             ///< a hypothesis passed the verification
  Eigen::Isometry3d camera_from_model = Eigen::Isometry3d::Identity(); ///< the verified pose, when found
  int attempts = 0; ///< fpfh_ransac: RANSAC attempts run; view_templates: candidates refined by the tracker
  long long hypotheses_scored = 0; ///< view_templates: view x roll x seed hypotheses scored
  int seeds = 0;                   ///< view_templates: seed pixels of the frame
  double model_inlier_ratio = 0.0;        ///< verification: coverage of the model's visible surface (best attempt)
  double free_space_violation_ratio = 0.0; ///< verification: raw points behind the model (best attempt)
  double depth_agreement = 0.0; ///< verification: the depth agreement of the last refined hypothesis
  /** verification: of the rendered pixels, the fraction the frame's surface lies in front of (last refined) */
  double occluded_ratio = 0.0;
  /** verification: of the render's silhouette pixels with evidence, the fraction the frame shows as a silhouette
   * (background behind or no depth beyond it), rather than a surface that goes on (last refined hypothesis) */
  double silhouette_agreement = 0.0;
  double time_ms = 0.0;                    ///< the whole search, descriptors of the frame included
  int frame_descriptor_points = 0;         ///< points of the frame's descriptor cloud
  /** Why nothing was found (the last attempt's reason), or empty. */
  std::string failure_reason;
};

/** \brief Finds camera_from_model in one raw depth frame with no prior (the first paper's "future work": automatic
 * initialization). Hypotheses come from views of the model rendered offline with the project's renderer, placed on
 * the frame and aligned by a sparse projective ICP (GlobalPoseSearchMethod::view_templates, the default), or from PCL's
 * FPFH descriptors and pcl::SampleConsensusPrerejective (fpfh_ransac). The tracker's own projective ICP then refines
 * each candidate, accepted only when the refined pose passes a verification that uses no ground truth: the tracker's
 * gates (coverage of the rendered surface, free-space violations), a converged last step and the depth agreement
 * between the render at the pose and the frame.
 *
 * The model's views (and descriptors) are computed once, in the constructor (about 0.1-0.5 s). Not thread-safe. */
class GlobalPoseSearch
{
public:
  using Ptr = pcl::shared_ptr<GlobalPoseSearch>;
  using ConstPtr = pcl::shared_ptr<const GlobalPoseSearch>;

  /** \throws std::invalid_argument for an empty model, invalid intrinsics or options out of range */
  GlobalPoseSearch(const TriangleMesh& model, const CameraIntrinsics& intrinsics,
                   const TrackerOptions& tracker_options = TrackerOptions(),
                   const GlobalPoseSearchOptions& options = GlobalPoseSearchOptions());
  ~GlobalPoseSearch();
  GlobalPoseSearch(const GlobalPoseSearch&) = delete;
  GlobalPoseSearch& operator=(const GlobalPoseSearch&) = delete;

  /** \brief Searches one raw frame (metres, NaN = missing, the intrinsics' size). Never throws for the frame's
   * content: an empty frame or a model out of view is a result with found == false and the reason. */
  GlobalPoseSearchResult search(const DepthFrame& raw_depth);

  /** \brief search() reduced to its pose, when found: what a RelocalizationPolicy returns. */
  std::optional<Eigen::Isometry3d> findPose(const DepthFrame& raw_depth);

  /** \brief Points of the model's descriptor cloud (the offline views, voxelized). */
  int modelDescriptorPoints() const;

  /** \brief The voxel the descriptors use, metres. */
  double voxelSizeM() const;

private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/** \brief GlobalPoseSearch as TrackingLoop's relocalization: findPose() on every frame the tracker is lost on and on
 * those the triggers name. The search is not owned and must outlive the policy. */
class GlobalPoseSearchRelocalization : public RelocalizationPolicy
{
public:
  /** \throws std::invalid_argument for a negative triggers.after_uncertain_frames */
  explicit GlobalPoseSearchRelocalization(GlobalPoseSearch& search, const RelocalizationTriggers& triggers = {});

  RelocalizationTriggers triggers() const override
  {
    return triggers_;
  }

  std::optional<Eigen::Isometry3d> findPose(const DepthFrame& raw_depth) override
  {
    return search_.findPose(raw_depth);
  }

private:
  GlobalPoseSearch& search_;
  RelocalizationTriggers triggers_;
};

} // namespace cad_tracking
} // namespace pcl
