// pcl_cad_benchmark_simulated: the first paper's comparison (Korkalo & Kahn 2016, Tables 2-5 and Figure 5) re-created
// on the simulated benchmark sequences: the model-based tracker with the project's defaults, with the paper's least
// squares, as it was before the robustness issue, with each robustness measure switched off in turn, and the
// frame-to-frame baseline (the paper's KinectFusion role), each evaluated as pcl_cad_track evaluates (resets beyond
// 20 cm / 10 deg, metrics A and B). Prints a Markdown table and writes one Figure-5-style
// plot per sequence. Sequences missing under -data are simulated first (pcl_cad_simulate's layout).
#include "before_robustness.h"
#include "benchmark_support.h"
#include "command_line.h"

#include <pcl/cad_tracking/common/progress_bar.h>
#include <pcl/cad_tracking/evaluation/pose_errors.h>
#include <pcl/cad_tracking/evaluation/tracking_evaluation.h>
#include <pcl/cad_tracking/io/depth_sequence.h>
#include <pcl/cad_tracking/model/cad_model_io.h>
#include <pcl/cad_tracking/renderer/depth_renderer.h>
#include <pcl/cad_tracking/simulation/benchmark_sequences.h>
#include <pcl/cad_tracking/tracker/cad_model_tracker.h>
#include <pcl/cad_tracking/tracker/frame_to_frame_tracker.h>
#include <pcl/cad_tracking/visualization/plots.h>

#include <pcl/console/print.h>

#include <boost/filesystem.hpp>

#include <cmath>
#include <cstdio>
#include <functional>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

using namespace pcl::cad_tracking;
using pcl::cad_tracking::benchmark::percentile;

namespace {

struct Method
{
  std::string name;
  bool frame_to_frame = false;
  std::function<void(TrackerOptions&)> configure; ///< changes to the defaults
};

struct Row
{
  std::string sequence, method;
  int frames = 0, failures = 0, resets = 0;
  ErrorStatistics position_mm, rotation_deg;
  double metric_a_coarse = 0.0, metric_b_coarse = 0.0;
  double median_total_ms = 0.0;
  int held_frames = 0;                   ///< tracked frames with at least one held direction
  double constrained_error_mean_mm = NAN; ///< over the held frames: error in the constrained directions
  double held_error_mean_mm = NAN;        ///< over the held frames: error along the held ones
  int false_tracked = 0; ///< reported tracked while over 5 mm / 1 deg off in the directions the frame constrained
};

} // namespace

int
main(int argc, char** argv)
{
  examples::CommandLine command_line(argc, argv, "pcl_cad_benchmark_simulated");
  if (command_line.helpRequested()) {
    pcl::console::print_info(
        "Tracks the simulated benchmark with the model-based tracker (defaults and -least_squares) and the\n"
        "frame-to-frame baseline, and prints the first paper's Tables 2-5 in one table.\n"
        "Usage: %s [-data DIR (default out/simulated)] [-sequence NAMES|all] [-sensor NAMES|benchmark]\n"
        "          [-frame_scale S] [-threads N] [-out DIR (default out/benchmark_simulated)]\n"
        "  -frame_scale S  for the sequences DIR lacks, which are simulated first (more than 0, default 1); a\n"
        "                  sequence DIR holds with another frame count is refused\n"
        "  -threads N      OpenMP threads of the trackers, at least 1 (default: OpenMP's)\n"
        "Unknown options, stray arguments, unknown names and values that are not numbers are refused (exit 2).\n",
        argv[0]);
    return 0;
  }
  try {
    std::string data_dir = "out/simulated", out_dir = "out/benchmark_simulated", sequences_text = "all",
                sensors_text = "benchmark";
    double frame_scale = 1.0;
    int threads = 0;
    command_line.text("-data", data_dir, "the folder of simulated sequences");
    command_line.text("-out", out_dir, "an output folder");
    command_line.nameList("-sequence", sequences_text, benchmarkSequenceNames(), "all");
    command_line.nameList("-sensor", sensors_text, benchmark::sensorPresetNames(), "benchmark");
    const bool frame_scale_given = command_line.value(
        "-frame_scale", frame_scale, examples::Quantity{"a factor of the frame counts", "0.5"}.above(0));
    command_line.value("-threads", threads, examples::Quantity{"the number of threads", "2"}.atLeast(1));
    command_line.finish();
    boost::filesystem::create_directories(out_dir);
    const std::vector<SimulatedSequenceSpec> specs = makeBenchmarkSequences(sequences_text, sensors_text, frame_scale);
    // The defaults, the paper's least squares, each robustness measure of docs/ACCURACY.md switched off in turn, and
    // the frame-to-frame baseline (the paper's KinectFusion role).
    const std::vector<Method> methods = {
        {"model-based (defaults)", false, [](TrackerOptions&) {}},
        {"model-based (-least_squares)", false, [](TrackerOptions& o) { o.icp.tukey_weighting = false; }},
        {"model-based before the robustness issue", false, benchmark::disableRobustnessMeasures},
        {"defaults without raw-normal smoothing", false, [](TrackerOptions& o) { o.raw_normal_smoothing_px = 0; }},
        {"defaults without association windows", false,
         [](TrackerOptions& o) { o.icp.search_radius_px_per_level.assign(o.icp.iterations_per_level.size(), 0); }},
        {"defaults, degenerate frames dropped (no hold)", false,
         [](TrackerOptions& o) { o.icp.hold_unconstrained_directions = false; }},
        {"defaults without the free-space test", false,
         [](TrackerOptions& o) { o.max_free_space_violation_ratio = 1.0; }},
        {"frame-to-frame baseline (defaults)", true, [](TrackerOptions&) {}}};
    // -frame_scale shapes only the sequences simulated here; one already in -data with another length would be
    // tracked as it is, the option dropped. Checked for all before any is tracked.
    if (frame_scale_given)
      for (const SimulatedSequenceSpec& spec : specs) {
        const std::string folder = data_dir + "/" + spec.name;
        if (!boost::filesystem::exists(folder + "/depth.txt"))
          continue;
        const int frames_there = openDepthSequence(folder)->size();
        if (frames_there != spec.num_frames)
          command_line.fail("-frame_scale " + examples::detail::formatNumber(frame_scale) + " asks for " +
                            std::to_string(spec.num_frames) + " frames of " + spec.name + ", and " + folder +
                            " holds " + std::to_string(frames_there) +
                            "; remove the folder or give another -data to simulate it anew");
      }
    std::vector<Row> rows;
    for (const SimulatedSequenceSpec& spec : specs) {
      const std::string folder = data_dir + "/" + spec.name;
      if (!boost::filesystem::exists(folder + "/depth.txt")) {
        ProgressBar progress("simulating " + spec.name, spec.num_frames);
        writeSimulatedSequence(spec, folder, DepthRendererBackend::SOFTWARE,
                               [&progress](int done) { progress.update(done); });
        progress.finish();
      }
      const std::unique_ptr<DepthSequence> sequence = openDepthSequence(folder);
      const TriangleMesh model = loadCadModel(sequence->modelParts());
      std::vector<MethodErrorSeries> curves;
      for (const Method& method : methods) {
        TrackerOptions options;
        options.renderer_backend = DepthRendererBackend::SOFTWARE;
        options.num_threads = threads;
        method.configure(options);
        DepthRenderer renderer(DepthRendererBackend::SOFTWARE);
        renderer.setModel(model);
        renderer.setIntrinsics(sequence->intrinsics());
        std::unique_ptr<DepthTracker> tracker;
        if (method.frame_to_frame)
          tracker = std::make_unique<FrameToFrameTracker>(sequence->intrinsics(), options);
        else
          tracker = std::make_unique<CadModelTracker>(model, sequence->intrinsics(), options);
        ProgressBar progress(spec.name + ": " + method.name, sequence->size());
        TrackingEvaluationOptions evaluation_options;
        evaluation_options.on_frame = [&progress](const FrameEvaluation& frame) { progress.update(frame.frame + 1); };
        const TrackingEvaluation evaluation =
            evaluateTracking(*sequence, *tracker, renderer, *sequence->initialCameraFromModel(), evaluation_options);
        progress.finish();
        Row row;
        row.sequence = spec.name;
        row.method = method.name;
        row.frames = static_cast<int>(evaluation.frames.size());
        row.failures = static_cast<int>(evaluation.failed_frames.size());
        row.resets = static_cast<int>(evaluation.reset_frames.size());
        row.position_mm = summarize(evaluation.camera_position_error_mm);
        row.rotation_deg = summarize(evaluation.rotation_error_deg);
        row.metric_a_coarse = evaluation.metric_a.coarse_outlier_ratio;
        row.metric_b_coarse = evaluation.metric_b.coarse_outlier_ratio;
        std::vector<double> totals;
        for (const StageTimes& times : evaluation.tracked_frame_times)
          totals.push_back(times.total_ms);
        row.median_total_ms = percentile(totals, 0.5);
        row.held_frames = static_cast<int>(evaluation.held_frames_constrained_error_mm.size());
        if (row.held_frames > 0) {
          row.constrained_error_mean_mm = summarize(evaluation.held_frames_constrained_error_mm).mean_abs;
          row.held_error_mean_mm = summarize(evaluation.held_frames_held_error_mm).mean_abs;
        }
        for (const FrameEvaluation& frame : evaluation.frames) {
          if (!frame.tracked() || !frame.error)
            continue;
          // With held directions only the constrained ones count: the held ones drift by design.
          const bool held = frame.held_directions > 0 && std::isfinite(frame.constrained_error_mm);
          const bool off = held ? frame.constrained_error_mm > 5.0
                                : frame.error->translation_m > 0.005 || frame.error->rotation_deg > 1.0;
          row.false_tracked += off ? 1 : 0;
        }
        rows.push_back(row);
        MethodErrorSeries curve;
        curve.name = method.name;
        curve.error_mm = evaluation.camera_position_error_mm;
        curve.reset_frames = evaluation.reset_frames;
        curves.push_back(curve);
      }
      plotPositionErrorsByMethod(out_dir + "/errors_" + spec.name + ".png", curves,
                                 spec.name + ": sensor position error ||c_g - c_e|| per frame, resets marked");
    }

    std::printf("\n| sequence | method | frames | failures | resets | position mean (std) mm | orientation mean (std) "
                "deg | metric A coarse | metric B coarse | median ms/frame | held frames | constrained / held error "
                "mm | tracked while off |\n");
    std::printf("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
    for (const Row& row : rows) {
      char time_text[32] = "-"; // no tracked frame, no time
      if (std::isfinite(row.median_total_ms))
        std::snprintf(time_text, sizeof(time_text), "%.1f", row.median_total_ms);
      char held_text[48] = "-";
      if (row.held_frames > 0)
        std::snprintf(held_text, sizeof(held_text), "%.1f / %.1f", row.constrained_error_mean_mm,
                      row.held_error_mean_mm);
      std::printf("| %s | %s | %d | %d | %d | %.1f (%.1f) | %.2f (%.2f) | %.1f %% | %.1f %% | %s | %d | %s | %d |\n",
                  row.sequence.c_str(), row.method.c_str(), row.frames, row.failures, row.resets,
                  row.position_mm.mean_abs, row.position_mm.std_dev_abs, row.rotation_deg.mean_abs,
                  row.rotation_deg.std_dev_abs, 100.0 * row.metric_a_coarse, 100.0 * row.metric_b_coarse, time_text,
                  row.held_frames, held_text, row.false_tracked);
    }
    std::printf("\nplots: %s/errors_<sequence>.png\n", out_dir.c_str());
    return 0;
  } catch (const examples::UsageError& error) {
    return command_line.reportUsageError(error);
  } catch (const std::exception& error) {
    pcl::console::print_error("%s\n", error.what());
    return 2;
  }
}
