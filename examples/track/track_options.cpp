#include "track_options.h"

#include "track_run.h"

#include <pcl/cad_tracking/common/object_name.h>
#include <pcl/cad_tracking/initialization/support_plane.h>
#include <pcl/cad_tracking/io/pose_io.h>
#include <pcl/cad_tracking/renderer/depth_renderer.h>

#include <pcl/console/print.h>

#include <algorithm>
#include <sstream>
#include <string>
#include <vector>

namespace pcl {
namespace cad_tracking {
namespace examples {

using pcl::console::print_info;

namespace {

/** A default as the help prints it: the shortest form that reads back as the value (0.05, not 0.050000). */
std::string
number(double value)
{
  std::ostringstream text;
  text << value;
  return text.str();
}

std::string
list(const std::vector<int>& values)
{
  std::string text;
  for (const int value : values)
    text += (text.empty() ? "" : ",") + std::to_string(value);
  return text;
}

} // namespace

void
printTrackHelp(const char* program)
{
  // The defaults are the library's (TrackerOptions), printed from it rather than written again here.
  const TrackerOptions defaults;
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
      "  -object NAME=PART    an object of a scene of several, tracked together in one render (MultiObjectTracker:\n"
      "                       each object pairs only with the raw pixels its own rendered surface owns, so objects\n"
      "                       that touch or hide each other do not slide onto each other); PART as for -model;\n"
      "                       repeat a NAME to combine parts, repeat -object for more objects; NAME ([A-Za-z0-9_.-])\n"
      "                       names its outputs: trajectory_NAME_tum.txt, NAME_* columns in frames.csv. An object\n"
      "                       starts from -initial_pose NAME=NUMBERS, or is searched for on the pixels the others\n"
      "                       do not explain (each search a line of searches.csv); a lost one is held where it was\n"
      "                       in the scene, and searched for again only with -relocalize; -overlay and -view show\n"
      "                       each object in its own colour\n"
      "  -support_plane P     auto, A,B,C,D or off (default): the table the objects stand on, rendered with them as\n"
      "                       a surface that hides what is below it and owns the raw pixels that agree with it, so\n"
      "                       that no object slides into it and a search does not take it for clutter. auto: found\n"
      "                       by RANSAC on the first frame's pixels no object covers; A,B,C,D: A x + B y + C z + D\n"
      "                       = 0 in the first frame's camera frame, metres. Tracks through the several-object\n"
      "                       tracker (one -model is one object named after its file)\n"
      "  -intrinsics FILE     ROS YAML, ViSP or OpenCV XML, ... intrinsics of the depth frames (required for PCD\n"
      "                       folders and TUM folders without a depth_camera.yaml, which pcl_cad_simulate writes);\n"
      "                       for castle-simu and castel they replace the dataset's own, distortion included\n"
      "  -fx F -fy F -cx C -cy C  the same as values in pixels (no distortion) instead of a file; the image size is\n"
      "                       the frames'. A calibration file that states another size is refused\n"
      "  -initial_pose NUMS   camera_from_model, 16 numbers (4x4 row-major, a rotation within 1e-4) or 6 (tx,ty,tz\n"
      "                       in m, rx,ry,rz axis-angle in rad), all finite, the translation at most 1e6 m;\n"
      "                       default: found in the first frames without a prior (GlobalPoseSearch: views of the\n"
      "                       model placed on the frame, refined and verified by the tracker), ignoring any\n"
      "                       initial pose the sequence knows; with -object, NAME=NUMBERS, once per object\n"
      "  -no_auto_init        no search at all: the first pose from -initial_pose or the sequence's known initial\n"
      "                       pose, and no relocalization\n"
      "  -no_relocalize       do not run the search on the frames the tracker is lost on (by default it does:\n"
      "                       automatic recovery, counted apart from the ground-truth resets)\n"
      "  -relocalize          relocalize even with -no_auto_init (-method model only)\n"
      "  -relocalize_uncertain N  also search after N consecutive uncertain frames, and take a pose found 20 mm\n"
      "                       or 5 deg away if the frame then tracks confidently (default 2; 0 = off); needs\n"
      "                       relocalization (-method model, not -no_relocalize, -relocalize with -no_auto_init)\n"
      "  -iterations L2,L1,L0 ICP iterations per level, coarsest first, 3 counts for the 3 pyramid levels (default\n"
      "                       %s)\n"
      "  -max_distance M      pair rejection distance in metres, more than 0 (default %s)\n"
      "  -max_angle DEG       pair rejection angle between normals in degrees, in (0, 180] (default %s)\n"
      "  -median_factor F     also reject pairs farther apart than F times the median pair distance (0 = off)\n"
      "  -min_model_inliers R flag a frame whose inliers cover less than R of the model's visible surface, in [0, 1]\n"
      "                       (default %s)\n"
      "  -least_squares       the paper's plain least squares instead of Tukey-weighted pairs (the default,\n"
      "                       robust to surfaces the model lacks)\n"
      "  -bilateral           bilateral filter on the raw depth (off by default, as in the paper)\n"
      "  -raw_normal_smoothing N  box radius (px, full resolution, 0 to 64) of the raw normals' smoothing (default %s;\n"
      "                       0 = differentiate the raw depth as it is)\n"
      "  -windows R2,R1,R0    association window radius per level in px (0 to 16), coarsest first, 3 radii (default\n"
      "                       %s; 0,0,0 = the paper's plain projective association)\n"
      "  -no_hold             drop frames with an unconstrained direction as degenerate instead of holding it\n"
      "  -free_space R        flag a converged frame when more than R of the raw points on the model lie behind it\n"
      "                       (default %s; 1 = off; -method model only)\n"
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
      "                       magenta over the raw depth) and DIR/residual_NNNNN.png (raw - model in mm, colour bar);\n"
      "                       with several objects each object's outline in its own colour (the summary names them)\n"
      "  -view                a PCLVisualizer window: the model, the raw points at the tracked pose coloured by\n"
      "                       residual (orange: beyond the distance gate), the trajectory, the state; space pauses,\n"
      "                       n steps while paused, q closes (tracking goes on); with several objects, the camera's\n"
      "                       frame with each object in its own colour\n"
      "  -view_paused         start the viewer paused;  -view_screenshots DIR  save it as DIR/view_NNNNN.png\n"
      "Every argument must belong to an option: unknown options, stray arguments, repeated options and values that\n"
      "are not numbers are refused with exit status 2.\n",
      program, list(defaults.icp.iterations_per_level).c_str(), number(defaults.icp.max_distance_m).c_str(),
      number(defaults.icp.max_angle_deg).c_str(), number(defaults.min_model_inlier_ratio).c_str(),
      std::to_string(defaults.raw_normal_smoothing_px).c_str(), list(defaults.icp.search_radius_px_per_level).c_str(),
      number(defaults.max_free_space_violation_ratio).c_str());
}

namespace {

/** The options that fill TrackerOptions (the whole struct travels on; each option sets what it names). */
void
readTrackerOptions(CommandLine& command_line, TrackerOptions& options)
{
  command_line.list("-iterations", options.icp.iterations_per_level,
                    ListShape::exactly(3, "counts", "coarsest first (the 3 pyramid levels)"),
                    Quantity{"ICP iterations", "10"}.atLeast(0));
  command_line.value("-max_distance", options.icp.max_distance_m, Quantity{"metres", "0.05"}.above(0));
  command_line.value("-max_angle", options.icp.max_angle_deg, Quantity{"degrees", "20"}.above(0).atMost(180));
  command_line.value("-min_model_inliers", options.min_model_inlier_ratio,
                     Quantity{"a fraction of the model's visible surface", "0.3"}.atLeast(0).atMost(1));
  command_line.value("-median_factor", options.median_rejection_factor,
                     Quantity{"a factor of the median pair distance", "3"}.atLeast(0));
  options.raw_filter.bilateral = command_line.flag("-bilateral");
  command_line.value("-raw_normal_smoothing", options.raw_normal_smoothing_px,
                     Quantity{"a box radius in pixels", "2"}.atLeast(0).atMost(64));
  command_line.list("-windows", options.icp.search_radius_px_per_level,
                    ListShape::exactly(3, "radii", "coarsest first (the 3 pyramid levels)"),
                    Quantity{"a window radius in pixels", "10"}.atLeast(0).atMost(16));
  if (command_line.flag("-no_hold"))
    options.icp.hold_unconstrained_directions = false;
  command_line.value("-free_space", options.max_free_space_violation_ratio,
                     Quantity{"a fraction of the raw points on the model", "0.05"}.atLeast(0).atMost(1));
  options.icp.tukey_weighting = !command_line.flag("-least_squares");
  options.raw_filter.undistort = command_line.flag("-undistort");
  std::string renderer_name = toString(options.renderer_backend);
  command_line.choice("-renderer", renderer_name, {"vtk", "software"});
  options.renderer_backend = parseDepthRendererBackend(renderer_name);
  command_line.value("-threads", options.num_threads, Quantity{"the number of threads", "2"}.atLeast(1));
}

void
readOutputOptions(CommandLine& command_line, OutputOptions& output)
{
  command_line.text("-out", output.out_dir, "an output folder");
  output.histogram_binning =
      command_line.flag("-paper_histograms") ? HistogramBinning::paper : HistogramBinning::from_data;
  command_line.text("-overlay", output.overlay_dir, "a folder for the per-frame overlay images");
  output.view = command_line.flag("-view");
  output.view_paused = command_line.flag("-view_paused");
  command_line.text("-view_screenshots", output.view_screenshot_dir, "a folder for the viewer's screenshots");
  if ((output.view_paused || !output.view_screenshot_dir.empty()) && !output.view)
    throw UsageError(std::string(output.view_paused ? "-view_paused" : "-view_screenshots") +
                     " needs -view (the viewer window)");
}

} // namespace

void
refuseOptionsSeveralObjectsLack(const CommandLine& command_line)
{
  for (const char* alone : {"-corrected_gt", "-relocalize_uncertain",
                            "-paper_histograms"})
    if (command_line.given(alone))
      command_line.fail(std::string(alone) + " is not available with -object (several objects) or -support_plane yet");
}

namespace {

/** Splits "NAME=VALUE" at its first '='; false when there is none or the name is empty. */
bool
splitNamed(const std::string& text, std::string& name, std::string& value)
{
  const std::size_t equals = text.find('=');
  if (equals == std::string::npos || equals == 0)
    return false;
  name = text.substr(0, equals);
  value = text.substr(equals + 1);
  return true;
}

/** -object NAME=PART and -initial_pose NAME=NUMBERS into options.objects, with everything several objects do not
 * have yet refused by name rather than ignored. */
void
readSceneObjects(CommandLine& command_line, const std::vector<std::string>& object_specs,
                 const std::vector<std::string>& initial_pose_texts, bool no_auto_init, TrackOptions& options)
{
  if (!options.model_parts.empty() || command_line.given("-model"))
    command_line.fail("-model and -object: with -object, give each part of an object as -object NAME=PART");
  if (options.tracker.method != "model")
    command_line.fail("-object needs -method model (several objects are tracked against their models)");
  refuseOptionsSeveralObjectsLack(command_line);

  for (const std::string& spec : object_specs) {
    std::string name, part_spec;
    if (!splitNamed(spec, name, part_spec))
      command_line.fail("-object '" + spec + "': expected NAME=PART, e.g. -object mug=mug.ply");
    if (!isObjectName(name))
      command_line.fail("-object '" + spec + "': the name '" + name +
                        "' may hold only letters, digits, '_', '.' and '-' (it names the object's output files)");
    if (part_spec.empty())
      command_line.fail("-object '" + spec + "': no model part after '='");
    const CadModelPart part = command_line.usage([&] {
      try {
        return parseCadModelPart(part_spec);
      } catch (const std::exception& error) {
        throw UsageError("-object '" + spec + "': " + error.what());
      }
    });
    auto object = std::find_if(options.objects.begin(), options.objects.end(),
                               [&](const SceneObjectOptions& known) { return known.name == name; });
    if (object == options.objects.end()) {
      options.objects.push_back(SceneObjectOptions());
      options.objects.back().name = name;
      object = options.objects.end() - 1;
    }
    object->parts.push_back(part);
  }

  std::string names;
  for (const SceneObjectOptions& object : options.objects)
    names += (names.empty() ? "" : ", ") + object.name;
  std::vector<bool> posed(options.objects.size(), false);
  for (const std::string& text : initial_pose_texts) {
    std::string name, numbers;
    if (!splitNamed(text, name, numbers))
      command_line.fail("-initial_pose '" + text + "': with -object, name the object: -initial_pose NAME=NUMBERS");
    const auto object = std::find_if(options.objects.begin(), options.objects.end(),
                                     [&](const SceneObjectOptions& known) { return known.name == name; });
    if (object == options.objects.end())
      command_line.fail("-initial_pose '" + text + "': no -object is called '" + name + "' (the objects: " + names +
                        ")");
    const std::size_t index = static_cast<std::size_t>(object - options.objects.begin());
    if (posed[index])
      command_line.fail("-initial_pose " + name + "=... is given twice");
    posed[index] = true;
    object->initial_camera_from_object =
        command_line.usage([&] { return parsePoseText(numbers, "-initial_pose " + name); });
  }
  // An object without -initial_pose is searched for (GlobalPoseSearch on the pixels the others do not explain), as
  // one object is without it; -no_auto_init asks for every start.
  for (std::size_t k = 0; k < options.objects.size(); ++k) {
    options.objects[k].initial_pose_given = posed[k];
    if (!posed[k] && no_auto_init)
      command_line.fail("-object " + options.objects[k].name + " has no -initial_pose " + options.objects[k].name +
                        "=NUMBERS, and -no_auto_init turns its search off");
  }
  options.initialization.auto_init = !no_auto_init;
}

} // namespace

TrackOptions
parseTrackOptions(CommandLine& command_line, const TrackerOptions& tracker_defaults)
{
  TrackOptions options;
  SourceOptions& source = options.source;
  command_line.choice("-method", options.tracker.method, {"model", "frame_to_frame"});
  command_line.text("-sequence", source.spec, "castle-simu, castel, a sequence folder, FILE.oni or openni2");
  std::string device_uri;
  if (command_line.text("-device", device_uri, "an OpenNI2 device URI")) {
    if (command_line.given("-sequence"))
      command_line.fail("-device names the camera to track live; -sequence names another source");
    source.spec = "openni2:" + device_uri;
  }
  const std::vector<std::string> part_specs = command_line.texts("-model", "a CAD model part (see -h)");
  const std::vector<std::string> object_specs =
      command_line.texts("-object", "NAME=PART: an object's name and a part of its model (see -h)");
  source.intrinsics = readIntrinsicsArguments(command_line, false);
  // One -initial_pose for one object; with -object, one NAME=NUMBERS per object.
  std::vector<std::string> initial_pose_texts;
  if (object_specs.empty()) {
    std::string initial_pose_text;
    if (command_line.text("-initial_pose", initial_pose_text, "camera_from_model, 16 or 6 comma-separated numbers"))
      initial_pose_texts.push_back(initial_pose_text);
  } else {
    initial_pose_texts =
        command_line.texts("-initial_pose", "NAME=NUMBERS: an object's camera_from_object, 16 or 6 numbers");
  }
  const bool initial_pose_given = !initial_pose_texts.empty();
  std::string support_plane_text;
  if (command_line.text("-support_plane", support_plane_text, "auto, A,B,C,D or off")) {
    if (support_plane_text == "auto")
      options.support_plane.mode = SupportPlaneChoice::Mode::automatic;
    else if (support_plane_text != "off") {
      options.support_plane.mode = SupportPlaneChoice::Mode::given;
      options.support_plane.plane_camera = command_line.usage([&] {
        try {
          return parsePlaneText(support_plane_text, "-support_plane");
        } catch (const std::invalid_argument& error) {
          throw UsageError(std::string(error.what()) + " (or auto, or off)");
        }
      });
    }
  }
  options.tracker.options = tracker_defaults;
  readTrackerOptions(command_line, options.tracker.options);
  options.evaluation.resets = !command_line.flag("-no_reset");
  options.evaluation.corrected_ground_truth = command_line.flag("-corrected_gt");
  int frames_asked = 0;
  if (command_line.value("-frames", frames_asked, Quantity{"the number of frames", "10"}.atLeast(1)))
    source.frames = frames_asked;
  readOutputOptions(command_line, options.output);

  // By default the model-based tracker needs no prior: the first pose comes from GlobalPoseSearch (unless the user
  // gives -initial_pose), and the same search runs on every frame the tracker is lost on (automatic recovery).
  // -no_auto_init leaves the first pose to the dataset or the user, and runs no search.
  const bool no_auto_init = command_line.flag("-no_auto_init");
  const bool no_relocalize = command_line.flag("-no_relocalize");
  const bool relocalize_asked = command_line.flag("-relocalize");
  if (command_line.flag("-auto_init"))
    command_line.fail("-auto_init is the default (and -no_auto_init turns it off)");
  // 2: pcl_cad_benchmark_loss's recall of lost frames 0.95 on Target 1 (0.86 with 5, 1.00 with 1), at the cost of a
  // search every second frame of a long uncertain run (the cube's).
  InitializationOptions& initialization = options.initialization;
  const bool uncertain_given =
      command_line.value("-relocalize_uncertain", initialization.relocalize_after_uncertain_frames,
                         Quantity{"the number of consecutive uncertain frames", "2"}.atLeast(0));
  command_line.finish();

  // Options that the chosen mode would not use are refused rather than dropped.
  const bool search_possible = options.tracker.method == "model";
  if (relocalize_asked && !search_possible)
    command_line.fail("-relocalize needs -method model (the search needs the model)");
  if (relocalize_asked && no_relocalize)
    command_line.fail("-relocalize and -no_relocalize contradict each other");
  initialization.relocalize = search_possible && !no_relocalize && (!no_auto_init || relocalize_asked);
  if (uncertain_given && !initialization.relocalize)
    command_line.fail(std::string("-relocalize_uncertain needs relocalization, which ") +
                      (!search_possible ? "-method frame_to_frame does not have"
                       : no_relocalize  ? "-no_relocalize turns off"
                                        : "-no_auto_init turns off (add -relocalize to keep it)"));
  if (command_line.given("-free_space") && !search_possible)
    command_line.fail("-free_space applies to -method model only (the free-space test compares the raw points "
                      "with the rendered model)");
  if (options.support_plane.mode != SupportPlaneChoice::Mode::off && options.tracker.method != "model")
    command_line.fail("-support_plane needs -method model (the plane is rendered with the models)");
  if (!object_specs.empty()) {
    readSceneObjects(command_line, object_specs, initial_pose_texts, no_auto_init, options);
    return options;
  }
  initialization.auto_init = search_possible && !no_auto_init && !initial_pose_given;
  if (initial_pose_given)
    initialization.initial_pose =
        command_line.usage([&] { return parsePoseText(initial_pose_texts.front(), "-initial_pose"); });
  for (const std::string& part_spec : part_specs)
    options.model_parts.push_back(command_line.usage([&] { return parseCadModelPart(part_spec); }));
  return options;
}

} // namespace examples
} // namespace cad_tracking
} // namespace pcl
