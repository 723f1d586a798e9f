// pcl_cad_track: tracks a depth sequence against a CAD model (Korkalo & Kahn 2016) and reports how well it went in
// the papers' terms: pose errors against ground truth with resets, 3D reprojection metrics A and B, stage times.
#include "command_line.h"
#include "intrinsics_arguments.h"

#include <pcl/cad_tracking/common/parallel.h>
#include <pcl/cad_tracking/common/progress_bar.h>
#include <pcl/cad_tracking/evaluation/object_pose_metrics.h>
#include <pcl/cad_tracking/evaluation/pose_errors.h>
#include <pcl/cad_tracking/evaluation/reprojection_metrics.h>
#include <pcl/cad_tracking/evaluation/tracking_evaluation.h>
#include <pcl/cad_tracking/initialization/global_pose_search.h>
#include <pcl/cad_tracking/io/depth_sequence.h>
#include <pcl/cad_tracking/common/input_error.h>
#include <pcl/cad_tracking/io/oni_io.h>
#include <pcl/cad_tracking/io/pose_io.h>
#include <pcl/cad_tracking/model/cad_model_io.h>
#include <pcl/cad_tracking/renderer/depth_renderer.h>
#include <pcl/cad_tracking/tracker/cad_model_tracker.h>
#include <pcl/cad_tracking/tracker/frame_to_frame_tracker.h>
#include <pcl/cad_tracking/visualization/plots.h>
#include <pcl/cad_tracking/visualization/tracking_overlay.h>
#include <pcl/cad_tracking/visualization/tracking_viewer.h>

#include <pcl/console/print.h>

#include <boost/filesystem.hpp>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstdint>
#include <cstring>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iomanip>
#include <memory>
#include <optional>
#include <stdexcept>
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
      "  -sequence SPEC       castle-simu (default), castel, a TUM RGB-D folder, a folder of organized PCD files,\n"
      "                       an OpenNI2 recording FILE.oni (pcl_cad_record_oni; intrinsics from FILE.oni.yaml),\n"
      "                       or openni2: the first connected OpenNI2 camera, live (real time: frames the tracker\n"
      "                       cannot keep up with are dropped and counted; ends with -frames or when the camera\n"
      "                       stops delivering for 3 s; intrinsics from -intrinsics or the camera's field of view)\n"
      "  -device URI          the OpenNI2 camera with this URI, live (as openni2; see OpenNI2's device list)\n"
      "  -model PART          CAD model part (PATH[@16 numbers][@scale=S]); repeat to combine; default: the\n"
      "                       sequence's own model (ViSP datasets)\n"
      "  -intrinsics FILE     ROS YAML, ViSP or OpenCV XML, ... intrinsics of the depth frames (required for PCD\n"
      "                       folders and TUM folders without a depth_camera.yaml, which pcl_cad_simulate writes);\n"
      "                       for castle-simu and castel they replace the dataset's own, distortion included\n"
      "  -fx F -fy F -cx C -cy C  the same as values in pixels (no distortion) instead of a file; the image size is\n"
      "                       the frames'. A calibration file that states another size is refused\n"
      "  -initial_pose NUMS   camera_from_model, 16 numbers (4x4 row-major, a rotation within 1e-4) or 6 (tx,ty,tz\n"
      "                       in m, rx,ry,rz axis-angle in rad), all finite, the translation at most 1e6 m;\n"
      "                       default: found in the first frames without a prior (GlobalPoseSearch: views of the\n"
      "                       model placed on the frame, refined and verified by the tracker), ignoring any\n"
      "                       initial pose the sequence knows\n"
      "  -no_auto_init        no search at all, as before: the first pose from -initial_pose or the sequence's\n"
      "                       known initial pose, and no relocalization\n"
      "  -no_relocalize       do not run the search on the frames the tracker is lost on (by default it does:\n"
      "                       automatic recovery, counted apart from the ground-truth resets)\n"
      "  -relocalize          relocalize even with -no_auto_init (-method model only)\n"
      "  -relocalize_uncertain N  also search after N consecutive uncertain frames, and take a pose found 20 mm\n"
      "                       or 5 deg away if the frame then tracks confidently (default 2; 0 = off); needs\n"
      "                       relocalization (-method model, not -no_relocalize, -relocalize with -no_auto_init)\n"
      "  -iterations L2,L1,L0 ICP iterations per level, coarsest first, 3 counts for the 3 pyramid levels (default\n"
      "                       10,5,4)\n"
      "  -max_distance M      pair rejection distance in metres, more than 0 (default 0.05)\n"
      "  -max_angle DEG       pair rejection angle between normals in degrees, in (0, 180] (default 20)\n"
      "  -median_factor F     also reject pairs farther apart than F times the median pair distance (0 = off)\n"
      "  -min_model_inliers R flag a frame whose inliers cover less than R of the model's visible surface, in [0, 1]\n"
      "                       (default 0.3)\n"
      "  -least_squares       the paper's plain least squares instead of Tukey-weighted pairs (the default,\n"
      "                       robust to surfaces the model lacks)\n"
      "  -bilateral           bilateral filter on the raw depth (off by default, as in the paper)\n"
      "  -raw_normal_smoothing N  box radius (px, full resolution, 0 to 64) of the raw normals' smoothing (default 2;\n"
      "                       0 = differentiate the raw depth as it is)\n"
      "  -windows R2,R1,R0    association window radius per level in px (0 to 16), coarsest first, 3 radii (default\n"
      "                       10,2,0; 0,0,0 = the paper's plain projective association)\n"
      "  -no_hold             drop frames with an unconstrained direction as degenerate instead of holding it\n"
      "  -free_space R        flag a converged frame when more than R of the raw points on the model lie behind it\n"
      "                       (default 0.05; 1 = off; -method model only)\n"
      "  -before_robustness   the tracker as it was before the robustness measures (no windows, unsmoothed raw\n"
      "                       normals, Tukey at every level, every point, no hold, no free-space test); the options\n"
      "                       above still override it\n"
      "  -undistort           remove lens distortion from the raw depth (off by default; refused when the\n"
      "                       intrinsics have none)\n"
      "  -renderer NAME       vtk (VTK's offscreen OpenGL, the default) or software (the library's CPU\n"
      "                       rasterizer: no X display, no allocation per frame)\n"
      "  -threads N           OpenMP threads of the per-pixel stages, at least 1 (default: OpenMP's, one per core)\n"
      "  -no_reset            never reset to ground truth (default: reset beyond 20 cm or 10 deg, paper Sec. 4)\n"
      "  -corrected_gt        also report errors against the ground truth corrected by the best isometry between\n"
      "                       the trajectories (Umeyama; the first paper's Section 4.1); needs ground truth\n"
      "  -frames N            track only the first N frames (1 to the sequence's length; default: all)\n"
      "  -out DIR             output folder (default out/track_<sequence>, out/track_<sequence>_frame_to_frame)\n"
      "  -paper_histograms    metric_a.png and metric_b.png in the paper's 2 mm bins over +-50 mm (default: the range\n"
      "                       of the data, 0.5th to 99.5th percentile, in 50 bins)\n"
      "  -overlay DIR         per frame, DIR/overlay_NNNNN.png (the model's outline in white and depth edges in\n"
      "                       magenta over the raw depth) and DIR/residual_NNNNN.png (raw - model in mm, colour bar)\n"
      "  -view                a PCLVisualizer window: the model, the raw points at the tracked pose coloured by\n"
      "                       residual (orange: beyond the distance gate), the trajectory, the state; space pauses,\n"
      "                       n steps while paused, q closes (tracking goes on)\n"
      "  -view_paused         start the viewer paused;  -view_screenshots DIR  save it as DIR/view_NNNNN.png\n"
      "Every argument must belong to an option: unknown options, stray arguments, repeated options and values that\n"
      "are not numbers are refused with exit status 2.\n",
      program);
}

std::string
fixed(double value, int decimals)
{
  std::ostringstream text;
  text << std::fixed << std::setprecision(decimals) << value;
  return text.str();
}

/** summarize() of the finite values only, so that an error that overflowed (an estimate far beyond any scene) leaves
 * the summary printable instead of ending the run in it; adds the number of values left out to `left_out`. */
ErrorStatistics
summarizeFinite(const std::vector<double>& values, std::size_t& left_out)
{
  std::vector<double> finite;
  finite.reserve(values.size());
  for (const double value : values)
    if (std::isfinite(value))
      finite.push_back(value);
  left_out += values.size() - finite.size();
  return summarize(finite);
}

/** A cell of the summary's error table, 10 wide: fixed decimals below 1e6, %g for larger values (1e303 mm in
 * fixed notation would be 300 digits). */
std::string
tableCell(double value, int decimals)
{
  char text[64];
  if (std::isfinite(value) && std::abs(value) >= 1e6)
    std::snprintf(text, sizeof(text), "%10.4g", value);
  else
    std::snprintf(text, sizeof(text), "%10.*f", decimals, value);
  return text;
}

/** A table row: the label and mean, std, median and max of `statistics`. */
void
printStatisticsRow(const char* label, const ErrorStatistics& statistics, int decimals)
{
  std::printf("%-44s %s %s %s %s\n", label, tableCell(statistics.mean_abs, decimals).c_str(),
              tableCell(statistics.std_dev_abs, decimals).c_str(), tableCell(statistics.median_abs, decimals).c_str(),
              tableCell(statistics.max_abs, decimals).c_str());
}

/** The values with the non-finite ones as NaN, the plots' gaps. */
std::vector<double>
finiteOrGap(std::vector<double> values)
{
  for (double& value : values)
    if (!std::isfinite(value))
      value = std::nan("");
  return values;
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

/** frames.csv's first line. */
void
writeFramesCsvHeader(std::ostream& csv)
{
  csv << "frame,timestamp_s,tracked,reset,translation_error_mm,camera_position_error_mm,rotation_error_deg,"
         "quaternion_angle_deg,metric_b_median_abs_mm,metric_b_coarse_ratio,metric_a_coarse_ratio,inliers_level0,"
         "inlier_ratio_level0,rms_residual_mm,render_ms,raw_preprocessing_ms,rendered_preprocessing_ms,"
         "pose_update_ms,total_ms,held_directions,constrained_error_mm,held_error_mm,iterations_per_level,state,"
         "model_inlier_ratio,relocalized,add_mm,adds_mm,four_point_px,rpe_translation_mm,rpe_rotation_deg,failure\n";
}

/** frames.csv: one line per frame with its errors, metrics, ICP figures and stage times, written as the frame is
 * evaluated. */
void
writeFramesCsvLine(std::ostream& csv, const FrameEvaluation& record)
{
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
      << (record.relocalized ? 1 : 0) << ',' << (std::isfinite(record.add_m) ? fixed(record.add_m * 1e3, 4) : "") << ','
      << (std::isfinite(record.adds_m) ? fixed(record.adds_m * 1e3, 4) : "") << ','
      << (std::isnan(record.four_point_error_px) ? "" : fixed(record.four_point_error_px, 3)) << ','
      << (std::isfinite(record.rpe_translation_m) ? fixed(record.rpe_translation_m * 1e3, 4) : "") << ','
      << (std::isfinite(record.rpe_rotation_deg) ? fixed(record.rpe_rotation_deg, 5) : "") << ',' << failure_field
      << '\n';
}

/** What the summary and the plots need of one frame, in binary (exact values, unlike frames.csv's rounded text). */
struct SummaryRow
{
  std::int32_t frame = 0;
  std::uint8_t tracked = 0, reset = 0, has_error = 0;
  double translation_mm = 0.0, camera_position_mm = 0.0, rotation_deg = 0.0, quaternion_deg = 0.0;
  double metric_b_median_mm = 0.0; // NaN for a frame without metric B (no depth, no estimate)
  double render_ms = 0.0, raw_ms = 0.0, rendered_ms = 0.0, update_ms = 0.0, total_ms = 0.0;
  std::int32_t held_directions = 0;
  double constrained_error_mm = 0.0, held_error_mm = 0.0; // NaN where not measured
  double add_mm = 0.0, adds_mm = 0.0, four_point_px = 0.0; // NaN where not measured
  /** For APE / RPE: the frame's timestamp and both poses (camera_from_model, 3 x 4 row-major) where has_error. */
  double timestamp_s = 0.0;
  std::array<double, 12> estimate{}, ground_truth{};
};

/** The 3 x 4 part of a pose, row-major, and back. */
std::array<double, 12>
poseRows(const Eigen::Isometry3d& pose)
{
  std::array<double, 12> rows{};
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c)
      rows[static_cast<std::size_t>(4 * r + c)] = pose.matrix()(r, c);
  return rows;
}

Eigen::Isometry3d
poseOfRows(const std::array<double, 12>& rows)
{
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c)
      pose.matrix()(r, c) = rows[static_cast<std::size_t>(4 * r + c)];
  return pose;
}

/** The run's SummaryRows, streamed to an anonymous scratch file (std::tmpfile, gone when the program ends) as the
 * frames are evaluated and read back one column at a time for the summary and the plots: the run's memory then does
 * not grow with its length (measured flat over 10,000 frames, docs/RELIABILITY.md), while the statistics stay exact
 * (medians included, which a fixed-size running summary could only approximate). */
class SummaryRows
{
public:
  SummaryRows()
      : file_(std::tmpfile(), &std::fclose)
  {
    if (!file_)
      throw std::runtime_error(std::string("pcl_cad_track: cannot create a scratch file for the summary (tmpfile: ") +
                               std::strerror(errno) + ")");
  }

  void append(const FrameEvaluation& record)
  {
    SummaryRow row;
    row.frame = record.frame;
    row.tracked = record.tracked() ? 1 : 0;
    row.reset = record.reset ? 1 : 0;
    row.has_error = record.error ? 1 : 0;
    if (record.error) {
      row.translation_mm = record.error->translation_m * 1e3;
      row.camera_position_mm = record.error->camera_position_m * 1e3;
      row.rotation_deg = record.error->rotation_deg;
      row.quaternion_deg = record.error->quaternion_angle_deg;
    }
    row.metric_b_median_mm = record.metric_b_median_abs_m * 1e3;
    row.render_ms = record.times.render_ms;
    row.raw_ms = record.times.raw_preprocessing_ms;
    row.rendered_ms = record.times.rendered_preprocessing_ms;
    row.update_ms = record.times.pose_update_ms;
    row.total_ms = record.times.total_ms;
    row.held_directions = record.held_directions;
    row.constrained_error_mm = record.constrained_error_mm;
    row.held_error_mm = record.held_error_mm;
    row.add_mm = record.add_m * 1e3;
    row.adds_mm = record.adds_m * 1e3;
    row.four_point_px = record.four_point_error_px;
    row.timestamp_s = record.timestamp_s;
    if (record.error && record.ground_truth_camera_from_model) {
      row.estimate = poseRows(record.estimated_camera_from_model);
      row.ground_truth = poseRows(*record.ground_truth_camera_from_model);
    }
    if (std::fwrite(&row, sizeof(row), 1, file_.get()) != 1)
      throw std::runtime_error("pcl_cad_track: writing the summary's scratch file failed (disk full?)");
    ++count_;
  }

  std::size_t size() const
  {
    return count_;
  }

  /** The values `select` gives (std::nullopt: the row has none), in frame order. */
  template <typename Select>
  std::vector<double> column(Select select) const
  {
    std::vector<double> values;
    forEach([&](const SummaryRow& row) {
      if (const std::optional<double> value = select(row))
        values.push_back(*value);
    });
    return values;
  }

  template <typename Visit>
  void forEach(Visit visit) const
  {
    std::fflush(file_.get());
    std::rewind(file_.get());
    std::vector<SummaryRow> block(1024);
    std::size_t read = 0;
    while ((read = std::fread(block.data(), sizeof(SummaryRow), block.size(), file_.get())) > 0)
      for (std::size_t k = 0; k < read; ++k)
        visit(block[k]);
    std::fseek(file_.get(), 0, SEEK_END);
  }

private:
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> file_;
  std::size_t count_ = 0;
};

/** Points sampled on the model for ADD / ADD-S: their sampling floor for a symmetric pose, 0.5 sqrt(area / N), is
 * 0.4 mm on a 20 cm cube's 0.24 m^2, and 2000 kd-tree queries per frame cost about a millisecond. */
constexpr std::size_t kModelPointCount = 2000;

/** The summary's lines in the terms object-pose trackers (ADD, ADD-S, their AUC, 0.1 d) and trajectory tools (APE,
 * RPE) report, for the frames with ground truth. */
void
printObjectPoseAndTrajectoryErrors(const TrackingEvaluation& evaluation, const ModelPoints& model_points,
                                   const FourPointReprojection& four_points, const SummaryRows& rows,
                                   int evaluated_frames)
{
  const double diameter_mm = model_points.diameterM() * 1e3;
  const auto finite_column = [&rows](double SummaryRow::*member) {
    return rows.column([member](const SummaryRow& row) {
      return row.tracked && std::isfinite(row.*member) ? std::optional<double>(row.*member) : std::nullopt;
    });
  };
  const std::vector<double> add_mm = finite_column(&SummaryRow::add_mm), adds_mm = finite_column(&SummaryRow::adds_mm);
  std::printf("object pose (%zu frames with ground truth, %zu model points by area, diameter d %.1f mm; a frame not "
              "tracked counts as failed): tracked-frame ratio %.1f %%\n",
              static_cast<std::size_t>(evaluation.add_curve.count()), model_points.pointsModel().size(), diameter_mm,
              evaluated_frames > 0 ? 100.0 * (evaluated_frames - evaluation.num_failed_frames) / evaluated_frames : 0.0);
  const auto curve_line = [&](const char* name, const std::vector<double>& values, const AccuracyThresholdCurve& curve) {
    std::printf("  %-5s mean %s mm over the tracked frames, AUC (0-10 cm) %.4f, below 0.1 d (%.1f mm) %.1f %%\n", name,
                values.empty() ? "-" : fixed(summarize(values).mean_abs, 4).c_str(), curve.auc(), 0.1 * diameter_mm,
                100.0 * curve.ratioBelowExactThreshold());
  };
  curve_line("ADD", add_mm, evaluation.add_curve);
  curve_line("ADD-S", adds_mm, evaluation.adds_curve);
  const std::vector<double> four_point_px = rows.column([](const SummaryRow& row) {
    return row.has_error && !std::isnan(row.four_point_px) ? std::optional<double>(row.four_point_px) : std::nullopt;
  });
  if (!four_point_px.empty() && evaluation.num_four_point_frames > 0)
    std::printf("  four-point reprojection (RMS of 4 points on the model's diagonals, our 3D form of the Metaio "
                "criterion): median %.3f px, below %.0f px on %.1f %% of the frames\n",
                median(four_point_px), four_points.trackedThresholdPx(),
                100.0 * evaluation.num_four_point_tracked / evaluation.num_four_point_frames);
  // APE and RPE over the frames with ground truth and an estimate, in frame order (TUM / evo conventions).
  std::vector<Eigen::Isometry3d> ground_truth, estimate;
  std::vector<double> timestamps_s;
  rows.forEach([&](const SummaryRow& row) {
    if (row.has_error) {
      ground_truth.push_back(poseOfRows(row.ground_truth));
      estimate.push_back(poseOfRows(row.estimate));
      timestamps_s.push_back(row.timestamp_s);
    }
  });
  if (ground_truth.size() < 2)
    return;
  const TrajectoryErrorStatistics ape = absolutePoseError(ground_truth, estimate);
  const TrajectoryErrorStatistics rpe = relativePoseError(ground_truth, estimate, 1);
  std::string per_second = "not computed";
  try {
    const TrajectoryErrorStatistics rpe_s = relativePoseErrorPerSecond(ground_truth, estimate, timestamps_s, 1.0);
    per_second = fixed(rpe_s.translation_rmse_m * 1e3, 4) + " mm / " + fixed(rpe_s.rotation_rmse_deg, 5) + " deg (" +
                 std::to_string(rpe_s.count) + " pairs)";
  } catch (const std::invalid_argument& error) {
    per_second = std::string("not computed: ") + error.what(); // e.g. timestamps that do not increase, or < 1 s
  }
  std::printf("trajectory (model frame, no alignment): APE RMSE %.4f mm / %.5f deg, RPE per frame RMSE %.4f mm / %.5f "
              "deg, RPE per second RMSE %s\n",
              ape.translation_rmse_m * 1e3, ape.rotation_rmse_deg, rpe.translation_rmse_m * 1e3, rpe.rotation_rmse_deg,
              per_second.c_str());
}

/** -overlay and -view: the frame's raw depth with the model rendered at the estimate, written as
 * DIR/overlay_NNNNN.png and DIR/residual_NNNNN.png and shown in the viewer. The frame is read again (the evaluation
 * keeps no frames) and rendered with the tracker's renderer, which rendering between frames does not disturb.
 * Returns false for a frame that cannot be read (already reported as that frame's failure); sets `viewer_closed` when
 * the user closed the viewer. */
bool
showFrame(const std::string& overlay_dir, TrackingViewer* viewer, const DepthSequence& sequence,
          const FrameEvaluation& record, DepthRenderer& renderer, bool& viewer_closed)
{
  SequenceFrame frame;
  try {
    frame = sequence.frame(record.frame);
  } catch (const InputError&) {
    return false;
  }
  const DepthFrame model_depth = renderer.render(record.estimated_camera_from_model);
  if (!overlay_dir.empty()) {
    char name[32];
    std::snprintf(name, sizeof(name), "%05d.png", record.frame);
    saveRgbPng(overlay_dir + "/overlay_" + name, trackingOverlay(frame.depth, model_depth));
    double range_mm = 0.0;
    saveRgbPng(overlay_dir + "/residual_" + name, signedResidualImage(frame.depth, model_depth, range_mm));
  }
  if (viewer != nullptr && !viewer_closed)
    viewer_closed = !viewer->show(record.frame, frame.depth, model_depth, record.estimated_camera_from_model,
                                  record.state, record.failure);
  return true;
}

} // namespace

int
main(int argc, char** argv)
{
  examples::CommandLine command_line(argc, argv, "pcl_cad_track");
  if (command_line.helpRequested()) {
    printHelp(argv[0]);
    return 0;
  }
  try {
    // Every option is read before anything is opened, so that a typo costs no time.
    std::string method = "model", spec = "castle-simu", initial_pose_text, out_dir;
    command_line.choice("-method", method, {"model", "frame_to_frame"});
    command_line.text("-sequence", spec, "castle-simu, castel, a sequence folder, FILE.oni or openni2");
    std::string device_uri;
    if (command_line.text("-device", device_uri, "an OpenNI2 device URI")) {
      if (command_line.given("-sequence"))
        command_line.fail("-device names the camera to track live; -sequence names another source");
      spec = "openni2:" + device_uri;
    }
    const std::vector<std::string> part_specs = command_line.texts("-model", "a CAD model part (see -h)");
    const examples::IntrinsicsArguments intrinsics_arguments = examples::readIntrinsicsArguments(command_line, false);
    const bool initial_pose_given =
        command_line.text("-initial_pose", initial_pose_text, "camera_from_model, 16 or 6 comma-separated numbers");

    TrackerOptions options;
    // disableRobustnessMeasures first: the options below override what it sets.
    if (command_line.flag("-before_robustness"))
      disableRobustnessMeasures(options);
    command_line.list("-iterations", options.iterations_per_level,
                      examples::ListShape::exactly(3, "counts", "coarsest first (the 3 pyramid levels)"),
                      examples::Quantity{"ICP iterations", "10"}.atLeast(0));
    command_line.value("-max_distance", options.max_distance_m, examples::Quantity{"metres", "0.05"}.above(0));
    command_line.value("-max_angle", options.max_angle_deg, examples::Quantity{"degrees", "20"}.above(0).atMost(180));
    command_line.value("-min_model_inliers", options.min_model_inlier_ratio,
                       examples::Quantity{"a fraction of the model's visible surface", "0.3"}.atLeast(0).atMost(1));
    command_line.value("-median_factor", options.median_rejection_factor,
                       examples::Quantity{"a factor of the median pair distance", "3"}.atLeast(0));
    options.raw_filter.bilateral = command_line.flag("-bilateral");
    command_line.value("-raw_normal_smoothing", options.raw_normal_smoothing_px,
                       examples::Quantity{"a box radius in pixels", "2"}.atLeast(0).atMost(64));
    command_line.list("-windows", options.search_radius_px_per_level,
                      examples::ListShape::exactly(3, "radii", "coarsest first (the 3 pyramid levels)"),
                      examples::Quantity{"a window radius in pixels", "10"}.atLeast(0).atMost(16));
    if (command_line.flag("-no_hold"))
      options.hold_unconstrained_directions = false;
    command_line.value("-free_space", options.max_free_space_violation_ratio,
                       examples::Quantity{"a fraction of the raw points on the model", "0.05"}.atLeast(0).atMost(1));
    options.tukey_weighting = !command_line.flag("-least_squares");
    options.raw_filter.undistort = command_line.flag("-undistort");
    std::string renderer_name = toString(options.renderer_backend);
    command_line.choice("-renderer", renderer_name, {"vtk", "software"});
    options.renderer_backend = parseDepthRendererBackend(renderer_name);
    command_line.value("-threads", options.num_threads, examples::Quantity{"the number of threads", "2"}.atLeast(1));
    const bool resets_enabled = !command_line.flag("-no_reset");
    const bool corrected_ground_truth = command_line.flag("-corrected_gt");
    int frames_asked = 0;
    const bool frames_given =
        command_line.value("-frames", frames_asked, examples::Quantity{"the number of frames", "10"}.atLeast(1));
    command_line.text("-out", out_dir, "an output folder");
    const HistogramBinning histogram_binning =
        command_line.flag("-paper_histograms") ? HistogramBinning::paper : HistogramBinning::from_data;
    std::string overlay_dir;
    command_line.text("-overlay", overlay_dir, "a folder for the per-frame overlay images");
    const bool view = command_line.flag("-view");
    const bool view_paused = command_line.flag("-view_paused");
    std::string view_screenshot_dir;
    command_line.text("-view_screenshots", view_screenshot_dir, "a folder for the viewer's screenshots");
    if ((view_paused || !view_screenshot_dir.empty()) && !view)
      throw examples::UsageError(std::string(view_paused ? "-view_paused" : "-view_screenshots") +
                                 " needs -view (the viewer window)");

    // By default the model-based tracker needs no prior: the first pose comes from GlobalPoseSearch (unless the user
    // gives -initial_pose), and the same search runs on every frame the tracker is lost on (automatic recovery).
    // -no_auto_init keeps the program as it was before the search: the dataset's or the user's pose, no search.
    const bool no_auto_init = command_line.flag("-no_auto_init");
    const bool no_relocalize = command_line.flag("-no_relocalize");
    const bool relocalize_asked = command_line.flag("-relocalize");
    if (command_line.flag("-auto_init"))
      command_line.fail("-auto_init is the default now (and -no_auto_init turns it off)");
    // 2: pcl_cad_benchmark_loss's recall of lost frames 0.95 on Target 1 (0.86 with 5, 1.00 with 1), at the cost of a
    // search every second frame of a long uncertain run (the cube's).
    int relocalize_after_uncertain_frames = 2;
    const bool uncertain_given =
        command_line.value("-relocalize_uncertain", relocalize_after_uncertain_frames,
                           examples::Quantity{"the number of consecutive uncertain frames", "2"}.atLeast(0));
    command_line.finish();

    // Options that the chosen mode would not use are refused rather than dropped.
    const bool search_possible = method == "model";
    if (relocalize_asked && !search_possible)
      command_line.fail("-relocalize needs -method model (the search needs the model)");
    if (relocalize_asked && no_relocalize)
      command_line.fail("-relocalize and -no_relocalize contradict each other");
    const bool relocalize = search_possible && !no_relocalize && (!no_auto_init || relocalize_asked);
    if (uncertain_given && !relocalize)
      command_line.fail(std::string("-relocalize_uncertain needs relocalization, which ") +
                        (!search_possible ? "-method frame_to_frame does not have"
                         : no_relocalize  ? "-no_relocalize turns off"
                                          : "-no_auto_init turns off (add -relocalize to keep it)"));
    if (command_line.given("-free_space") && !search_possible)
      command_line.fail("-free_space applies to -method model only (the free-space test compares the raw points "
                        "with the rendered model)");
    const bool auto_init = search_possible && !no_auto_init && !initial_pose_given;
    Eigen::Isometry3d initial_pose = Eigen::Isometry3d::Identity();
    if (initial_pose_given)
      initial_pose = command_line.usage([&] { return parsePoseText(initial_pose_text, "-initial_pose"); });
    std::vector<CadModelPart> parts;
    for (const std::string& part_spec : part_specs)
      parts.push_back(command_line.usage([&] { return parseCadModelPart(part_spec); }));

    const std::unique_ptr<DepthSequence> sequence = examples::openSequenceWithIntrinsics(spec, intrinsics_arguments);
    if (corrected_ground_truth && !sequence->hasGroundTruth())
      command_line.fail("-corrected_gt needs ground truth, and " + sequence->name() + " has none");
    if (frames_given && frames_asked > sequence->size())
      command_line.fail("-frames " + std::to_string(frames_asked) + ": " + sequence->name() + " has " +
                        std::to_string(sequence->size()) + " frames");
    if (options.raw_filter.undistort && sequence->intrinsics().distortion.isZero())
      command_line.fail("-undistort: the intrinsics of " + sequence->name() +
                        (intrinsics_arguments.given() ? " (" + intrinsics_arguments.source() + ")" : "") +
                        " have no lens distortion to remove");
    const int num_frames = frames_given ? frames_asked : sequence->size();
    // A live camera has no length: it runs until -frames, or until it stops delivering (EndOfSequence).
    const bool live = liveCameraCounts(*sequence).has_value();
    if (out_dir.empty())
      out_dir = "out/track_" + sequence->name() + (method == "model" ? "" : "_" + method);
    if (!boost::filesystem::is_directory(out_dir))
      boost::filesystem::create_directories(out_dir);

    if (parts.empty())
      parts = sequence->modelParts();
    if (parts.empty())
      command_line.fail("no -model given and " + sequence->name() + " has no known model (see -h)");
    const TriangleMesh model = loadCadModel(parts);

    if (!initial_pose_given && !auto_init) {
      if (!sequence->initialCameraFromModel())
        command_line.fail("no -initial_pose given and " + sequence->name() + " has no known initial pose" +
                          std::string(search_possible ? " (drop -no_auto_init to search for it)" : ""));
      initial_pose = *sequence->initialCameraFromModel();
    }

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
      evaluation_options.relocalize_after_uncertain_frames = relocalize_after_uncertain_frames;
    }
    std::optional<ProgressBar> progress;
    if (!live || frames_given)
      progress.emplace("tracking " + sequence->name(), num_frames);
    auto last_live_status = std::chrono::steady_clock::now();
    if (!overlay_dir.empty() && !boost::filesystem::is_directory(overlay_dir))
      boost::filesystem::create_directories(overlay_dir);
    std::unique_ptr<TrackingViewer> viewer;
    if (view) {
      if (!view_screenshot_dir.empty() && !boost::filesystem::is_directory(view_screenshot_dir))
        boost::filesystem::create_directories(view_screenshot_dir);
      TrackingViewerOptions viewer_options;
      viewer_options.screenshot_dir = view_screenshot_dir;
      viewer_options.start_paused = view_paused;
      viewer_options.max_distance_m = options.max_distance_m;
      viewer = std::make_unique<TrackingViewer>(model, intrinsics, viewer_options);
    }
    int overlays_written = 0;
    bool viewer_closed = false;
    // Every frame's results leave memory as soon as it is evaluated: the trajectory and frames.csv are written as the
    // run goes (also kept, up to the last frame, if it is interrupted), the summary's values go to a scratch file.
    // Only -corrected_gt keeps the tracked pose pairs, which its alignment needs all at once (256 bytes per frame).
    evaluation_options.keep_per_frame_records = false;
    std::ofstream trajectory(out_dir + "/trajectory_tum.txt");
    trajectory << "# timestamp tx ty tz qx qy qz qw (model_from_camera, metres), pcl_cad_track "
               << (method == "model" ? "" : "-method " + method + " ") << "on " << sequence->name() << '\n';
    std::ofstream frames_csv(out_dir + "/frames.csv");
    writeFramesCsvHeader(frames_csv);
    if (!trajectory || !frames_csv)
      throw std::runtime_error("cannot write to " + out_dir);
    // Where there is ground truth, the object-pose metrics too: ADD and ADD-S on points sampled uniformly by area, and
    // the four-point reprojection criterion (evaluation/object_pose_metrics.h).
    std::optional<ModelPoints> model_points;
    std::optional<FourPointReprojection> four_points;
    if (sequence->hasGroundTruth()) {
      model_points.emplace(model, kModelPointCount, 0);
      four_points.emplace(model, intrinsics);
      evaluation_options.model_points = &*model_points;
      evaluation_options.four_point_reference = &*four_points;
    }
    SummaryRows rows;
    std::vector<Eigen::Isometry3d> tracked_estimates, tracked_ground_truths; // -corrected_gt only
    evaluation_options.on_frame = [&](const FrameEvaluation& record) {
      if (record.has_estimate) // frames before an automatic initialization found a pose have none
        writeTumPose(trajectory, record.timestamp_s, record.estimated_camera_from_model);
      writeFramesCsvLine(frames_csv, record);
      rows.append(record);
      if (corrected_ground_truth && record.tracked() && record.error && record.ground_truth_camera_from_model) {
        tracked_estimates.push_back(record.estimated_camera_from_model);
        tracked_ground_truths.push_back(*record.ground_truth_camera_from_model);
      }
      if (!record.tracked())
        pcl::console::print_warn("\nframe %d: tracking failure: %s\n", record.frame, record.failure.c_str());
      if ((!overlay_dir.empty() || viewer) && record.has_estimate) {
        const bool closed_before = viewer_closed;
        const bool shown = showFrame(overlay_dir, viewer.get(), *sequence, record, *renderer, viewer_closed);
        overlays_written += shown && !overlay_dir.empty() ? 1 : 0;
        if (viewer_closed && !closed_before)
          pcl::console::print_info("\nviewer closed at frame %d; tracking goes on to the end\n", record.frame);
      }
      if (progress) {
        progress->update(record.frame + 1);
      } else if (std::chrono::steady_clock::now() - last_live_status > std::chrono::seconds(1)) {
        last_live_status = std::chrono::steady_clock::now();
        const LiveCameraCounts counts = *liveCameraCounts(*sequence);
        std::fprintf(stderr, "\rlive %s: %d frames tracked, %d dropped, %s   ", sequence->name().c_str(),
                     counts.taken_frames, counts.dropped_frames, trackingStateName(record.state));
      }
    };
    const TrackingEvaluation evaluation =
        evaluateTracking(*sequence, *tracker, *renderer, initial_pose, evaluation_options);
    if (progress)
      progress->finish();
    else
      std::fprintf(stderr, "\n"); // ends the live status line
    // What was evaluated: all num_frames, or fewer when a live camera stopped first.
    const int evaluated_frames = evaluation.num_evaluated_frames;
    trajectory.close();
    frames_csv.close();
    std::vector<std::string> written = {"trajectory_tum.txt"};
    if (sequence->hasGroundTruth()) {
      // The same frames' ground truth in the same convention, so that evo_ape compares the two files directly.
      std::ofstream ground_truth(out_dir + "/ground_truth_tum.txt");
      ground_truth << "# timestamp tx ty tz qx qy qz qw (model_from_camera, metres), ground truth of "
                   << sequence->name() << '\n';
      for (int i = 0; i < num_frames; ++i) {
        const SequenceFrame header = sequence->frameHeader(i);
        if (header.ground_truth_camera_from_model)
          writeTumPose(ground_truth, header.timestamp_s, *header.ground_truth_camera_from_model);
      }
      written.push_back("ground_truth_tum.txt");
    }
    written.push_back("frames.csv");

    // The summary's series, read back from the scratch file as the evaluation would have kept them: the errors of the
    // frames with ground truth, metric B of the frames with depth, the stage times of the tracked frames.
    using Row = SummaryRow;
    const auto error_column = [&rows](double Row::*member) {
      return rows.column([member](const Row& row) {
        return row.has_error ? std::optional<double>(row.*member) : std::nullopt;
      });
    };
    const std::vector<double> translation_mm = error_column(&Row::translation_mm);
    const DifferenceHistogram& all_a = evaluation.metric_a;
    const DifferenceHistogram& all_b = evaluation.metric_b;
    double b_median_max_mm = -1.0; // -1: no frame had metric B
    rows.forEach([&](const Row& row) {
      if (!std::isnan(row.metric_b_median_mm))
        b_median_max_mm = std::max(b_median_max_mm, row.metric_b_median_mm);
    });
    const auto time_column = [&rows](double Row::*member) {
      return rows.column(
          [member](const Row& row) { return row.tracked ? std::optional<double>(row.*member) : std::nullopt; });
    };
    const std::vector<double> render_ms = time_column(&Row::render_ms), raw_ms = time_column(&Row::raw_ms),
                              rendered_ms = time_column(&Row::rendered_ms), update_ms = time_column(&Row::update_ms),
                              total_ms = time_column(&Row::total_ms);

    // Summary in the papers' terms.
    std::printf("\npcl_cad_track: %s, method %s, %d frames, %zu triangles, iterations", sequence->name().c_str(),
                evaluation.method.c_str(), evaluated_frames, model.numTriangles());
    for (const int n : options.iterations_per_level)
      std::printf(" %d", n);
    std::printf(", rejection %.0f mm / %.0f deg, %s%s%s, %s renderer, %d thread(s)\n", options.max_distance_m * 1e3,
                options.max_angle_deg, options.tukey_weighting ? "Tukey-weighted" : "least squares",
                options.raw_filter.bilateral ? ", bilateral" : "", options.raw_filter.undistort ? ", undistort" : "",
                toString(options.renderer_backend).c_str(),
                options.num_threads > 0 ? options.num_threads : parallelThreads());
    if (intrinsics_arguments.given())
      std::printf("intrinsics from %s: fx %.6g, fy %.6g, cx %.6g, cy %.6g, %d x %d\n",
                  intrinsics_arguments.source().c_str(), intrinsics.fx, intrinsics.fy, intrinsics.cx, intrinsics.cy,
                  intrinsics.width, intrinsics.height);
    std::printf("frames tracked: %d of %d, failures: %d, resets (20 cm / 10 deg): %d\n",
                evaluated_frames - evaluation.num_failed_frames, evaluated_frames, evaluation.num_failed_frames,
                evaluation.num_resets);
    if (live) {
      // Real time: the frames the camera delivered while the tracker was busy are gone, and said so.
      const LiveCameraCounts counts = *liveCameraCounts(*sequence);
      const long long delivered = counts.taken_frames > 0 ? counts.last_device_index - counts.first_device_index + 1 : 0;
      std::printf("live camera: tracked %d of the %lld frames it delivered meanwhile (device frames %lld-%lld), "
                  "dropped %d (%.1f %%): %s\n",
                  counts.taken_frames, delivered, counts.first_device_index, counts.last_device_index,
                  counts.dropped_frames, delivered > 0 ? 100.0 * counts.dropped_frames / delivered : 0.0,
                  evaluation.end_of_sequence.empty()
                      ? ("stopped after -frames " + std::to_string(num_frames)).c_str()
                      : evaluation.end_of_sequence.c_str());
    }
    const std::array<int, 3>& state_counts = evaluation.num_frames_in_state;
    std::string relocalization;
    if (relocalize)
      relocalization = "; relocalized (GlobalPoseSearch, no ground truth) on " +
                       std::to_string(evaluation.num_relocalized_frames) + " frame(s)";
    if (auto_init)
      relocalization += evaluation.first_relocalized_frame < 0
                            ? ", never initialized"
                            : ", initialized on frame " + std::to_string(evaluation.first_relocalized_frame);
    std::printf("states: tracking %d, uncertain %d, lost %d%s\n", state_counts[0], state_counts[1], state_counts[2],
                relocalization.c_str());
    // Errors that overflowed are left out of the statistics (and said so) rather than ending the run here.
    std::size_t non_finite_errors = 0;
    // The tracked frames with ground truth whose last step held directions (the evaluation's held-frame series).
    const auto held_column = [&rows](double Row::*member) {
      return rows.column([member](const Row& row) {
        const bool held = row.tracked && row.held_directions > 0 && row.has_error && !std::isnan(row.constrained_error_mm);
        return held ? std::optional<double>(row.*member) : std::nullopt;
      });
    };
    const std::vector<double> held_constrained_mm = held_column(&Row::constrained_error_mm);
    if (!held_constrained_mm.empty())
      std::printf("frames with held directions: %zu (error in the constrained directions %.2f mm mean, along the held "
                  "ones %.2f mm; frames.csv has them per frame)\n",
                  held_constrained_mm.size(), summarizeFinite(held_constrained_mm, non_finite_errors).mean_abs,
                  summarizeFinite(held_column(&Row::held_error_mm), non_finite_errors).mean_abs);
    if (!translation_mm.empty()) {
      const ErrorStatistics t = summarizeFinite(translation_mm, non_finite_errors),
                            c = summarizeFinite(error_column(&Row::camera_position_mm), non_finite_errors),
                            r = summarizeFinite(error_column(&Row::rotation_deg), non_finite_errors),
                            q = summarizeFinite(error_column(&Row::quaternion_deg), non_finite_errors);
      std::printf("%-44s %10s %10s %10s %10s\n", "error vs ground truth", "mean", "std", "median", "max");
      printStatisticsRow("translation ||tg - tc|| (mm)", t, 4);
      printStatisticsRow("camera position (mm)", c, 4);
      printStatisticsRow("rotation acos((tr(Rg Rc^T)-1)/2) (deg)", r, 5);
      printStatisticsRow("quaternion angle difference (deg)", q, 5);
      if (corrected_ground_truth && tracked_estimates.size() >= 3) {
        // The first paper's "corrected ground truth" (Section 4.1): the isometry that best maps the ground-truth
        // trajectory onto the estimated one, removing a constant calibration offset from the comparison.
        const Eigen::Isometry3d model_corrected_from_model =
            alignTrajectories(tracked_estimates, tracked_ground_truths);
        const std::vector<Eigen::Isometry3d> corrected =
            correctGroundTruth(tracked_ground_truths, model_corrected_from_model);
        std::vector<double> corrected_mm;
        for (std::size_t k = 0; k < corrected.size(); ++k)
          corrected_mm.push_back(computePoseError(corrected[k], tracked_estimates[k]).camera_position_m *
                                 1e3);
        // Only positions: camera centres alone leave the isometry's rotation weakly determined on a short, nearly
        // straight trajectory (0.18 deg off on Castle-simu), which would swamp the rotation errors it is meant to
        // clean.
        printStatisticsRow("camera position, corrected GT (mm)", summarizeFinite(corrected_mm, non_finite_errors), 4);
      }
      if (non_finite_errors > 0)
        std::printf("(%zu error values that are not finite numbers are left out of these statistics)\n",
                    non_finite_errors);
      std::printf("metric A (GT render - estimate render): coarse outliers %.3f %%, median |d| %.4f mm\n",
                  100.0 * all_a.coarse_outlier_ratio, all_a.median_abs_m * 1e3);
    }
    if (b_median_max_mm >= 0.0) {
      std::printf("metric B (estimate render - raw): coarse outliers %.3f %%, median |d| %.4f mm overall, per-frame "
                  "median |d| max %.4f mm\n",
                  100.0 * all_b.coarse_outlier_ratio, all_b.median_abs_m * 1e3, b_median_max_mm);
    }
    if (evaluation.add_curve.count() > 0)
      printObjectPoseAndTrajectoryErrors(evaluation, *model_points, *four_points, rows, evaluated_frames);
    if (!total_ms.empty())
      std::printf("time per frame, median ms (%zu tracked frames): render %.2f, raw preprocessing %.2f, rendered "
                  "preprocessing %.2f, pose update %.2f, total %.2f\n",
                  total_ms.size(), median(render_ms), median(raw_ms), median(rendered_ms), median(update_ms),
                  median(total_ms));
    const Eigen::Isometry3d& final_pose = evaluation.final_camera_from_model;
    const Eigen::AngleAxisd final_rotation(final_pose.linear());
    const Eigen::Vector3d final_axis_angle = final_rotation.axis() * final_rotation.angle();
    const bool any_estimate = evaluation.num_frames_with_estimate > 0;
    if (any_estimate)
      std::printf("final camera_from_model: translation (%.5f, %.5f, %.5f) m, axis-angle (%.5f, %.5f, %.5f) rad\n",
                  final_pose.translation().x(), final_pose.translation().y(), final_pose.translation().z(),
                  final_axis_angle.x(), final_axis_angle.y(), final_axis_angle.z());
    else
      std::printf("final camera_from_model: none (the search verified no pose on any frame; give -initial_pose, or "
                  "-no_auto_init for the sequence's own)\n");

    // Plots for people.
    if (!translation_mm.empty()) {
      // One value per sequence frame (NaN where there is no error: no ground truth, not read, not initialized), so
      // that the x axis and the reset lines are the sequence's frame numbers.
      std::vector<double> translation_per_frame_mm = rows.column([](const Row& row) {
        return std::optional<double>(row.has_error ? row.translation_mm : std::nan(""));
      });
      std::vector<double> rotation_per_frame_deg = rows.column([](const Row& row) {
        return std::optional<double>(row.has_error ? row.rotation_deg : std::nan(""));
      });
      std::vector<int> reset_frames;
      rows.forEach([&](const Row& row) {
        if (row.reset)
          reset_frames.push_back(row.frame);
      });
      // A non-finite error is a gap like a frame without one; a plot needs one finite value in each series.
      translation_per_frame_mm = finiteOrGap(std::move(translation_per_frame_mm));
      rotation_per_frame_deg = finiteOrGap(std::move(rotation_per_frame_deg));
      const auto has_finite = [](const std::vector<double>& values) {
        return std::any_of(values.begin(), values.end(), [](double value) { return std::isfinite(value); });
      };
      if (has_finite(translation_per_frame_mm) && has_finite(rotation_per_frame_deg)) {
        plotErrorsPerFrame(out_dir + "/errors.png", translation_per_frame_mm, rotation_per_frame_deg,
                           reset_frames,
                           "pcl_cad_track " + (method == "model" ? "" : "-method " + method + " ") + "on " +
                               sequence->name() + ": error vs ground truth (translation ||tg - tc||)");
        written.push_back("errors.png");
      } else {
        pcl::console::print_warn("errors.png not written: no error value is a finite number\n");
      }
      if (evaluation.add_curve.count() > 0) {
        // The accuracy-threshold curves whose areas are the AUCs of the summary (0 to 10 cm).
        std::vector<double> threshold_mm;
        std::vector<std::vector<double>> accuracy(2);
        for (const AccuracyCurvePoint& point : evaluation.add_curve.curve()) {
          threshold_mm.push_back(point.threshold_m * 1e3);
          accuracy[0].push_back(point.accuracy);
        }
        for (const AccuracyCurvePoint& point : evaluation.adds_curve.curve())
          accuracy[1].push_back(point.accuracy);
        plotCurves(out_dir + "/add_accuracy.png", threshold_mm, accuracy, {"ADD", "ADD-S"}, "threshold (mm)",
                   "frames with error below the threshold (ratio)",
                   "pcl_cad_track on " + sequence->name() + ": ADD / ADD-S accuracy-threshold curves (AUC " +
                       fixed(evaluation.add_curve.auc(), 3) + " / " + fixed(evaluation.adds_curve.auc(), 3) + ")");
        written.push_back("add_accuracy.png");
      }
      plotHistogram(out_dir + "/metric_a.png", all_a, "Metric A: depth at ground truth - depth at estimate",
                    histogram_binning);
      written.push_back("metric_a.png");
    }
    if (all_b.pixels > 0) {
      plotHistogram(out_dir + "/metric_b.png", all_b, "Metric B: depth at estimate - raw depth", histogram_binning);
      written.push_back("metric_b.png");
    }
    if (!total_ms.empty()) {
      // Against the sequence's frame numbers: frames the tracker did not use leave gaps.
      std::vector<double> frame_numbers;
      std::vector<std::vector<double>> times(5);
      rows.forEach([&](const Row& row) {
        frame_numbers.push_back(row.frame);
        const double nan = std::nan("");
        times[0].push_back(row.tracked ? row.render_ms : nan);
        times[1].push_back(row.tracked ? row.raw_ms : nan);
        times[2].push_back(row.tracked ? row.rendered_ms : nan);
        times[3].push_back(row.tracked ? row.update_ms : nan);
        times[4].push_back(row.tracked ? row.total_ms : nan);
      });
      plotCurves(out_dir + "/times.png", frame_numbers, times,
                 {"render", "raw preprocessing", "rendered preprocessing", "pose update", "total"},
                 "frame number (sequence index)", "time (ms)", "pcl_cad_track stage times per frame");
      written.push_back("times.png");
    }
    std::string written_list;
    for (const std::string& name : written)
      if (boost::filesystem::exists(out_dir + "/" + name))
        written_list += (written_list.empty() ? "" : ", ") + name;
    std::printf("wrote %s/{%s}\n", out_dir.c_str(), written_list.c_str());
    if (!overlay_dir.empty())
      std::printf("wrote %d overlay_NNNNN.png and residual_NNNNN.png pairs to %s\n", overlays_written,
                  overlay_dir.c_str());
    if (viewer && !view_screenshot_dir.empty())
      std::printf("wrote %d view_NNNNN.png to %s\n", viewer->screenshotsWritten(), view_screenshot_dir.c_str());
    return 0;
  } catch (const examples::UsageError& error) {
    return command_line.reportUsageError(error);
  } catch (const std::exception& error) {
    print_error("%s\n", error.what());
    return 2;
  }
}
