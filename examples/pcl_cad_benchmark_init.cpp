// pcl_cad_benchmark_init: automatic initialization from no prior (GlobalPoseSearch). Per sequence, every -every'th
// frame with a reference pose (ground truth; castel: ViSP's initial pose for frame 0) is a start: success (verified and
// within 5 mm / 2 deg after refinement), poses a depth camera cannot tell from it (a symmetric model), false poses
// (verified but farther off), not found, and the time per start. Prints a table.
#include "benchmark_support.h"

#include <pcl/cad_tracking/common/progress_bar.h>
#include <pcl/cad_tracking/evaluation/pose_errors.h>
#include <pcl/cad_tracking/initialization/global_pose_search.h>
#include <pcl/cad_tracking/io/depth_sequence.h>
#include <pcl/cad_tracking/model/cad_model_io.h>
#include <pcl/cad_tracking/renderer/depth_renderer.h>

#include <pcl/console/parse.h>
#include <pcl/console/print.h>

#include <boost/filesystem.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

using namespace pcl::cad_tracking;

namespace {

struct Start
{
  int frame = 0;
  Eigen::Isometry3d truth = Eigen::Isometry3d::Identity();
};

/** Fraction of the image the model covers at `camera_from_model`. */
double
imageCoverage(DepthRenderer& renderer, const Eigen::Isometry3d& camera_from_model)
{
  const DepthFrame depth = renderer.render(camera_from_model);
  std::size_t covered = 0;
  for (const float z : depth.depth_m)
    covered += std::isfinite(z) ? 1 : 0;
  return static_cast<double>(covered) / static_cast<double>(depth.depth_m.size());
}

/** Pixels where the model's renders at `a` and at `b` disagree (one has depth and the other not, or they differ by
 * more than 5 mm), as a fraction of the pixels where either has depth: near 0 for poses a depth camera cannot tell
 * apart (a symmetric model turned about its axis of symmetry). */
double
renderDisagreement(DepthRenderer& renderer, const Eigen::Isometry3d& a, const Eigen::Isometry3d& b)
{
  const DepthFrame depth_a = renderer.render(a);
  const DepthFrame depth_b = renderer.render(b);
  std::size_t either = 0, disagree = 0;
  for (std::size_t i = 0; i < depth_a.depth_m.size(); ++i) {
    const bool valid_a = std::isfinite(depth_a.depth_m[i]), valid_b = std::isfinite(depth_b.depth_m[i]);
    if (!valid_a && !valid_b)
      continue;
    ++either;
    disagree += (valid_a != valid_b || std::abs(depth_a.depth_m[i] - depth_b.depth_m[i]) > 0.005f) ? 1 : 0;
  }
  return either > 0 ? static_cast<double>(disagree) / static_cast<double>(either) : 1.0;
}

} // namespace

int
main(int argc, char** argv)
{
  if (pcl::console::find_switch(argc, argv, "-h")) {
    pcl::console::print_info("Automatic initialization from no prior, against the ground truth.\n"
                             "Usage: %s [-sequences castle-simu,castel,out/simulated/NAME,...] [-every N (default 5)]\n"
                             "  GlobalPoseSearchOptions: [-voxel_fraction F] [-feature_radius VOXELS] [-views N]\n"
                             "  [-ransac_iterations N] [-randomness K] [-similarity S] [-inlier_fraction F]\n"
                             "  [-attempts N] [-max_time MS] [-min_depth_agreement F] [-min_silhouette_agreement F]\n"
                             "  [-method view_templates|fpfh_ransac] [-directions N] [-rolls N] [-template_points N]\n"
                             "  [-prescore_points N] [-seed_spacing F] [-max_seeds N] [-icp_hypotheses N]\n"
                             "  [-icp_iterations N] [-ranked_candidates N] [-candidates N] [-accept_agreement F]\n",
                             argv[0]);
    return 0;
  }
  try {
    std::string list = "castle-simu,castel";
    int every = 5;
    pcl::console::parse_argument(argc, argv, "-sequences", list);
    pcl::console::parse_argument(argc, argv, "-every", every);
    if (every < 1)
      throw std::invalid_argument("-every must be positive");
    // GlobalPoseSearchOptions from the command line, for measuring other settings than the defaults.
    GlobalPoseSearchOptions search_options;
    pcl::console::parse_argument(argc, argv, "-voxel_fraction", search_options.voxel_fraction_of_diameter);
    pcl::console::parse_argument(argc, argv, "-feature_radius", search_options.feature_radius_voxels);
    pcl::console::parse_argument(argc, argv, "-views", search_options.num_model_views);
    pcl::console::parse_argument(argc, argv, "-ransac_iterations", search_options.ransac_iterations);
    pcl::console::parse_argument(argc, argv, "-randomness", search_options.correspondence_randomness);
    pcl::console::parse_argument(argc, argv, "-similarity", search_options.similarity_threshold);
    pcl::console::parse_argument(argc, argv, "-inlier_fraction", search_options.inlier_fraction);
    pcl::console::parse_argument(argc, argv, "-attempts", search_options.max_attempts);
    pcl::console::parse_argument(argc, argv, "-max_time", search_options.max_time_ms);
    pcl::console::parse_argument(argc, argv, "-min_depth_agreement", search_options.min_depth_agreement);
    pcl::console::parse_argument(argc, argv, "-max_occluded", search_options.max_occluded_ratio);
    pcl::console::parse_argument(argc, argv, "-min_silhouette_agreement", search_options.min_silhouette_agreement);
    std::string method = globalPoseSearchMethodName(search_options.method);
    pcl::console::parse_argument(argc, argv, "-method", method);
    if (method == "fpfh_ransac")
      search_options.method = GlobalPoseSearchMethod::fpfh_ransac;
    else if (method != "view_templates")
      throw std::invalid_argument("-method must be view_templates or fpfh_ransac, not '" + method + "'");
    pcl::console::parse_argument(argc, argv, "-directions", search_options.template_directions);
    pcl::console::parse_argument(argc, argv, "-rolls", search_options.template_rolls);
    pcl::console::parse_argument(argc, argv, "-template_points", search_options.template_points);
    pcl::console::parse_argument(argc, argv, "-prescore_points", search_options.template_prescore_points);
    pcl::console::parse_argument(argc, argv, "-seed_spacing", search_options.template_seed_spacing);
    pcl::console::parse_argument(argc, argv, "-max_seeds", search_options.template_max_seeds);
    pcl::console::parse_argument(argc, argv, "-icp_hypotheses", search_options.template_icp_hypotheses);
    pcl::console::parse_argument(argc, argv, "-icp_iterations", search_options.template_icp_iterations);
    pcl::console::parse_argument(argc, argv, "-candidates", search_options.template_candidates);
    pcl::console::parse_argument(argc, argv, "-ranked_candidates", search_options.template_ranked_candidates);
    pcl::console::parse_argument(argc, argv, "-accept_agreement", search_options.template_accept_depth_agreement);
    const std::vector<std::string> specs = benchmark::splitCommaList(list);
    std::printf("pcl_cad_benchmark_init: GlobalPoseSearch, method %s, then the tracker's ICP and verification; "
                "software renderer; success = verified and within 5 mm / 2 deg\n\n",
                globalPoseSearchMethodName(search_options.method));
    std::printf("| sequence | starts | object covers >= 5 %% | success | success where >= 5 %% | symmetric "
                "equivalent | verified 5-20 mm / 2-5 deg off | verified farther off | not found | median ms | max ms | "
                "least depth / silhouette agreement, most occluded of a success |\n|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
    for (const std::string& spec : specs) {
      const std::unique_ptr<DepthSequence> sequence = openDepthSequence(spec);
      const TriangleMesh model = loadCadModel(sequence->modelParts());
      TrackerOptions tracker_options;
      tracker_options.renderer_backend = DepthRendererBackend::SOFTWARE;
      GlobalPoseSearch search(model, sequence->intrinsics(), tracker_options, search_options);
      DepthRenderer renderer(DepthRendererBackend::SOFTWARE);
      renderer.setModel(model);
      renderer.setIntrinsics(sequence->intrinsics());
      // Starts with a reference pose: ground truth, or (castel) the dataset's initial pose for frame 0.
      std::vector<Start> starts;
      for (int i = 0; i < sequence->size(); i += every) {
        const SequenceFrame frame = sequence->frame(i);
        if (frame.ground_truth_camera_from_model)
          starts.push_back({i, *frame.ground_truth_camera_from_model});
        else if (i == 0 && sequence->initialCameraFromModel())
          starts.push_back({0, *sequence->initialCameraFromModel()});
      }
      double min_success_agreement = 1.0, min_success_silhouette = 1.0, max_success_occluded = 0.0;
      int successes = 0, equivalents = 0, wrong = 0, near = 0, not_found = 0, large = 0, large_successes = 0;
      std::vector<double> times_ms;
      ProgressBar progress(spec, static_cast<int>(starts.size()));
      for (std::size_t k = 0; k < starts.size(); ++k) {
        const Start& start = starts[k];
        const SequenceFrame frame = sequence->frame(start.frame);
        const GlobalPoseSearchResult result = search.search(frame.depth);
        times_ms.push_back(result.time_ms);
        const bool is_large = imageCoverage(renderer, start.truth) >= 0.05;
        large += is_large ? 1 : 0;
        if (!result.found) {
          ++not_found;
          pcl::console::print_warn("\n%s frame %d: not found after %d attempts (%.0f ms): %s\n", spec.c_str(),
                                   start.frame, result.attempts, result.time_ms, result.failure_reason.c_str());
        } else {
          const PoseError error = computePoseError(start.truth, result.camera_from_model);
          const bool close = error.translation_m < 0.005 && error.rotation_deg < 2.0;
          successes += close ? 1 : 0;
          if (close) {
            min_success_agreement = std::min(min_success_agreement, result.depth_agreement);
            min_success_silhouette = std::min(min_success_silhouette, result.silhouette_agreement);
            max_success_occluded = std::max(max_success_occluded, result.occluded_ratio);
          }
          large_successes += close && is_large ? 1 : 0;
          const double disagreement = close ? 0.0 : renderDisagreement(renderer, start.truth, result.camera_from_model);
          const bool equivalent = !close && disagreement < 0.02;
          equivalents += equivalent ? 1 : 0;
          // Off by more than the success tolerance but within 20 mm / 5 deg: inside the tracker's basin and its own
          // "lost" verdict, where tracking from it converges as from the truth (a noisy frame's tracker accuracy).
          const bool within_basin = !close && !equivalent && error.translation_m < 0.02 && error.rotation_deg < 5.0;
          near += within_basin ? 1 : 0;
          wrong += close || equivalent || within_basin ? 0 : 1;
          if (!close)
            pcl::console::print_warn("\n%s frame %d: verified %.1f mm / %.2f deg from the reference (depth "
                                     "agreement %.2f, silhouette %.2f); renders disagree on %.1f %% of the pixels%s\n",
                                     spec.c_str(), start.frame, error.translation_m * 1e3, error.rotation_deg,
                                     result.depth_agreement, result.silhouette_agreement,
                                     100.0 * disagreement, equivalent ? " (a symmetric equivalent)" : "");
        }
        progress.update(static_cast<int>(k) + 1);
      }
      progress.finish();
      std::sort(times_ms.begin(), times_ms.end());
      const int n = static_cast<int>(starts.size());
      std::printf("| %s | %d | %d | %d (%.0f %%) | %d of %d | %d | %d | %d | %d | %.0f | %.0f | %.2f / %.2f, %.3f |\n",
                  spec.c_str(), n, large, successes, n > 0 ? 100.0 * successes / n : 0.0, large_successes, large,
                  equivalents, near, wrong, not_found,
                  times_ms.empty() ? 0.0 : times_ms[times_ms.size() / 2], times_ms.empty() ? 0.0 : times_ms.back(),
                  successes > 0 ? min_success_agreement : 0.0, successes > 0 ? min_success_silhouette : 0.0,
                  max_success_occluded);
      std::fflush(stdout);
    }
    return 0;
  } catch (const std::exception& error) {
    pcl::console::print_error("%s\n", error.what());
    return 2;
  }
}
