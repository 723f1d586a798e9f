// Time per frame of MultiObjectTracker against CadModelTracker, side by side in one run (runs alternating), and each
// object's error: one object (Castle-simu's frames and model; castel's real SR300 frames) through both trackers, and a
// synthetic scene of three objects (a 30 cm box, a sphere in front of it, the Stanford bunny beside them, moving)
// tracked together and each alone. With -scene FOLDER (a TUM scene folder with objects.txt, as pcl_cad_simulate writes objects3): every
// object tracked together on the raw frames against the same object tracked alone on frames whose other objects'
// pixels the ground truth masks out (the ideal segmentation), by ADD-S, and the frames reported tracking while wrong.
// Prints tables; asserts nothing.
//   pcl_cad_benchmark_multi_object [-runs N (default 5)] [-threads N] [-renderer software|vtk] [-scene FOLDER]

#include "benchmark_support.h"
#include "command_line.h"
#include "wrong_pose.h"

#include <pcl/cad_tracking/common/pose_math.h>
#include <pcl/cad_tracking/evaluation/object_pose_metrics.h>
#include <pcl/cad_tracking/io/depth_sequence.h>
#include <pcl/cad_tracking/io/visp_castle_simu.h>
#include <pcl/cad_tracking/model/cad_model_io.h>
#include <pcl/cad_tracking/model/mesh_primitives.h>
#include <pcl/cad_tracking/renderer/depth_renderer.h>
#include <pcl/cad_tracking/simulation/benchmark_sequences.h>
#include <pcl/cad_tracking/tracker/cad_model_tracker.h>
#include <pcl/cad_tracking/tracker/multi_object_tracker.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

using namespace pcl::cad_tracking;
using pcl::cad_tracking::benchmark::percentile;

namespace {

/** Frames with per-object ground truth, in memory. */
struct Scene
{
  std::string name;
  CameraIntrinsics intrinsics;
  std::vector<MultiObjectTracker::Object> objects;
  std::vector<DepthFrame> frames;
  std::vector<std::vector<Eigen::Isometry3d>> truth; // [frame][object]
  bool truth_per_frame = true; // false: truth[0] is the known start, the later entries copies of it (castel)
};

Scene
castleSimu()
{
  const std::unique_ptr<DepthSequence> sequence = openCastleSimuSequence();
  Scene scene;
  scene.name = "Castle-simu";
  scene.intrinsics = sequence->intrinsics();
  scene.objects.push_back({"castle", loadCadModel(sequence->modelParts())});
  for (int i = 0; i < sequence->size(); ++i) {
    SequenceFrame frame = sequence->frame(i);
    scene.frames.push_back(std::move(frame.depth));
    scene.truth.push_back({*frame.ground_truth_camera_from_model});
  }
  return scene;
}

/** castel's 30 real SR300 frames from ViSP's initial pose (no ground truth after frame 0). */
Scene
castel()
{
  const std::unique_ptr<DepthSequence> sequence = openDepthSequence("castel");
  Scene scene;
  scene.name = "castel";
  scene.intrinsics = sequence->intrinsics();
  scene.objects.push_back({"castle", loadCadModel(sequence->modelParts())});
  scene.truth_per_frame = false;
  for (int i = 0; i < sequence->size(); ++i) {
    SequenceFrame frame = sequence->frame(i);
    scene.frames.push_back(std::move(frame.depth));
    scene.truth.push_back({*sequence->initialCameraFromModel()});
  }
  return scene;
}

Eigen::Isometry3d
poseAt(const Eigen::Vector3d& translation_m, double yaw_rad, double pitch_rad)
{
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = (Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitY()) *
                   Eigen::AngleAxisd(pitch_rad, Eigen::Vector3d::UnitX()))
                      .toRotationMatrix();
  pose.translation() = translation_m;
  return pose;
}

/** The box, a 6 cm sphere passing in front of it and the bunny (scaled to about 15 cm) beside them, 40 frames, exact
 * depth from the software renderer. */
Scene
threeObjects()
{
  Scene scene;
  scene.name = "box, sphere, bunny";
  scene.intrinsics = benchmark::vgaIntrinsics();
  scene.objects.push_back({"box", makeBoxMesh(Eigen::Vector3d(-0.15, -0.15, -0.05), Eigen::Vector3d(0.15, 0.15, 0.05))});
  scene.objects.push_back({"sphere", makeSphereMesh(0.06, 24, 48)});
  // The npm bunny is y-up and about 9.65 units tall: scaled to 15 cm, standing on its base.
  CadModelPart bunny_part;
  bunny_part.path = defaultBunnyModelPath();
  bunny_part.unit_scale_m_per_unit = 0.15 / 9.65;
  bunny_part.model_from_part.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();
  scene.objects.push_back({"bunny", loadCadModel(std::vector<CadModelPart>{bunny_part})});
  DepthRenderer renderer(DepthRendererBackend::SOFTWARE);
  renderer.setIntrinsics(scene.intrinsics);
  std::vector<TriangleMesh> meshes;
  for (const auto& object : scene.objects)
    meshes.push_back(object.model);
  renderer.setModels(meshes);
  ObjectIdImage ids;
  for (int f = 0; f < 40; ++f) {
    const Eigen::Isometry3d box = poseAt(Eigen::Vector3d(-0.05 + 0.001 * f, 0.0, 0.9), 0.5 + 0.003 * f, -0.4);
    const Eigen::Isometry3d sphere = box * Eigen::Translation3d(-0.1 + 0.005 * f, 0.0, -0.05 - 0.07);
    const Eigen::Isometry3d bunny = poseAt(Eigen::Vector3d(0.25, 0.05 - 0.001 * f, 0.8), 0.2 + 0.01 * f, 0.1);
    scene.truth.push_back({box, sphere, bunny});
    DepthFrame depth;
    renderer.render(scene.truth.back(), depth, ids);
    scene.frames.push_back(std::move(depth));
  }
  return scene;
}

struct Run
{
  std::vector<double> frame_ms;           // per frame: the track() call(s)
  std::vector<double> mean_error_mm;      // per object
  std::vector<int> tracking_frames;       // per object
  Eigen::Isometry3d final_pose = Eigen::Isometry3d::Identity(); // the first object's, after the last frame
};

double
translationErrorMm(const Eigen::Isometry3d& estimate, const Eigen::Isometry3d& truth)
{
  return (estimate.translation() - truth.translation()).norm() * 1e3;
}

/** MultiObjectTracker over `objects` (indices into the scene), from the first frame's truth. */
Run
runTogether(const Scene& scene, const std::vector<std::size_t>& objects, const TrackerOptions& options,
            bool support_plane = false)
{
  std::vector<MultiObjectTracker::Object> chosen;
  for (const std::size_t k : objects)
    chosen.push_back(scene.objects[k]);
  MultiObjectTracker tracker(chosen, scene.intrinsics, options);
  for (std::size_t i = 0; i < objects.size(); ++i)
    tracker.reset(i, scene.truth[0][objects[i]]);
  if (support_plane)
    tracker.findSupportPlane();
  Run run;
  run.mean_error_mm.assign(objects.size(), 0.0);
  run.tracking_frames.assign(objects.size(), 0);
  std::vector<TrackingReport> reports;
  for (std::size_t f = 1; f < scene.frames.size(); ++f) {
    const auto start = std::chrono::steady_clock::now();
    tracker.track(scene.frames[f], reports);
    run.frame_ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count());
    for (std::size_t i = 0; i < objects.size(); ++i) {
      run.mean_error_mm[i] += translationErrorMm(tracker.pose(i), scene.truth[f][objects[i]]);
      run.tracking_frames[i] += reports[i].state == TrackingState::tracking ? 1 : 0;
    }
  }
  for (double& error : run.mean_error_mm)
    error /= static_cast<double>(scene.frames.size() - 1);
  run.final_pose = tracker.pose(0);
  return run;
}

/** CadModelTracker on object `object` alone (the frames hold the others too). */
Run
runAlone(const Scene& scene, std::size_t object, const TrackerOptions& options)
{
  CadModelTracker tracker(scene.objects[object].model, scene.intrinsics, options);
  tracker.reset(scene.truth[0][object]);
  Run run;
  run.mean_error_mm.assign(1, 0.0);
  run.tracking_frames.assign(1, 0);
  TrackingReport report;
  for (std::size_t f = 1; f < scene.frames.size(); ++f) {
    const auto start = std::chrono::steady_clock::now();
    tracker.track(scene.frames[f], report);
    run.frame_ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count());
    run.mean_error_mm[0] += translationErrorMm(tracker.pose(), scene.truth[f][object]);
    run.tracking_frames[0] += report.state == TrackingState::tracking ? 1 : 0;
  }
  run.mean_error_mm[0] /= static_cast<double>(scene.frames.size() - 1);
  run.final_pose = tracker.pose();
  return run;
}

double
median(const std::vector<double>& values)
{
  return percentile(values, 0.5);
}

/** The median over runs of each run's median frame time. */
double
medianOfMedians(const std::vector<Run>& runs)
{
  std::vector<double> medians;
  for (const Run& run : runs)
    medians.push_back(median(run.frame_ms));
  return median(medians);
}

/** A TUM scene folder (objects.txt) in memory, with every object's ground truth, symmetry and ground-truth ids. */
struct SceneFolder
{
  Scene scene;
  std::vector<bool> symmetric;
  std::vector<ObjectIdImage> truth_ids; // per frame: which object's surface each pixel shows at the ground truth
  /** [frame][object]: the share of the object's pixels, rendered alone at the ground truth, on which the raw frame
   * shows it (the joint ground-truth render gives the pixel to it, and the raw depth lies within kVisibleDepthM +
   * 1 % of that depth): what the sensor sees of it, after the other objects, the occluder and the sensor's own edges
   * and holes. */
  std::vector<std::vector<double>> visible_fraction;
};

/** How far a raw depth may lie from the ground-truth render and still show that surface, metres (plus 1 % of the
 * depth): a Kinect's noise and quantization at a metre. */
constexpr float kVisibleDepthM = 0.01f;
/** An object is in view on a frame when the sensor sees at least this share of it (visible_fraction), and fully in
 * view from this share on; measured as a first full view, the start of an object searched for. */
constexpr double kInViewFraction = 0.3;
constexpr double kFullViewFraction = 0.7;

SceneFolder
loadSceneFolder(const std::string& folder)
{
  const std::unique_ptr<DepthSequence> sequence = openDepthSequence(folder);
  const std::vector<SceneObjectEntry> entries = sequence->sceneObjects();
  if (entries.empty())
    throw std::invalid_argument(folder + ": names no objects (" + tumSceneObjectsFileName() + ")");
  SceneFolder loaded;
  Scene& scene = loaded.scene;
  scene.name = sequence->name();
  scene.intrinsics = sequence->intrinsics();
  std::vector<TriangleMesh> meshes;
  for (const SceneObjectEntry& entry : entries) {
    scene.objects.push_back({entry.name, loadCadModel(std::vector<CadModelPart>{entry.model})});
    meshes.push_back(scene.objects.back().model);
    loaded.symmetric.push_back(entry.symmetric);
  }
  DepthRenderer renderer(DepthRendererBackend::SOFTWARE);
  renderer.setIntrinsics(scene.intrinsics);
  renderer.setModels(meshes);
  DepthFrame rendered, alone;
  std::vector<std::unique_ptr<DepthRenderer>> alone_renderers;
  for (const TriangleMesh& mesh : meshes) {
    alone_renderers.push_back(std::make_unique<DepthRenderer>(DepthRendererBackend::SOFTWARE));
    alone_renderers.back()->setIntrinsics(scene.intrinsics);
    alone_renderers.back()->setModel(mesh);
  }
  for (int i = 0; i < sequence->size(); ++i) {
    SequenceFrame frame = sequence->frame(i);
    if (!frame.ground_truth_camera_from_model)
      throw std::invalid_argument(frame.path + ": no ground truth for this frame");
    std::vector<Eigen::Isometry3d> truth;
    for (const SceneObjectEntry& entry : entries)
      truth.push_back(*frame.ground_truth_camera_from_model * entry.world_from_object);
    loaded.truth_ids.emplace_back();
    renderer.render(truth, rendered, loaded.truth_ids.back());
    std::vector<double> visible(entries.size(), 0.0);
    const std::vector<std::uint16_t>& ids = loaded.truth_ids.back().id;
    for (std::size_t k = 0; k < entries.size(); ++k) {
      alone_renderers[k]->render(truth[k], alone);
      std::size_t unoccluded = 0, seen = 0;
      for (std::size_t p = 0; p < ids.size(); ++p) {
        unoccluded += std::isfinite(alone.depth_m[p]) ? 1 : 0;
        if (ids[p] == k && std::abs(frame.depth.depth_m[p] - rendered.depth_m[p]) <=
                               kVisibleDepthM + 0.01f * rendered.depth_m[p])
          ++seen;
      }
      visible[k] = unoccluded > 0 ? static_cast<double>(seen) / static_cast<double>(unoccluded) : 0.0;
    }
    loaded.visible_fraction.push_back(visible);
    scene.truth.push_back(truth);
    scene.frames.push_back(std::move(frame.depth));
  }
  return loaded;
}

/** Object `object`'s frames with the other objects' pixels (by the ground truth's ids) missing. */
std::vector<DepthFrame>
idealSegmentation(const SceneFolder& loaded, std::size_t object)
{
  std::vector<DepthFrame> masked = loaded.scene.frames;
  for (std::size_t f = 0; f < masked.size(); ++f) {
    const std::vector<std::uint16_t>& ids = loaded.truth_ids[f].id;
    for (std::size_t i = 0; i < ids.size(); ++i)
      if (ids[i] != ObjectIdImage::kNone && ids[i] != object)
        masked[f].depth_m[i] = std::numeric_limits<float>::quiet_NaN();
  }
  return masked;
}

/** One object's figures over a run: ADD-S per frame (the pose after each frame), its states. */
struct ObjectScore
{
  std::vector<double> adds_mm;
  int tracking = 0, uncertain = 0, lost = 0;
  int tracking_while_wrong = 0; // reported tracking beyond 10 mm / 5 deg (ADD-S beyond 10 mm if symmetric)
  std::vector<TrackingState> states;
};

void
score(ObjectScore& object, const ModelPoints& points, bool symmetric, const Eigen::Isometry3d& truth,
      const Eigen::Isometry3d& estimate, TrackingState state)
{
  const double adds_mm = 1e3 * points.addS(truth, estimate);
  object.adds_mm.push_back(adds_mm);
  object.tracking += state == TrackingState::tracking ? 1 : 0;
  object.uncertain += state == TrackingState::uncertain ? 1 : 0;
  object.lost += state == TrackingState::lost ? 1 : 0;
  object.states.push_back(state);
  const PoseError error = computePoseError(truth, estimate);
  const bool wrong = examples::isWrongPose(1e3 * error.translation_m, error.rotation_deg, adds_mm, symmetric);
  object.tracking_while_wrong += wrong && state == TrackingState::tracking ? 1 : 0;
}

double
mean(const std::vector<double>& values)
{
  double sum = 0.0;
  for (const double value : values)
    sum += value;
  return values.empty() ? std::nan("") : sum / static_cast<double>(values.size());
}

/** The scene folder's table: together on the raw frames, each alone on its ideally segmented frames; and the time of
 * all objects together against the first alone (the same tracker, MultiObjectTracker). */
void
runSceneFolder(const std::string& folder, const TrackerOptions& options, int runs, bool support_plane,
               const std::string& csv_path)
{
  const SceneFolder loaded = loadSceneFolder(folder);
  const Scene& scene = loaded.scene;
  const std::size_t n = scene.objects.size();
  std::vector<ModelPoints> points;
  for (const auto& object : scene.objects)
    points.emplace_back(object.model, 2000, 0);

  std::vector<ObjectScore> together(n);
  {
    MultiObjectTracker tracker(scene.objects, scene.intrinsics, options);
    for (std::size_t k = 0; k < n; ++k)
      tracker.reset(k, scene.truth[0][k]);
    if (support_plane)
      tracker.findSupportPlane();
    std::vector<TrackingReport> reports;
    for (std::size_t f = 0; f < scene.frames.size(); ++f) {
      tracker.track(scene.frames[f], reports);
      for (std::size_t k = 0; k < n; ++k)
        score(together[k], points[k], loaded.symmetric[k], scene.truth[f][k], tracker.pose(k), reports[k].state);
    }
  }
  std::vector<ObjectScore> alone(n);
  for (std::size_t k = 0; k < n; ++k) {
    const std::vector<DepthFrame> masked = idealSegmentation(loaded, k);
    CadModelTracker tracker(scene.objects[k].model, scene.intrinsics, options);
    tracker.reset(scene.truth[0][k]);
    TrackingReport report;
    for (std::size_t f = 0; f < masked.size(); ++f) {
      tracker.track(masked[f], report);
      score(alone[k], points[k], loaded.symmetric[k], scene.truth[f][k], tracker.pose(), report.state);
    }
  }
  const int frames = static_cast<int>(scene.frames.size());
  std::printf("\n| %s, %d frames | ADD-S mean mm, together | alone, ideal segmentation | ratio | states together "
              "(tracking, uncertain, lost) | not lost together | reported tracking while wrong, together / alone "
              "|\n|---|---:|---:|---:|---|---:|---|\n",
              scene.name.c_str(), frames);
  for (std::size_t k = 0; k < n; ++k) {
    const double together_mm = mean(together[k].adds_mm), alone_mm = mean(alone[k].adds_mm);
    std::printf("| %s%s | %.3f | %.3f | %.2f | %d, %d, %d | %.1f %% | %d / %d |\n", scene.objects[k].name.c_str(),
                loaded.symmetric[k] ? " (symmetric)" : "", together_mm, alone_mm, together_mm / alone_mm,
                together[k].tracking, together[k].uncertain, together[k].lost,
                100.0 * (frames - together[k].lost) / frames, together[k].tracking_while_wrong,
                alone[k].tracking_while_wrong);
  }

  // What the sensor saw of each object, and the frames it was not lost on among those it was in view on.
  std::printf("\n| %s: what the sensor sees | frames in view (>= %.0f %% seen) | not lost on them, together | "
              "first frame >= %.0f %% seen |\n|---|---:|---:|---:|\n",
              scene.name.c_str(), 100.0 * kInViewFraction, 100.0 * kFullViewFraction);
  for (std::size_t k = 0; k < n; ++k) {
    int in_view = 0, in_view_not_lost = 0, first_full = -1;
    for (int f = 0; f < frames; ++f) {
      const double seen = loaded.visible_fraction[static_cast<std::size_t>(f)][k];
      if (seen >= kFullViewFraction && first_full < 0)
        first_full = f;
      if (seen < kInViewFraction)
        continue;
      ++in_view;
      in_view_not_lost += together[k].states[static_cast<std::size_t>(f)] != TrackingState::lost ? 1 : 0;
    }
    std::printf("| %s | %d | %.1f %% | %d |\n", scene.objects[k].name.c_str(), in_view,
                in_view > 0 ? 100.0 * in_view_not_lost / in_view : 0.0, first_full);
  }
  if (!csv_path.empty()) {
    std::FILE* csv = std::fopen(csv_path.c_str(), "w");
    if (csv == nullptr)
      throw std::runtime_error("cannot write " + csv_path);
    {
      std::fprintf(csv, "frame");
      for (std::size_t k = 0; k < n; ++k)
        std::fprintf(csv, ",%s_seen,%s_state", scene.objects[k].name.c_str(), scene.objects[k].name.c_str());
      std::fprintf(csv, "\n");
      for (int f = 0; f < frames; ++f) {
        std::fprintf(csv, "%d", f);
        for (std::size_t k = 0; k < n; ++k)
          std::fprintf(csv, ",%.3f,%s", loaded.visible_fraction[static_cast<std::size_t>(f)][k],
                       trackingStateName(together[k].states[static_cast<std::size_t>(f)]));
        std::fprintf(csv, "\n");
      }
      std::fclose(csv);
    }
  }

  // Cost: all objects together against the first one alone through the same tracker, runs alternating.
  std::vector<std::size_t> all(n);
  for (std::size_t k = 0; k < n; ++k)
    all[k] = k;
  std::vector<Run> one_runs, all_runs;
  for (int r = 0; r < runs; ++r) {
    one_runs.push_back(runTogether(scene, {0}, options, support_plane));
    all_runs.push_back(runTogether(scene, all, options, support_plane));
  }
  std::printf("time per frame, median of %d runs' medians: %zu objects %.2f ms, %s alone %.2f ms, ratio %.3f\n", runs,
              n, medianOfMedians(all_runs), scene.objects[0].name.c_str(), medianOfMedians(one_runs),
              medianOfMedians(all_runs) / medianOfMedians(one_runs));
}

} // namespace

int
main(int argc, char** argv)
{
  examples::CommandLine command_line(argc, argv, "pcl_cad_benchmark_multi_object");
  if (command_line.helpRequested()) {
    std::printf("Time per frame of MultiObjectTracker against CadModelTracker (Castle-simu and castel, one object)\n"
                "and of three objects tracked together against one and each alone (a synthetic scene), with each\n"
                "object's error.\n"
                "With -scene FOLDER (a TUM folder with objects.txt, e.g. pcl_cad_simulate -sequences objects3): each\n"
                "object tracked together against alone on frames the ground truth segments ideally, by ADD-S.\n"
                "Usage: %s [-runs N (default 5)] [-threads N] [-renderer software|vtk (default software)]\n"
                "       [-scene FOLDER [-support_plane] [-csv FILE]]\n"
                "-support_plane: the objects together also with the support plane (MultiObjectTracker::\n"
                "findSupportPlane() on the first frame), rendered with them. -csv FILE: per frame, the share of\n"
                "each object the sensor sees (against its render alone at the ground truth) and its state.\n"
                "Unknown options, stray arguments and values that are not numbers are refused (exit 2).\n",
                argv[0]);
    return 0;
  }
  int runs = 5, threads = 0;
  std::string renderer_name = "software";
  std::string scene_folder;
  bool support_plane = false;
  std::string csv_path;
  try {
    command_line.text("-scene", scene_folder, "a TUM scene folder with objects.txt");
    command_line.value("-runs", runs, examples::Quantity{"the number of runs", "5"}.atLeast(1));
    command_line.value("-threads", threads, examples::Quantity{"the number of threads", "2"}.atLeast(1));
    command_line.choice("-renderer", renderer_name, {"software", "vtk"});
    support_plane = command_line.flag("-support_plane");
    command_line.text("-csv", csv_path, "a file for the per-frame share of each object the sensor sees");
    command_line.finish();
    if ((support_plane || !csv_path.empty()) && scene_folder.empty())
      command_line.fail(std::string(support_plane ? "-support_plane" : "-csv") + " needs -scene FOLDER");
  } catch (const examples::UsageError& error) {
    return command_line.reportUsageError(error);
  }
  TrackerOptions options;
  options.renderer_backend = parseDepthRendererBackend(renderer_name);
  options.num_threads = threads;
  std::printf("machine: %s; renderer %s; %d runs each, alternating\n", benchmark::cpuModel().c_str(),
              renderer_name.c_str(), runs);
  if (!scene_folder.empty()) {
    try {
      runSceneFolder(scene_folder, options, runs, support_plane, csv_path);
    } catch (const std::exception& error) { // a folder that is not a scene, a file that cannot be read: in words
      std::fprintf(stderr, "pcl_cad_benchmark_multi_object: %s\n", error.what());
      return 2;
    }
    return 0;
  }

  // One object through both trackers: the new path must cost no more than CadModelTracker (issue 26).
  for (const Scene& one : {castleSimu(), castel()}) {
    std::vector<Run> alone_runs, together_runs;
    for (int r = 0; r < runs; ++r) {
      alone_runs.push_back(runAlone(one, 0, options));
      together_runs.push_back(runTogether(one, {0}, options));
    }
    const char* error_column = one.truth_per_frame ? "mean error mm" : "final pose, mm from CadModelTracker's";
    std::printf("\n| %s, one object | median ms/frame | %s | tracking frames |\n|---|---:|---:|---:|\n",
                one.name.c_str(), error_column);
    const double apart_mm = 1e3 * (together_runs[0].final_pose.translation() -
                                   alone_runs[0].final_pose.translation()).norm();
    std::printf("| CadModelTracker | %.2f | %.4f | %d |\n", medianOfMedians(alone_runs),
                one.truth_per_frame ? alone_runs[0].mean_error_mm[0] : 0.0, alone_runs[0].tracking_frames[0]);
    std::printf("| MultiObjectTracker | %.2f | %.4f | %d |\n", medianOfMedians(together_runs),
                one.truth_per_frame ? together_runs[0].mean_error_mm[0] : apart_mm,
                together_runs[0].tracking_frames[0]);
    std::printf("ratio MultiObjectTracker / CadModelTracker: %.3f\n",
                medianOfMedians(together_runs) / medianOfMedians(alone_runs));
  }

  const Scene three = threeObjects();
  std::vector<Run> one_runs, three_runs;
  std::vector<std::vector<Run>> alone(3);
  for (int r = 0; r < runs; ++r) {
    one_runs.push_back(runTogether(three, {0}, options));
    three_runs.push_back(runTogether(three, {0, 1, 2}, options));
    for (std::size_t k = 0; k < 3; ++k)
      alone[k].push_back(runAlone(three, k, options));
  }
  std::printf("\n| %s, %zu frames | median ms/frame | box error mm | sphere error mm | bunny error mm | tracking "
              "frames (box, sphere, bunny) |\n|---|---:|---:|---:|---:|---|\n",
              three.name.c_str(), three.frames.size() - 1);
  const Run& t = three_runs[0];
  std::printf("| MultiObjectTracker, all three | %.2f | %.4f | %.4f | %.4f | %d, %d, %d |\n",
              medianOfMedians(three_runs), t.mean_error_mm[0], t.mean_error_mm[1], t.mean_error_mm[2],
              t.tracking_frames[0], t.tracking_frames[1], t.tracking_frames[2]);
  std::printf("| MultiObjectTracker, the box only | %.2f | %.4f | - | - | %d |\n", medianOfMedians(one_runs),
              one_runs[0].mean_error_mm[0], one_runs[0].tracking_frames[0]);
  const char* names[3] = {"box", "sphere", "bunny"};
  double alone_sum_ms = 0.0;
  for (std::size_t k = 0; k < 3; ++k) {
    alone_sum_ms += medianOfMedians(alone[k]);
    std::printf("| CadModelTracker, the %s alone | %.2f | %s%.4f%s | %d |\n", names[k], medianOfMedians(alone[k]),
                k == 0 ? "" : (k == 1 ? "- | " : "- | - | "), alone[k][0].mean_error_mm[0],
                k == 0 ? " | - | -" : (k == 1 ? " | -" : ""), alone[k][0].tracking_frames[0]);
  }
  std::printf("three objects / one (MultiObjectTracker): %.3f; three CadModelTrackers, one per object: %.2f ms\n",
              medianOfMedians(three_runs) / medianOfMedians(one_runs), alone_sum_ms);
  return 0;
}
