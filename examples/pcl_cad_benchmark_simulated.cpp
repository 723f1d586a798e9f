// pcl_cad_benchmark_simulated: the first paper's comparison (Korkalo & Kahn 2016, Tables 2-5 and Figure 5) re-created
// on the simulated benchmark sequences: the model-based tracker with the project's defaults (Tukey), with the paper's
// least squares, and the frame-to-frame baseline (the paper's KinectFusion role), each evaluated as pcl_cad_track
// evaluates (resets beyond 20 cm / 10 deg, metrics A and B). Prints a Markdown table and writes one Figure-5-style
// plot per sequence. Sequences missing under -data are simulated first (pcl_cad_simulate's layout).
#include "benchmark_support.h"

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

#include <pcl/console/parse.h>
#include <pcl/console/print.h>

#include <boost/filesystem.hpp>

#include <cmath>
#include <cstdio>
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
  bool least_squares = false;
  bool bilateral = false;
};

struct Row
{
  std::string sequence, method;
  int frames = 0, failures = 0, resets = 0;
  ErrorStatistics position_mm, rotation_deg;
  double metric_a_coarse = 0.0, metric_b_coarse = 0.0;
  double median_total_ms = 0.0;
};

} // namespace

int
main(int argc, char** argv)
{
  if (pcl::console::find_switch(argc, argv, "-h")) {
    pcl::console::print_info(
        "Tracks the simulated benchmark with the model-based tracker (defaults and -least_squares) and the\n"
        "frame-to-frame baseline, and prints the first paper's Tables 2-5 in one table.\n"
        "Usage: %s [-data DIR (default out/simulated)] [-sequence NAMES|all] [-sensor NAMES|benchmark]\n"
        "          [-frame_scale S] [-threads N] [-out DIR (default out/benchmark_simulated)]\n",
        argv[0]);
    return 0;
  }
  try {
    std::string data_dir = "out/simulated", out_dir = "out/benchmark_simulated", sequences_text = "all",
                sensors_text = "benchmark";
    double frame_scale = 1.0;
    int threads = 0;
    pcl::console::parse_argument(argc, argv, "-data", data_dir);
    pcl::console::parse_argument(argc, argv, "-out", out_dir);
    pcl::console::parse_argument(argc, argv, "-sequence", sequences_text);
    pcl::console::parse_argument(argc, argv, "-sensor", sensors_text);
    pcl::console::parse_argument(argc, argv, "-frame_scale", frame_scale);
    pcl::console::parse_argument(argc, argv, "-threads", threads);
    boost::filesystem::create_directories(out_dir);
    const std::vector<SimulatedSequenceSpec> specs = makeBenchmarkSequences(sequences_text, sensors_text, frame_scale);
    // The paper's optional bilateral filter is its own row: KinectFusion, whose role the frame-to-frame baseline
    // plays, always filters its input.
    const std::vector<Method> methods = {{"model-based (defaults, Tukey)", false, false, false},
                                         {"model-based (-least_squares, the paper's)", false, true, false},
                                         {"model-based (defaults, -bilateral)", false, false, true},
                                         {"frame-to-frame baseline (-bilateral)", true, false, true}};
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
        options.tukey_weighting = !method.least_squares;
        options.raw_filter.bilateral = method.bilateral;
        options.num_threads = threads;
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
                "deg | metric A coarse | metric B coarse | median ms/frame |\n");
    std::printf("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|\n");
    for (const Row& row : rows) {
      char time_text[32] = "-"; // no tracked frame, no time
      if (std::isfinite(row.median_total_ms))
        std::snprintf(time_text, sizeof(time_text), "%.1f", row.median_total_ms);
      std::printf("| %s | %s | %d | %d | %d | %.1f (%.1f) | %.2f (%.2f) | %.1f %% | %.1f %% | %s |\n",
                  row.sequence.c_str(), row.method.c_str(), row.frames, row.failures, row.resets,
                  row.position_mm.mean_abs, row.position_mm.std_dev_abs, row.rotation_deg.mean_abs,
                  row.rotation_deg.std_dev_abs, 100.0 * row.metric_a_coarse, 100.0 * row.metric_b_coarse, time_text);
    }
    std::printf("\nplots: %s/errors_<sequence>.png\n", out_dir.c_str());
    return 0;
  } catch (const std::exception& error) {
    pcl::console::print_error("%s\n", error.what());
    return 2;
  }
}
