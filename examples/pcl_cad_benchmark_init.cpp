// pcl_cad_benchmark_init: automatic initialization from no prior (GlobalPoseSearch). Per sequence, every -every'th
// frame with a reference pose (ground truth; castel: ViSP's initial pose for frame 0) is a start: success (verified and
// within 5 mm / 2 deg after refinement), poses a depth camera cannot tell from it (a symmetric model), false poses
// (verified but farther off), not found, and the time per start. Prints a table.
#include "benchmark_support.h"
#include "command_line.h"

#include <pcl/cad_tracking/common/progress_bar.h>
#include <pcl/cad_tracking/evaluation/pose_errors.h>
#include <pcl/cad_tracking/initialization/global_pose_search.h>
#include <pcl/cad_tracking/io/depth_sequence.h>
#include <pcl/cad_tracking/model/cad_model_io.h>
#include <pcl/cad_tracking/renderer/depth_renderer.h>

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

/** What the command line asks for: the sequences, the frame step, and GlobalPoseSearchOptions (for measuring other
 * settings than the defaults; the ranges are GlobalPoseSearch's own). */
struct InitBenchmarkOptions
{
  std::string list = "castle-simu,castel";
  int every = 5;
  GlobalPoseSearchOptions search;
};

/** Reads and checks every option, then CommandLine::finish(); throws UsageError for what the command line gets
 * wrong. */
InitBenchmarkOptions
parseOptions(examples::CommandLine& command_line)
{
  using examples::Quantity;
  InitBenchmarkOptions options;
  command_line.text("-sequences", options.list, "comma-separated sequences");
  command_line.value("-every", options.every, Quantity{"the frame step", "5"}.atLeast(1));
  GlobalPoseSearchOptions& search_options = options.search;
  const Quantity fraction = Quantity{"a fraction", "0.5"}.atLeast(0).atMost(1);
  const Quantity count = Quantity{"a count", "10"}.atLeast(1);
  command_line.value("-max_time", search_options.max_time_ms, Quantity{"milliseconds", "1000"}.above(0));
  command_line.value("-min_depth_agreement", search_options.min_depth_agreement, fraction);
  command_line.value("-max_occluded", search_options.max_occluded_ratio, fraction);
  command_line.value("-min_silhouette_agreement", search_options.min_silhouette_agreement, fraction);
  std::string method = globalPoseSearchMethodName(search_options.method);
  command_line.choice("-method", method, {"view_templates", "fpfh_ransac"});
  if (method == "fpfh_ransac")
    search_options.method = GlobalPoseSearchMethod::fpfh_ransac;
  const std::vector<std::string> fpfh_options = {"-voxel_fraction",    "-feature_radius", "-views",
                                                 "-ransac_iterations", "-randomness",     "-similarity",
                                                 "-inlier_fraction",   "-attempts"};
  command_line.value("-voxel_fraction", search_options.voxel_fraction_of_diameter,
                     Quantity{"a fraction of the model's diameter", "0.04"}.above(0).atMost(0.5));
  command_line.value("-feature_radius", search_options.feature_radius_voxels,
                     Quantity{"voxels", "5"}.atLeast(1).atMost(50));
  command_line.value("-views", search_options.num_model_views, count.atMost(1000));
  command_line.value("-ransac_iterations", search_options.ransac_iterations, count.atMost(1e7));
  command_line.value("-randomness", search_options.correspondence_randomness, count.atMost(100));
  command_line.value("-similarity", search_options.similarity_threshold, fraction.below(1));
  command_line.value("-inlier_fraction", search_options.inlier_fraction, fraction.above(0));
  command_line.value("-attempts", search_options.max_attempts, count.atMost(1000));
  const std::vector<std::string> template_options = {
      "-directions",     "-rolls",          "-template_points", "-prescore_points",   "-seed_spacing",    "-max_seeds",
      "-icp_hypotheses", "-icp_iterations", "-candidates",      "-ranked_candidates", "-accept_agreement"};
  command_line.value("-directions", search_options.template_directions, count.atMost(2000));
  command_line.value("-rolls", search_options.template_rolls, count.atMost(360));
  command_line.value("-template_points", search_options.template_points, count.atLeast(12).atMost(4096));
  command_line.value("-prescore_points", search_options.template_prescore_points, count.atMost(4096));
  command_line.value("-seed_spacing", search_options.template_seed_spacing,
                     Quantity{"a fraction of the model's projected diameter", "0.1"}.above(0).atMost(10));
  command_line.value("-max_seeds", search_options.template_max_seeds, count.atMost(1e5));
  command_line.value("-icp_hypotheses", search_options.template_icp_hypotheses, count.atMost(1e7));
  command_line.value("-icp_iterations", search_options.template_icp_iterations,
                     Quantity{"ICP iterations", "12"}.atLeast(0).atMost(1000));
  command_line.value("-candidates", search_options.template_candidates, count.atMost(1000));
  command_line.value("-ranked_candidates", search_options.template_ranked_candidates, count.atMost(10000));
  command_line.value("-accept_agreement", search_options.template_accept_depth_agreement, fraction);
  command_line.finish();
  const bool templates = search_options.method == GlobalPoseSearchMethod::view_templates;
  for (const std::string& option : templates ? fpfh_options : template_options)
    if (command_line.given(option))
      command_line.fail(option + " applies to -method " + (templates ? "fpfh_ransac" : "view_templates") +
                        " only, and the method is " + method);
  if (search_options.template_prescore_points > search_options.template_points)
    command_line.fail("-prescore_points " + std::to_string(search_options.template_prescore_points) +
                      " exceeds the template points (" + std::to_string(search_options.template_points) +
                      ", -template_points)");
  if (search_options.template_ranked_candidates < search_options.template_candidates)
    command_line.fail("-ranked_candidates " + std::to_string(search_options.template_ranked_candidates) +
                      " is fewer than the candidates (" + std::to_string(search_options.template_candidates) +
                      ", -candidates)");
  return options;
}

} // namespace

int
main(int argc, char** argv)
{
  examples::CommandLine command_line(argc, argv, "pcl_cad_benchmark_init");
  if (command_line.helpRequested()) {
    pcl::console::print_info("Automatic initialization from no prior, against the ground truth.\n"
                             "Usage: %s [-sequences castle-simu,castel,out/simulated/NAME,...] [-every N (default 5)]\n"
                             "  GlobalPoseSearchOptions, both methods: [-max_time MS] [-min_depth_agreement F]\n"
                             "  [-max_occluded F] [-min_silhouette_agreement F]\n"
                             "  [-method view_templates|fpfh_ransac (default view_templates)]\n"
                             "  view_templates only: [-directions N] [-rolls N] [-template_points N]\n"
                             "  [-prescore_points N] [-seed_spacing F] [-max_seeds N] [-icp_hypotheses N]\n"
                             "  [-icp_iterations N] [-ranked_candidates N] [-candidates N] [-accept_agreement F]\n"
                             "  fpfh_ransac only: [-voxel_fraction F] [-feature_radius VOXELS] [-views N]\n"
                             "  [-ransac_iterations N] [-randomness K] [-similarity S] [-inlier_fraction F]\n"
                             "  [-attempts N]\n"
                             "Fractions are in [0, 1], counts at least 1. Unknown options, stray arguments, values\n"
                             "that are not numbers and options of the other method are refused (exit status 2).\n",
                             argv[0]);
    return 0;
  }
  try {
    const InitBenchmarkOptions options = parseOptions(command_line);
    const GlobalPoseSearchOptions& search_options = options.search;
    const int every = options.every;
    const std::string& list = options.list;
    const std::vector<std::string> specs = benchmark::splitCommaList(list);
    std::printf("pcl_cad_benchmark_init: GlobalPoseSearch, method %s, then the tracker's ICP and verification; "
                "software renderer; success = verified and within 5 mm / 2 deg\n\n",
                globalPoseSearchMethodName(search_options.method));
    std::printf("| sequence | starts | object covers >= 5 %% | success | success where >= 5 %% | symmetric "
                "equivalent | verified 5-20 mm / 2-5 deg off | verified farther off | not found | median ms | max ms | "
                "least depth / silhouette agreement, most occluded of a success "
                "|\n|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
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
                                     result.depth_agreement, result.silhouette_agreement, 100.0 * disagreement,
                                     equivalent ? " (a symmetric equivalent)" : "");
        }
        progress.update(static_cast<int>(k) + 1);
      }
      progress.finish();
      std::sort(times_ms.begin(), times_ms.end());
      const int n = static_cast<int>(starts.size());
      std::printf("| %s | %d | %d | %d (%.0f %%) | %d of %d | %d | %d | %d | %d | %.0f | %.0f | %.2f / %.2f, %.3f |\n",
                  spec.c_str(), n, large, successes, n > 0 ? 100.0 * successes / n : 0.0, large_successes, large,
                  equivalents, near, wrong, not_found, times_ms.empty() ? 0.0 : times_ms[times_ms.size() / 2],
                  times_ms.empty() ? 0.0 : times_ms.back(), successes > 0 ? min_success_agreement : 0.0,
                  successes > 0 ? min_success_silhouette : 0.0, max_success_occluded);
      std::fflush(stdout);
    }
    return 0;
  } catch (const examples::UsageError& error) {
    return command_line.reportUsageError(error);
  } catch (const std::exception& error) {
    pcl::console::print_error("%s\n", error.what());
    return 2;
  }
}
