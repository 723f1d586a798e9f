// pcl_cad_track: tracks a depth sequence against a CAD model (Korkalo & Kahn 2016) and reports how well it went in
// the papers' terms: pose errors against ground truth with resets, 3D reprojection metrics A and B, stage times.
#include <pcl/cad_tracking/common/parallel.h>
#include <pcl/cad_tracking/common/progress_bar.h>
#include <pcl/cad_tracking/evaluation/pose_errors.h>
#include <pcl/cad_tracking/evaluation/reprojection_metrics.h>
#include <pcl/cad_tracking/evaluation/tracking_evaluation.h>
#include <pcl/cad_tracking/initialization/global_pose_search.h>
#include <pcl/cad_tracking/io/depth_sequence.h>
#include <pcl/cad_tracking/io/input_error.h>
#include <pcl/cad_tracking/io/pose_io.h>
#include <pcl/cad_tracking/model/cad_model_io.h>
#include <pcl/cad_tracking/renderer/depth_renderer.h>
#include <pcl/cad_tracking/tracker/cad_model_tracker.h>
#include <pcl/cad_tracking/tracker/frame_to_frame_tracker.h>
#include <pcl/cad_tracking/visualization/plots.h>

#include <pcl/console/parse.h>
#include <pcl/console/print.h>

#include <boost/filesystem.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iomanip>
#include <memory>
#include <string>
#include <vector>

using namespace pcl::cad_tracking;
using pcl::console::print_error;
using pcl::console::print_info;

namespace {

void
printHelp(const char* program)
{
  print_info(
      "Tracks a depth sequence against a CAD model and evaluates the result.\n"
      "Usage: %s [options]\n"
      "  -method NAME         model (default: the model-based tracker, Korkalo & Kahn) or frame_to_frame (the\n"
      "                       baseline: each frame aligned to the previous one; the model is used only for the\n"
      "                       initial pose and for the metrics)\n"
      "  -sequence SPEC       castle-simu (default), castel, a TUM RGB-D folder, or a folder of organized PCD files\n"
      "  -model PART          CAD model part (PATH[@16 numbers][@scale=S]); repeat to combine; default: the\n"
      "                       sequence's own model (ViSP datasets)\n"
      "  -intrinsics FILE     ROS YAML or ViSP XML intrinsics (required for PCD folders and TUM folders without\n"
      "                       a depth_camera.yaml, which pcl_cad_simulate writes)\n"
      "  -initial_pose NUMS   camera_from_model, 16 or 6 numbers; default: found in the first frames without a\n"
      "                       prior (GlobalPoseSearch: views of the model placed on the frame, refined and\n"
      "                       verified by the tracker), ignoring any initial pose the sequence knows\n"
      "  -no_auto_init        no search at all, as before: the first pose from -initial_pose or the sequence's\n"
      "                       known initial pose, and no relocalization\n"
      "  -no_relocalize       do not run the search on the frames the tracker is lost on (by default it does:\n"
      "                       automatic recovery, counted apart from the ground-truth resets)\n"
      "  -relocalize          relocalize even with -no_auto_init\n"
      "  -relocalize_uncertain N  also search after N consecutive uncertain frames, and take a pose found 20 mm\n"
      "                       or 5 deg away if the frame then tracks confidently (default 2; 0 = off)\n"
      "  -iterations L2,L1,L0 ICP iterations per level, coarsest first (default 10,5,4)\n"
      "  -max_distance M      pair rejection distance in metres (default 0.05)\n"
      "  -max_angle DEG       pair rejection angle between normals in degrees (default 20)\n"
      "  -median_factor F     also reject pairs farther apart than F times the median pair distance (0 = off)\n"
      "  -min_model_inliers R flag a frame whose inliers cover less than R of the model's visible surface (0.3)\n"
      "  -least_squares       the paper's plain least squares instead of Tukey-weighted pairs (the default,\n"
      "                       robust to surfaces the model lacks)\n"
      "  -bilateral           bilateral filter on the raw depth (off by default, as in the paper)\n"
      "  -raw_normal_smoothing N  box radius (px, full resolution) of the raw normals' smoothing (default 2; 0 =\n"
      "                       differentiate the raw depth as it is)\n"
      "  -windows R2,R1,R0    association window radius per level, coarsest first (default 10,2,0; 0,0,0 = the\n"
      "                       paper's plain projective association)\n"
      "  -no_hold             drop frames with an unconstrained direction as degenerate instead of holding it\n"
      "  -free_space R        flag a converged frame when more than R of the raw points on the model lie behind it\n"
      "                       (default 0.05; 1 = off)\n"
      "  -before_robustness   the tracker as it was before the robustness measures (no windows, unsmoothed raw\n"
      "                       normals, Tukey at every level, every point, no hold, no free-space test)\n"
      "  -undistort           remove lens distortion from the raw depth (off by default)\n"
      "  -renderer NAME       vtk (VTK's offscreen OpenGL, the default) or software (the library's CPU\n"
      "                       rasterizer: no X display, no allocation per frame)\n"
      "  -threads N           OpenMP threads of the per-pixel stages (default: OpenMP's, one per core)\n"
      "  -no_reset            never reset to ground truth (default: reset beyond 20 cm or 10 deg, paper Sec. 4)\n"
      "  -corrected_gt        also report errors against the ground truth corrected by the best isometry between\n"
      "                       the trajectories (Umeyama; the first paper's Section 4.1)\n"
      "  -frames N            track only the first N frames\n"
      "  -out DIR             output folder (default out/track_<sequence>, out/track_<sequence>_frame_to_frame)\n",
      program);
}

std::string
fixed(double value, int decimals)
{
  std::ostringstream text;
  text << std::fixed << std::setprecision(decimals) << value;
  return text.str();
}

double
median(std::vector<double> values)
{
  if (values.empty())
    return std::nan("");
  std::sort(values.begin(), values.end());
  const std::size_t n = values.size();
  return n % 2 == 1 ? values[n / 2] : 0.5 * (values[n / 2 - 1] + values[n / 2]);
}

/** TUM trajectory line: timestamp, the camera's position and orientation in the model frame (model_from_camera). */
void
writeTumPose(std::ofstream& file, double timestamp_s, const Eigen::Isometry3d& camera_from_model)
{
  const Eigen::Isometry3d model_from_camera = camera_from_model.inverse();
  const Eigen::Quaterniond q(model_from_camera.linear());
  const Eigen::Vector3d t = model_from_camera.translation();
  file << std::fixed << std::setprecision(6) << timestamp_s << std::setprecision(9) << ' ' << t.x() << ' ' << t.y()
       << ' ' << t.z() << ' ' << q.x() << ' ' << q.y() << ' ' << q.z() << ' ' << q.w() << '\n';
}

/** frames.csv: one line per frame with its errors, metrics, ICP figures and stage times. */
void
writeFramesCsv(const std::string& path, const TrackingEvaluation& evaluation)
{
  std::ofstream csv(path);
  csv << "frame,timestamp_s,tracked,reset,translation_error_mm,camera_position_error_mm,rotation_error_deg,"
         "quaternion_angle_deg,metric_b_median_abs_mm,metric_b_coarse_ratio,metric_a_coarse_ratio,inliers_level0,"
         "inlier_ratio_level0,rms_residual_mm,render_ms,raw_preprocessing_ms,rendered_preprocessing_ms,"
         "pose_update_ms,total_ms,held_directions,constrained_error_mm,held_error_mm,iterations_per_level,state,"
         "model_inlier_ratio,relocalized,failure\n";
  for (const FrameEvaluation& record : evaluation.frames) {
    const std::optional<PoseError>& error = record.error;
    const ProjectiveIcpLevelReport& finest = record.finest_level;
    const StageTimes& t = record.times;
    std::string failure_field = record.failure;
    std::replace(failure_field.begin(), failure_field.end(), ',', ';');
    std::replace(failure_field.begin(), failure_field.end(), '\n', ' ');
    std::string iterations_field; // coarsest first, space-separated: "10 5 4"
    for (const int iterations : record.iterations_per_level)
      iterations_field += (iterations_field.empty() ? "" : " ") + std::to_string(iterations);
    csv << record.frame << ',' << fixed(record.timestamp_s, 6) << ',' << (record.tracked() ? 1 : 0) << ','
        << (record.reset ? 1 : 0) << ',' << (error ? fixed(error->translation_m * 1e3, 4) : "") << ','
        << (error ? fixed(error->camera_position_m * 1e3, 4) : "") << ','
        << (error ? fixed(error->rotation_deg, 5) : "") << ',' << (error ? fixed(error->quaternion_angle_deg, 5) : "")
        << ',' << fixed(record.metric_b_median_abs_m * 1e3, 4) << ',' << fixed(record.metric_b_coarse_outlier_ratio, 5)
        << ',' << fixed(record.metric_a_coarse_outlier_ratio, 5) << ',' << finest.inliers << ','
        << fixed(finest.inlier_ratio, 4) << ',' << fixed(finest.rms_residual_m * 1e3, 4) << ',' << fixed(t.render_ms, 3)
        << ',' << fixed(t.raw_preprocessing_ms, 3) << ',' << fixed(t.rendered_preprocessing_ms, 3) << ','
        << fixed(t.pose_update_ms, 3) << ',' << fixed(t.total_ms, 3) << ',' << record.held_directions << ','
        << (std::isfinite(record.constrained_error_mm) ? fixed(record.constrained_error_mm, 4) : "") << ','
        << (std::isfinite(record.held_error_mm) ? fixed(record.held_error_mm, 4) : "") << ',' << iterations_field << ','
        << trackingStateName(record.state) << ',' << fixed(record.model_inlier_ratio, 4) << ','
        << (record.relocalized ? 1 : 0) << ',' << failure_field
        << '\n';
  }
}

} // namespace

int
main(int argc, char** argv)
{
  if (pcl::console::find_switch(argc, argv, "-h") || pcl::console::find_switch(argc, argv, "--help")) {
    printHelp(argv[0]);
    return 0;
  }
  try {
    std::string spec = "castle-simu", intrinsics_path, initial_pose_text, out_dir;
    pcl::console::parse_argument(argc, argv, "-sequence", spec);
    pcl::console::parse_argument(argc, argv, "-intrinsics", intrinsics_path);
    pcl::console::parse_argument(argc, argv, "-initial_pose", initial_pose_text);
    std::string method = "model";
    pcl::console::parse_argument(argc, argv, "-method", method);
    if (method != "model" && method != "frame_to_frame")
      throw std::invalid_argument("-method " + method + ": expected model or frame_to_frame");
    DepthSequenceOptions sequence_options;
    sequence_options.intrinsics.path = intrinsics_path;
    const std::unique_ptr<DepthSequence> sequence = openDepthSequence(spec, sequence_options);

    TrackerOptions options;
    std::vector<int> iterations;
    if (pcl::console::parse_x_arguments(argc, argv, "-iterations", iterations) > 0)
      options.iterations_per_level = iterations;
    pcl::console::parse_argument(argc, argv, "-max_distance", options.max_distance_m);
    pcl::console::parse_argument(argc, argv, "-max_angle", options.max_angle_deg);
    pcl::console::parse_argument(argc, argv, "-min_model_inliers", options.min_model_inlier_ratio);
    pcl::console::parse_argument(argc, argv, "-median_factor", options.median_rejection_factor);
    if (pcl::console::find_switch(argc, argv, "-before_robustness"))
      disableRobustnessMeasures(options);
    options.raw_filter.bilateral = pcl::console::find_switch(argc, argv, "-bilateral");
    pcl::console::parse_argument(argc, argv, "-raw_normal_smoothing", options.raw_normal_smoothing_px);
    std::vector<int> windows;
    if (pcl::console::parse_x_arguments(argc, argv, "-windows", windows) > 0)
      options.search_radius_px_per_level = windows;
    if (pcl::console::find_switch(argc, argv, "-no_hold"))
      options.hold_unconstrained_directions = false;
    pcl::console::parse_argument(argc, argv, "-free_space", options.max_free_space_violation_ratio);
    options.tukey_weighting = !pcl::console::find_switch(argc, argv, "-least_squares");
    options.raw_filter.undistort = pcl::console::find_switch(argc, argv, "-undistort");
    std::string renderer_name = toString(options.renderer_backend);
    pcl::console::parse_argument(argc, argv, "-renderer", renderer_name);
    options.renderer_backend = parseDepthRendererBackend(renderer_name);
    pcl::console::parse_argument(argc, argv, "-threads", options.num_threads);
    const bool resets_enabled = !pcl::console::find_switch(argc, argv, "-no_reset");
    const bool corrected_ground_truth = pcl::console::find_switch(argc, argv, "-corrected_gt");
    int num_frames = sequence->size();
    pcl::console::parse_argument(argc, argv, "-frames", num_frames);
    num_frames = std::clamp(num_frames, 0, sequence->size());
    if (out_dir.empty() && pcl::console::parse_argument(argc, argv, "-out", out_dir) < 0)
      out_dir = "out/track_" + sequence->name() + (method == "model" ? "" : "_" + method);
    if (!boost::filesystem::is_directory(out_dir))
      boost::filesystem::create_directories(out_dir);

    std::vector<CadModelPart> parts;
    for (int i = 1; i + 1 < argc; ++i)
      if (std::string(argv[i]) == "-model")
        parts.push_back(parseCadModelPart(argv[i + 1]));
    if (parts.empty())
      parts = sequence->modelParts();
    if (parts.empty())
      throw std::invalid_argument("no -model given and the sequence has no known model (see -h)");
    const TriangleMesh model = loadCadModel(parts);

    // By default the model-based tracker needs no prior: the first pose comes from GlobalPoseSearch (unless the user
    // gives -initial_pose), and the same search runs on every frame the tracker is lost on (automatic recovery).
    // -no_auto_init keeps the program as it was before the search: the dataset's or the user's pose, no search.
    const bool no_auto_init = pcl::console::find_switch(argc, argv, "-no_auto_init");
    const bool search_possible = method == "model";
    if (pcl::console::find_switch(argc, argv, "-auto_init"))
      throw std::invalid_argument("-auto_init is the default now (and -no_auto_init turns it off)");
    if (pcl::console::find_switch(argc, argv, "-relocalize") && !search_possible)
      throw std::invalid_argument("-relocalize needs -method model (the search needs the model)");
    const bool relocalize = search_possible && !pcl::console::find_switch(argc, argv, "-no_relocalize") &&
                            (!no_auto_init || pcl::console::find_switch(argc, argv, "-relocalize"));
    const bool auto_init = search_possible && !no_auto_init && initial_pose_text.empty();
    Eigen::Isometry3d initial_pose = Eigen::Isometry3d::Identity();
    if (!initial_pose_text.empty())
      initial_pose = parsePoseText(initial_pose_text, "-initial_pose");
    else if (sequence->initialCameraFromModel() && !auto_init)
      initial_pose = *sequence->initialCameraFromModel();
    else if (!auto_init)
      throw std::invalid_argument("no -initial_pose given and the sequence has no known initial pose" +
                                  std::string(search_possible ? " (drop -no_auto_init to search for it)" : ""));

    const CameraIntrinsics intrinsics = sequence->intrinsics();
    // The model-based tracker renders with its own renderer, which also serves the metrics; the baseline has no
    // model, so the evaluation renders the model at its estimates with a renderer of its own, as the paper evaluates
    // KinectFusion.
    std::unique_ptr<DepthTracker> tracker;
    std::unique_ptr<DepthRenderer> evaluation_renderer;
    DepthRenderer* renderer = nullptr;
    if (method == "model") {
      auto model_tracker = std::make_unique<CadModelTracker>(model, intrinsics, options);
      renderer = &model_tracker->renderer();
      tracker = std::move(model_tracker);
    } else {
      tracker = std::make_unique<FrameToFrameTracker>(intrinsics, options);
      evaluation_renderer = std::make_unique<DepthRenderer>(options.renderer_backend);
      evaluation_renderer->setIntrinsics(intrinsics);
      evaluation_renderer->setModel(model);
      renderer = evaluation_renderer.get();
    }

    TrackingEvaluationOptions evaluation_options;
    evaluation_options.num_frames = num_frames;
    evaluation_options.resets = resets_enabled;
    std::unique_ptr<GlobalPoseSearch> search;
    if (relocalize) {
      TrackerOptions search_tracker_options = options;
      search_tracker_options.renderer_backend = DepthRendererBackend::SOFTWARE; // its own renderer; needs no display
      search = std::make_unique<GlobalPoseSearch>(model, intrinsics, search_tracker_options);
      evaluation_options.relocalize = [&search](const DepthFrame& depth) { return search->findPose(depth); };
      evaluation_options.initialize_by_relocalization = auto_init;
      // 2: pcl_cad_benchmark_loss's recall of lost frames 0.95 on Target 1 (0.86 with 5, 1.00 with 1), at the cost of a
      // search every second frame of a long uncertain run (the cube's).
      evaluation_options.relocalize_after_uncertain_frames = 2;
      pcl::console::parse_argument(argc, argv, "-relocalize_uncertain",
                                   evaluation_options.relocalize_after_uncertain_frames);
    }
    ProgressBar progress("tracking " + sequence->name(), num_frames);
    evaluation_options.on_frame = [&](const FrameEvaluation& record) {
      if (!record.tracked())
        pcl::console::print_warn("\nframe %d: tracking failure: %s\n", record.frame, record.failure.c_str());
      progress.update(record.frame + 1);
    };
    const TrackingEvaluation evaluation =
        evaluateTracking(*sequence, *tracker, *renderer, initial_pose, evaluation_options);
    progress.finish();

    std::ofstream trajectory(out_dir + "/trajectory_tum.txt");
    trajectory << "# timestamp tx ty tz qx qy qz qw (model_from_camera, metres), pcl_cad_track "
               << (method == "model" ? "" : "-method " + method + " ") << "on " << sequence->name() << '\n';
    for (const FrameEvaluation& record : evaluation.frames)
      if (record.has_estimate) // frames before an automatic initialization found a pose have none
        writeTumPose(trajectory, record.timestamp_s, record.estimated_camera_from_model);
    writeFramesCsv(out_dir + "/frames.csv", evaluation);

    const std::vector<double>& translation_mm = evaluation.translation_error_mm;
    const DifferenceHistogram& all_a = evaluation.metric_a;
    const DifferenceHistogram& all_b = evaluation.metric_b;
    const std::vector<double>& b_median_mm = evaluation.metric_b_median_abs_mm;
    std::vector<double> render_ms, raw_ms, rendered_ms, update_ms, total_ms;
    for (const StageTimes& t : evaluation.tracked_frame_times) {
      render_ms.push_back(t.render_ms);
      raw_ms.push_back(t.raw_preprocessing_ms);
      rendered_ms.push_back(t.rendered_preprocessing_ms);
      update_ms.push_back(t.pose_update_ms);
      total_ms.push_back(t.total_ms);
    }

    // Summary in the papers' terms.
    std::printf("\npcl_cad_track: %s, method %s, %d frames, %zu triangles, iterations", sequence->name().c_str(),
                evaluation.method.c_str(), num_frames, model.numTriangles());
    for (const int n : options.iterations_per_level)
      std::printf(" %d", n);
    std::printf(", rejection %.0f mm / %.0f deg, %s%s%s, %s renderer, %d thread(s)\n", options.max_distance_m * 1e3,
                options.max_angle_deg, options.tukey_weighting ? "Tukey-weighted" : "least squares",
                options.raw_filter.bilateral ? ", bilateral" : "", options.raw_filter.undistort ? ", undistort" : "",
                toString(options.renderer_backend).c_str(),
                options.num_threads > 0 ? options.num_threads : parallelThreads());
    std::printf("frames tracked: %d of %d, failures: %zu, resets (20 cm / 10 deg): %zu\n",
                num_frames - static_cast<int>(evaluation.failed_frames.size()), num_frames,
                evaluation.failed_frames.size(), evaluation.reset_frames.size());
    int state_counts[3] = {0, 0, 0};
    for (const FrameEvaluation& record : evaluation.frames)
      ++state_counts[static_cast<int>(record.state)];
    std::string relocalization;
    if (relocalize)
      relocalization = "; relocalized (GlobalPoseSearch, no ground truth) on " +
                       std::to_string(evaluation.relocalized_frames.size()) + " frame(s)";
    if (auto_init)
      relocalization += evaluation.relocalized_frames.empty()
                            ? ", never initialized"
                            : ", initialized on frame " + std::to_string(evaluation.relocalized_frames.front());
    std::printf("states: tracking %d, uncertain %d, lost %d%s\n", state_counts[0], state_counts[1], state_counts[2],
                relocalization.c_str());
    if (!evaluation.held_frames_constrained_error_mm.empty())
      std::printf("frames with held directions: %zu (error in the constrained directions %.2f mm mean, along the held "
                  "ones %.2f mm; frames.csv has them per frame)\n",
                  evaluation.held_frames_constrained_error_mm.size(),
                  summarize(evaluation.held_frames_constrained_error_mm).mean_abs,
                  summarize(evaluation.held_frames_held_error_mm).mean_abs);
    if (!translation_mm.empty()) {
      const ErrorStatistics t = summarize(translation_mm), c = summarize(evaluation.camera_position_error_mm),
                            r = summarize(evaluation.rotation_error_deg),
                            q = summarize(evaluation.quaternion_angle_deg);
      std::printf("%-44s %10s %10s %10s %10s\n", "error vs ground truth", "mean", "std", "median", "max");
      std::printf("%-44s %10.4f %10.4f %10.4f %10.4f\n", "translation ||tg - tc|| (mm)", t.mean_abs, t.std_dev_abs,
                  t.median_abs, t.max_abs);
      std::printf("%-44s %10.4f %10.4f %10.4f %10.4f\n", "camera position (mm)", c.mean_abs, c.std_dev_abs,
                  c.median_abs, c.max_abs);
      std::printf("%-44s %10.5f %10.5f %10.5f %10.5f\n", "rotation acos((tr(Rg Rc^T)-1)/2) (deg)", r.mean_abs,
                  r.std_dev_abs, r.median_abs, r.max_abs);
      std::printf("%-44s %10.5f %10.5f %10.5f %10.5f\n", "quaternion angle difference (deg)", q.mean_abs, q.std_dev_abs,
                  q.median_abs, q.max_abs);
      if (corrected_ground_truth && evaluation.tracked_estimates.size() >= 3) {
        // The first paper's "corrected ground truth" (Section 4.1): the isometry that best maps the ground-truth
        // trajectory onto the estimated one, removing a constant calibration offset from the comparison.
        const Eigen::Isometry3d model_corrected_from_model =
            alignTrajectories(evaluation.tracked_estimates, evaluation.tracked_ground_truths);
        const std::vector<Eigen::Isometry3d> corrected =
            correctGroundTruth(evaluation.tracked_ground_truths, model_corrected_from_model);
        std::vector<double> corrected_mm;
        for (std::size_t k = 0; k < corrected.size(); ++k)
          corrected_mm.push_back(computePoseError(corrected[k], evaluation.tracked_estimates[k]).camera_position_m *
                                 1e3);
        // Only positions: camera centres alone leave the isometry's rotation weakly determined on a short, nearly
        // straight trajectory (0.18 deg off on Castle-simu), which would swamp the rotation errors it is meant to
        // clean.
        const ErrorStatistics cp = summarize(corrected_mm);
        std::printf("%-44s %10.4f %10.4f %10.4f %10.4f\n", "camera position, corrected GT (mm)", cp.mean_abs,
                    cp.std_dev_abs, cp.median_abs, cp.max_abs);
      }
      std::printf("metric A (GT render - estimate render): coarse outliers %.3f %%, median |d| %.4f mm\n",
                  100.0 * all_a.coarse_outlier_ratio, all_a.median_abs_m * 1e3);
    }
    if (!b_median_mm.empty()) {
      std::printf("metric B (estimate render - raw): coarse outliers %.3f %%, median |d| %.4f mm overall, per-frame "
                  "median |d| max %.4f mm\n",
                  100.0 * all_b.coarse_outlier_ratio, all_b.median_abs_m * 1e3,
                  *std::max_element(b_median_mm.begin(), b_median_mm.end()));
    }
    if (!total_ms.empty())
      std::printf("time per frame, median ms (%zu tracked frames): render %.2f, raw preprocessing %.2f, rendered "
                  "preprocessing %.2f, pose update %.2f, total %.2f\n",
                  total_ms.size(), median(render_ms), median(raw_ms), median(rendered_ms), median(update_ms),
                  median(total_ms));
    const Eigen::Isometry3d& final_pose = evaluation.final_camera_from_model;
    const Eigen::AngleAxisd final_rotation(final_pose.linear());
    const Eigen::Vector3d final_axis_angle = final_rotation.axis() * final_rotation.angle();
    const bool any_estimate = std::any_of(evaluation.frames.begin(), evaluation.frames.end(),
                                          [](const FrameEvaluation& record) { return record.has_estimate; });
    if (any_estimate)
      std::printf("final camera_from_model: translation (%.5f, %.5f, %.5f) m, axis-angle (%.5f, %.5f, %.5f) rad\n",
                  final_pose.translation().x(), final_pose.translation().y(), final_pose.translation().z(),
                  final_axis_angle.x(), final_axis_angle.y(), final_axis_angle.z());
    else
      std::printf("final camera_from_model: none (the search verified no pose on any frame; give -initial_pose, or "
                  "-no_auto_init for the sequence's own)\n");

    // Plots for people.
    if (!translation_mm.empty()) {
      plotErrorsPerFrame(out_dir + "/errors.png", translation_mm, evaluation.rotation_error_deg,
                         evaluation.reset_frames,
                         "pcl_cad_track " + (method == "model" ? "" : "-method " + method + " ") + "on " +
                             sequence->name() + ": error vs ground truth (translation ||tg - tc||)");
      plotHistogram(out_dir + "/metric_a.png", all_a, "Metric A: depth at ground truth - depth at estimate");
    }
    if (all_b.pixels > 0)
      plotHistogram(out_dir + "/metric_b.png", all_b, "Metric B: depth at estimate - raw depth");
    if (!total_ms.empty())
      plotSeries(out_dir + "/times.png", {render_ms, raw_ms, rendered_ms, update_ms, total_ms},
                 {"render", "raw preprocessing", "rendered preprocessing", "pose update", "total"}, "tracked frame",
                 "time (ms)", "pcl_cad_track stage times per frame");
    std::printf("wrote %s/{trajectory_tum.txt, frames.csv, errors.png, metric_a.png, metric_b.png, times.png}\n",
                out_dir.c_str());
    return 0;
  } catch (const std::exception& error) {
    print_error("%s\n", error.what());
    return 2;
  }
}
