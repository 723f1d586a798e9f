#include <pcl/cad_tracking/common/input_error.h>
#include <pcl/cad_tracking/io/visp_castle_simu.h>
#include <pcl/cad_tracking/model/cad_model_io.h>
#include <pcl/cad_tracking/model/mesh_primitives.h>
#include <pcl/cad_tracking/simulation/benchmark_sequences.h>

#include "../common/file_checks.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <sstream>
#include <stdexcept>

#ifndef PCL_CAD_TRACKING_BUILD_DATA_DIR
#define PCL_CAD_TRACKING_BUILD_DATA_DIR "datasets"
#endif

namespace pcl {
namespace cad_tracking {

namespace {

constexpr double frame_rate_hz = 30.0;
const Eigen::Vector3d up_world = Eigen::Vector3d::UnitZ(); // every benchmark scene stands on the plane z = 0

Eigen::Isometry3d
placedAt(double x_m, double y_m, double z_m, double yaw_deg = 0.0)
{
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation() = Eigen::Vector3d(x_m, y_m, z_m);
  pose.linear() = Eigen::AngleAxisd(yaw_deg * M_PI / 180.0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return pose;
}

TriangleMesh
box(double x0, double y0, double z0, double x1, double y1, double z1)
{
  return makeBoxMesh(Eigen::Vector3d(x0, y0, z0), Eigen::Vector3d(x1, y1, z1));
}

/** A closed prism: the convex polygon `profile_yz_m` (counter-clockwise seen from +x) swept from x0 to x1. */
TriangleMesh
prism(const std::vector<Eigen::Vector2d>& profile_yz_m, double x0_m, double x1_m)
{
  TriangleMesh mesh;
  const int n = static_cast<int>(profile_yz_m.size());
  for (const Eigen::Vector2d& p : profile_yz_m) {
    mesh.vertices_model_m.emplace_back(static_cast<float>(x0_m), static_cast<float>(p.x()), static_cast<float>(p.y()));
    mesh.vertices_model_m.emplace_back(static_cast<float>(x1_m), static_cast<float>(p.x()), static_cast<float>(p.y()));
  }
  for (int k = 0; k < n; ++k) {
    const int a = 2 * k, b = 2 * ((k + 1) % n);
    mesh.triangles.emplace_back(a, b + 1, b);
    mesh.triangles.emplace_back(a, a + 1, b + 1);
  }
  for (int k = 1; k + 1 < n; ++k) {
    mesh.triangles.emplace_back(0, 2 * (k + 1), 2 * k);
    mesh.triangles.emplace_back(1, 2 * k + 1, 2 * (k + 1) + 1);
  }
  return mesh;
}

CameraKeyframe
key(double x, double y, double z, double look_x, double look_y, double look_z, double roll_deg = 0.0)
{
  CameraKeyframe k;
  k.position_world_m = Eigen::Vector3d(x, y, z);
  k.look_at_world_m = Eigen::Vector3d(look_x, look_y, look_z);
  k.roll_deg = roll_deg;
  return k;
}

/** Keyframes one second apart, except where `interval_s` says an interval takes that many seconds (a slower
 * segment; the others are then the fast ones), re-timed to the mean speed. finish() adds the hand-held tremor. */
CameraTrajectory
paced(std::vector<CameraKeyframe> keys, double mean_speed_m_per_s, const std::vector<double>& interval_s = {})
{
  double t = 0.0;
  for (std::size_t k = 0; k < keys.size(); ++k) {
    keys[k].time_s = t;
    t += k < interval_s.size() ? interval_s[k] : 1.0;
  }
  return CameraTrajectory(retimeForMeanSpeed(keys, up_world, mean_speed_m_per_s), up_world);
}

SimulatedScene
target1()
{
  SimulatedScene scene;
  scene.name = "target1";
  // Section 4.3.1: seven objects on a common plane of about 1 x 1.5 m, the objects 10-12 cm high.
  scene.model = makePlaneMesh(0.75, 0.5, 4);
  scene.model.append(makePyramidMesh(0.08, 0.11), placedAt(-0.45, 0.22, 0.0, 10.0));
  scene.model.append(makePyramidMesh(0.07, 0.10), placedAt(0.42, -0.25, 0.0, -20.0));
  scene.model.append(makeHemisphereMesh(0.11, 12, 32), placedAt(0.08, 0.25, 0.0));
  scene.model.append(makeHemisphereMesh(0.10, 12, 32), placedAt(-0.22, -0.24, 0.0));
  scene.model.append(box(-0.08, -0.06, 0.0, 0.08, 0.06, 0.12), placedAt(0.45, 0.2, 0.0, 15.0));
  scene.model.append(box(-0.10, -0.05, 0.0, 0.10, 0.05, 0.10), placedAt(-0.02, -0.1, 0.0, -30.0));
  // The board lies on a floor the model does not have, 2 cm below its top.
  scene.unmodelled = makePlaneMesh(2.5, 2.5, 2);
  for (Eigen::Vector3f& v : scene.unmodelled.vertices_model_m)
    v.z() = -0.02f;
  return scene;
}

SimulatedScene
target2()
{
  SimulatedScene scene;
  scene.name = "target2";
  // A dashboard across x, the driver on the -y side: body with a slanted front face, instrument hood, and a middle
  // console under it towards the driver.
  const TriangleMesh body = prism({{0.45, 0.0}, {0.45, 0.32}, {0.15, 0.30}, {0.0, 0.16}, {0.0, 0.0}}, -0.7, 0.7);
  const TriangleMesh hood = box(-0.55, 0.08, 0.22, -0.15, 0.28, 0.36);
  TriangleMesh common = body;
  common.append(hood);
  scene.model = common;
  scene.model.append(box(-0.12, -0.5, -0.4, 0.12, 0.05, -0.05)); // the console as the CAD model has it
  // The real console is wider, lower and longer, with a slanted top, and carries the gear stick.
  scene.real_object = common;
  scene.real_object.append(prism({{-0.56, -0.4}, {0.05, -0.4}, {0.05, -0.06}, {-0.56, -0.12}}, -0.15, 0.15));
  // The steering wheel (rim, hub and column) and the gear stick with its knob: missing from the model.
  Eigen::Isometry3d wheel_pose = placedAt(-0.38, -0.28, 0.12);
  wheel_pose.linear() = Eigen::AngleAxisd(M_PI / 3.0, Eigen::Vector3d::UnitX()).toRotationMatrix();
  scene.unmodelled.append(makeTorusMesh(0.18, 0.018, 48, 12), wheel_pose);
  Eigen::Isometry3d column_pose = wheel_pose;
  column_pose.linear() = wheel_pose.linear() * Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();
  scene.unmodelled.append(makeCylinderMesh(0.03, 0.3, 16), column_pose);
  scene.unmodelled.append(box(-0.05, -0.05, -0.02, 0.05, 0.05, 0.02), wheel_pose);
  scene.unmodelled.append(makeCylinderMesh(0.012, 0.16, 12), placedAt(0.0, -0.36, -0.1));
  scene.unmodelled.append(makeSphereMesh(0.03, 10, 16), placedAt(0.0, -0.36, 0.07));
  return scene;
}

SimulatedScene
target3()
{
  SimulatedScene scene;
  scene.name = "target3";
  // Section 4.3.3: smooth and curved with no vertical change: a wall 0.8 m wide, 0.5 m tall, bulging 12 cm towards
  // the camera (-y) in a cosine profile, standing on a table the model lacks.
  std::vector<Eigen::Vector2d> profile;
  for (int k = 0; k <= 40; ++k) {
    const double x = -0.4 + 0.8 * k / 40.0;
    profile.emplace_back(x, -0.12 * std::cos(M_PI * x / 0.8) * std::cos(M_PI * x / 0.8));
  }
  scene.model = makeExtrudedProfileMesh(profile, 0.5);
  scene.unmodelled = makePlaneMesh(1.2, 0.8, 2);
  return scene;
}

/** A table top (z = 0) the model lacks, with a distractor beside the object. */
TriangleMesh
tableWithDistractor(const Eigen::Isometry3d& distractor_pose, bool mug)
{
  TriangleMesh table = makePlaneMesh(0.8, 0.6, 2);
  if (mug)
    table.append(makeCylinderMesh(0.04, 0.1, 24), distractor_pose);
  else
    table.append(box(-0.05, -0.03, 0.0, 0.05, 0.03, 0.06), distractor_pose);
  return table;
}

/** The Stanford bunny as the benchmark sequences stand it: the npm bunny is y-up, about 9.65 units tall, so y is
 * rotated onto z and the whole scaled to 15 cm. */
TriangleMesh
loadBenchmarkBunny()
{
  Eigen::Isometry3d model_from_bunny = Eigen::Isometry3d::Identity();
  model_from_bunny.linear() = Eigen::AngleAxisd(M_PI / 2.0, Eigen::Vector3d::UnitX()).toRotationMatrix();
  CadModelPart part;
  part.path = defaultBunnyModelPath();
  part.unit_scale_m_per_unit = 0.15 / 9.65;
  part.model_from_part = model_from_bunny;
  if (!detail::somethingExistsAt(part.path)) // anything else there is refused by loadCadModel(), in words
    throw InputError(part.path, 0, "the Stanford bunny is missing (scripts/setup.sh fetches it from npm)");
  return loadCadModel(std::vector<CadModelPart>{part});
}

/** Axis-aligned bounds of `mesh` placed by `world_from_object`, in the world. */
void
worldBounds(const TriangleMesh& mesh, const Eigen::Isometry3d& world_from_object, Eigen::Vector3d& min_world_m,
            Eigen::Vector3d& max_world_m)
{
  min_world_m = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  max_world_m = -min_world_m;
  for (const Eigen::Vector3f& v : mesh.vertices_model_m) {
    const Eigen::Vector3d p = world_from_object * v.cast<double>();
    min_world_m = min_world_m.cwiseMin(p);
    max_world_m = max_world_m.cwiseMax(p);
  }
}

/** Distance from p to triangle (a, b, c): Ericson, Real-Time Collision Detection, 5.1.5. */
double
pointTriangleDistance(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                      const Eigen::Vector3d& c)
{
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a, bp = p - b, cp = p - c;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap), d3 = ab.dot(bp), d4 = ac.dot(bp), d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d1 <= 0.0 && d2 <= 0.0)
    return ap.norm();
  if (d3 >= 0.0 && d4 <= d3)
    return bp.norm();
  if (d6 >= 0.0 && d5 <= d6)
    return cp.norm();
  const double vc = d1 * d4 - d3 * d2, vb = d5 * d2 - d1 * d6, va = d3 * d6 - d5 * d4;
  if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0)
    return (p - (a + d1 / (d1 - d3) * ab)).norm();
  if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0)
    return (p - (a + d2 / (d2 - d6) * ac)).norm();
  if (va <= 0.0 && d4 - d3 >= 0.0 && d5 - d6 >= 0.0)
    return (p - (b + (d4 - d3) / ((d4 - d3) + (d5 - d6)) * (c - b))).norm();
  const double scale = 1.0 / (va + vb + vc);
  return (p - (a + ab * (vb * scale) + ac * (vc * scale))).norm();
}

/** The smallest distance from a vertex of either placed object to a triangle of the other, metres: the gap between
 * two surfaces where a corner or a dense mesh comes nearest. */
double
surfaceGapM(const SceneObject& first, const SceneObject& second)
{
  double gap_m = std::numeric_limits<double>::infinity();
  for (const bool first_points : {true, false}) {
    const SceneObject& points = first_points ? first : second;
    const SceneObject& surface = first_points ? second : first;
    std::vector<Eigen::Vector3d> corners_world_m;
    for (const Eigen::Vector3f& v : surface.mesh_object_m.vertices_model_m)
      corners_world_m.push_back(surface.world_from_object * v.cast<double>());
    for (const Eigen::Vector3f& v : points.mesh_object_m.vertices_model_m) {
      const Eigen::Vector3d p = points.world_from_object * v.cast<double>();
      for (const Eigen::Vector3i& t : surface.mesh_object_m.triangles)
        gap_m = std::min(gap_m, pointTriangleDistance(p, corners_world_m[static_cast<std::size_t>(t[0])],
                                                      corners_world_m[static_cast<std::size_t>(t[1])],
                                                      corners_world_m[static_cast<std::size_t>(t[2])]));
    }
  }
  return gap_m;
}

/** The object standing upright (`up_object` onto the world's z), its lowest point on the table z = 0, its own origin
 * above (`x_m`, `y_m`). */
Eigen::Isometry3d
standingOnTable(const TriangleMesh& mesh, const Eigen::Vector3d& up_object, double x_m, double y_m)
{
  Eigen::Isometry3d world_from_object = Eigen::Isometry3d::Identity();
  world_from_object.linear() =
      Eigen::Quaterniond::FromTwoVectors(up_object, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  Eigen::Vector3d min_m, max_m;
  worldBounds(mesh, world_from_object, min_m, max_m);
  world_from_object.translation() = Eigen::Vector3d(x_m, y_m, -min_m.z());
  return world_from_object;
}

/** Three objects of different sizes touching on a table (benchmarkSceneNames()' `objects3`). */
SimulatedScene
objects3Scene(double frame_scale)
{
  SimulatedScene scene;
  scene.name = "objects3";
  const CastleSimuDataset castle_dataset;
  SceneObject castle;
  castle.name = "castle";
  castle.mesh_object_m = loadCadModel(castle_dataset.modelParts());
  // As in the `castle` sequence, Castle-simu's first view says which model axis is up (+y). The model's origin is on
  // the tower's axis: the tower stands over the world's origin, its right face the castle's greatest x.
  const Eigen::Vector3d castle_up = modelAxisNearestImageUp(castle_dataset.depthCameraFromModel(0));
  castle.world_from_object = standingOnTable(castle.mesh_object_m, castle_up, 0.0, 0.0);
  Eigen::Vector3d castle_min, castle_max;
  worldBounds(castle.mesh_object_m, castle.world_from_object, castle_min, castle_max);

  // The small cube against the tower's right face, 2 mm from it: a small object standing against a large one.
  constexpr double cube_side_m = 0.08, contact_gap_m = 0.002;
  SceneObject cube;
  cube.name = "cube";
  cube.mesh_object_m =
      box(-0.5 * cube_side_m, -0.5 * cube_side_m, 0.0, 0.5 * cube_side_m, 0.5 * cube_side_m, cube_side_m);
  cube.symmetric = true;
  cube.world_from_object = placedAt(castle_max.x() + contact_gap_m + 0.5 * cube_side_m, 0.0, 0.0);

  // The bunny in front of the castle's left half (the floor plate and the tower's corner), pushed towards it from
  // where the bounding boxes touch until the surfaces are 3 mm apart: steps of 1 mm, so it stops before piercing.
  SceneObject bunny;
  bunny.name = "bunny";
  bunny.mesh_object_m = loadBenchmarkBunny();
  bunny.world_from_object = standingOnTable(bunny.mesh_object_m, Eigen::Vector3d::UnitZ(), 0.0, 0.0);
  Eigen::Vector3d bunny_min, bunny_max;
  worldBounds(bunny.mesh_object_m, bunny.world_from_object, bunny_min, bunny_max);
  bunny.world_from_object.translation() +=
      Eigen::Vector3d(-0.10 - 0.5 * (bunny_min.x() + bunny_max.x()), castle_min.y() - bunny_max.y(), 0.0);
  constexpr double bunny_gap_m = 0.003, push_step_m = 0.001;
  for (int step = 0; step < 200 && surfaceGapM(bunny, castle) > bunny_gap_m + push_step_m; ++step)
    bunny.world_from_object.translation().y() += push_step_m;

  scene.objects = {bunny, castle, cube};
  scene.model = objectsInWorld(scene.objects);
  scene.unmodelled = makePlaneMesh(0.8, 0.6, 2);
  // A hand-sized box crossing in front of all three while the camera looks at the scene's front.
  MovingOccluder hand;
  hand.mesh_m = box(-0.04, -0.04, 0.0, 0.04, 0.04, 0.16);
  hand.start_world_m = Eigen::Vector3d(-0.5, -0.23, 0.03);
  hand.end_world_m = Eigen::Vector3d(0.5, -0.23, 0.03);
  hand.start_s = 2.0 * frame_scale;
  hand.end_s = 3.1 * frame_scale;
  scene.occluders.push_back(hand);
  return scene;
}

/** The sensor, its intrinsics, the frame count at 30 Hz, the seed and the name, for a scene and path set up. */
SimulatedSequenceSpec
finish(SimulatedSequenceSpec spec, DepthSensorPreset preset, double frame_scale, const Eigen::Vector3d& up,
       std::uint64_t seed)
{
  spec.sensor = depthSensorModel(preset);
  spec.intrinsics = spec.sensor.intrinsics;
  spec.intrinsics.distortion = BrownConradyDistortion();
  if (!(frame_scale > 0.0))
    throw std::invalid_argument("makeBenchmarkSequence: frame_scale must be positive");
  std::vector<CameraKeyframe> keys = spec.trajectory.keyframes();
  const double start = keys.front().time_s;
  for (CameraKeyframe& k : keys)
    k.time_s = start + (k.time_s - start) * frame_scale;
  CameraShake shake;
  shake.position_amplitude_m = 0.003;
  shake.rotation_amplitude_deg = 0.3;
  shake.seed = seed;
  spec.trajectory = CameraTrajectory(keys, up, shake);
  spec.seed = seed;
  spec.num_frames = static_cast<int>(std::floor(spec.trajectory.durationS() * frame_rate_hz)) + 1;
  spec.frame_rate_hz = frame_rate_hz;
  spec.name += "_" + toString(preset);
  return spec;
}

} // namespace

std::vector<std::string>
benchmarkSequenceNames()
{
  return {"seq1.1", "seq1.2", "seq1.3", "seq2.1", "seq2.2", "seq3.1", "bunny", "castle", "cube"};
}

std::vector<std::string>
benchmarkSceneNames()
{
  return {"objects3"};
}

std::vector<DepthSensorPreset>
benchmarkSensorPresets()
{
  return {DepthSensorPreset::kinect_v1, DepthSensorPreset::realsense_d435};
}

std::string
defaultBunnyModelPath()
{
  if (const char* path = std::getenv("PCL_CAD_TRACKING_BUNNY"))
    return path;
  return std::string(PCL_CAD_TRACKING_BUILD_DATA_DIR) + "/bunny/bunny.obj";
}

SimulatedSequenceSpec
makeBenchmarkSequence(const std::string& name, DepthSensorPreset preset, double frame_scale)
{
  SimulatedSequenceSpec spec;
  spec.name = name;
  if (name == "seq1.1") {
    spec.scene = target1();
    spec.description = "Target 1, Sequence 1.1: whole target in view, side to side twice with the optical centre on "
                       "the target, then closer until the range is partially lost";
    spec.trajectory = paced({key(0.0, -0.75, 1.25, 0.0, 0.0, 0.0), key(0.2, -0.75, 1.2, 0.0, 0.0, 0.0),
                             key(-0.2, -0.75, 1.2, 0.0, 0.0, 0.0), key(0.15, -0.7, 1.1, 0.0, 0.0, 0.0),
                             key(0.0, -0.45, 0.75, 0.0, 0.05, 0.0), key(0.05, -0.3, 0.5, 0.02, 0.1, 0.0)},
                            0.4);
  } else if (name == "seq1.2") {
    spec.scene = target1();
    spec.description = "Target 1, Sequence 1.2: starts on the right with half of the target in view, moves closer "
                       "until the range is partially lost, then side to side twice";
    spec.trajectory = paced({key(0.55, -0.6, 0.9, 0.55, 0.05, 0.0), key(0.45, -0.35, 0.55, 0.45, 0.15, 0.0),
                             key(0.35, -0.45, 0.75, 0.3, 0.1, 0.0), key(-0.1, -0.5, 0.8, -0.1, 0.1, 0.0),
                             key(0.3, -0.5, 0.8, 0.3, 0.1, 0.0)},
                            0.4);
  } else if (name == "seq1.3") {
    spec.scene = target1();
    spec.description = "Target 1, Sequence 1.3: starts on the left with half of the target in view, moves closer and "
                       "yaws from side to side, then back and forth; close enough to lose range";
    spec.trajectory = paced({key(-0.55, -0.6, 0.9, -0.55, 0.05, 0.0), key(-0.4, -0.4, 0.6, -0.35, 0.1, 0.0),
                             key(-0.4, -0.4, 0.6, -0.1, 0.15, 0.0), key(-0.4, -0.4, 0.6, -0.6, 0.1, 0.0),
                             key(-0.35, -0.3, 0.45, -0.3, 0.1, 0.0), key(-0.35, -0.55, 0.85, -0.3, 0.1, 0.0)},
                            0.35, {1.0, 0.6, 0.6, 1.0, 1.0, 1.0});
  } else if (name == "seq2.1") {
    spec.scene = target2();
    spec.description = "Target 2, Sequence 2.1: dashboard completely in view, closer to its left side, then around "
                       "the gear stick to its right side; no notable roll or pitch";
    spec.trajectory = paced({key(0.0, -1.1, 0.3, 0.0, 0.1, 0.05), key(-0.3, -0.75, 0.25, -0.35, 0.1, 0.08),
                             key(-0.05, -0.85, 0.2, 0.0, 0.0, 0.0), key(0.35, -0.8, 0.22, 0.35, 0.1, 0.05)},
                            0.35);
  } else if (name == "seq2.2") {
    spec.scene = target2();
    spec.description = "Target 2, Sequence 2.2: starts close on the right side, moves around the gear stick so that "
                       "the target fills the view, back to the right and pulled back until the whole target is in "
                       "view";
    spec.trajectory = paced({key(0.4, -0.65, 0.25, 0.45, 0.1, 0.1), key(0.05, -0.75, 0.15, 0.0, 0.0, -0.05),
                             key(0.4, -0.65, 0.25, 0.45, 0.1, 0.1), key(0.15, -1.15, 0.32, 0.0, 0.1, 0.05)},
                            0.4);
  } else if (name == "seq3.1") {
    spec.scene = target3();
    spec.description = "Target 3, Sequence 3.1: the curved wall completely in view, from the right to the left at "
                       "constant distance, no notable roll or pitch";
    spec.trajectory = paced({key(0.3, -0.95, 0.3, 0.0, 0.0, 0.25), key(0.0, -1.0, 0.3, 0.0, 0.0, 0.25),
                             key(-0.3, -0.95, 0.3, 0.0, 0.0, 0.25)},
                            0.25);
  } else if (name == "bunny") {
    spec.scene.name = "bunny";
    spec.scene.model = loadBenchmarkBunny();
    spec.scene.unmodelled = tableWithDistractor(placedAt(0.2, 0.08, 0.0), true);
    MovingOccluder hand;
    hand.mesh_m = box(-0.04, -0.04, 0.0, 0.04, 0.04, 0.16);
    hand.start_world_m = Eigen::Vector3d(-0.45, -0.2, 0.02);
    hand.end_world_m = Eigen::Vector3d(0.45, -0.2, 0.02);
    hand.start_s = 1.2;
    hand.end_s = 2.4;
    spec.scene.occluders.push_back(hand);
    spec.description = "the Stanford bunny (15 cm) on a table with a mug, hand-held at 0.45-0.8 m, a box passing in "
                       "front between 1.2 s and 2.4 s";
    spec.trajectory = makeHandHeldTrajectory(Eigen::Vector3d(0.0, 0.0, 0.07), Eigen::Vector3d(0.0, -1.0, 0.8), up_world,
                                             0.45, 0.8, 35.0, 0.02, 5, 0.25, 41);
  } else if (name == "castle") {
    spec.scene.name = "castle";
    const CastleSimuDataset castle;
    spec.scene.model = loadCadModel(castle.modelParts());
    Eigen::Vector3f min_m, max_m;
    spec.scene.model.bounds(min_m, max_m);
    const Eigen::Vector3d centre = (0.5 * (min_m + max_m)).cast<double>();
    // Castle-simu's first view gives the side the castle is seen from and its up, the model's +y. The model's own
    // floor is its base: a table extends it.
    const Eigen::Isometry3d model_from_camera = castle.depthCameraFromModel(0).inverse();
    const Eigen::Vector3d castle_up = modelAxisNearestImageUp(castle.depthCameraFromModel(0));
    const Eigen::Vector3d view = (model_from_camera.translation() - centre).normalized();
    spec.scene.unmodelled = tableUnderModel(spec.scene.model, castle_up, 0.6);
    spec.description = "ViSP's Castle-simu model (chateau.cao and cube.cao) on a table, hand-held at 0.5-0.75 m";
    spec.trajectory = makeHandHeldTrajectory(centre, view, castle_up, 0.5, 0.75, 30.0, 0.02, 4, 0.3, 51);
    return finish(spec, preset, frame_scale, castle_up, 8);
  } else if (name == "cube") {
    spec.scene.name = "cube";
    spec.scene.model = box(-0.035, -0.035, 0.0, 0.035, 0.035, 0.07);
    spec.scene.unmodelled = tableWithDistractor(placedAt(-0.16, 0.1, 0.0, 25.0), false);
    spec.description = "a 7 cm cube on a table beside a distractor box, hand-held at 0.4-0.6 m, alternating between "
                       "views of three faces (over a corner) and of two (square on to a side face)";
    auto around = [](double azimuth_deg, double elevation_deg, double distance_m) {
      const double a = azimuth_deg * M_PI / 180.0, e = elevation_deg * M_PI / 180.0;
      return key(distance_m * std::cos(e) * std::sin(a), -distance_m * std::cos(e) * std::cos(a),
                 0.035 + distance_m * std::sin(e), 0.0, 0.0, 0.035);
    };
    // Azimuth 0 looks square on at the -y face: with the top, two faces. +-45 deg looks over a corner: three.
    spec.trajectory = paced({around(40.0, 35.0, 0.5), around(0.0, 30.0, 0.48), around(0.0, 25.0, 0.55),
                             around(-45.0, 35.0, 0.5), around(-90.0, 28.0, 0.47), around(-50.0, 40.0, 0.55)},
                            0.3);
  } else if (name == "objects3") {
    spec.scene = objects3Scene(frame_scale);
    spec.description = "three objects touching on a table: the Stanford bunny (15 cm) in front of ViSP's castle, an "
                       "8 cm cube (symmetric) against the castle tower's side; objects bunny, castle, cube; the "
                       "camera sweeps from the left (the cube partly behind the tower) round to the right at "
                       "0.55-0.8 m, a box crossing in front of all three";
    auto around = [](double azimuth_deg, double elevation_deg, double distance_m) {
      const double a = azimuth_deg * M_PI / 180.0, e = elevation_deg * M_PI / 180.0;
      return key(-0.04 + distance_m * std::cos(e) * std::sin(a), -distance_m * std::cos(e) * std::cos(a),
                 0.05 + distance_m * std::sin(e), -0.04, 0.02, 0.05);
    };
    spec.trajectory = paced({around(-75.0, 35.0, 0.7), around(-40.0, 30.0, 0.65), around(0.0, 25.0, 0.8),
                             around(35.0, 30.0, 0.55), around(70.0, 35.0, 0.75)},
                            0.3);
    return finish(spec, preset, frame_scale, up_world, 10);
  } else {
    std::string names;
    std::vector<std::string> known_names = benchmarkSequenceNames();
    for (const std::string& scene_name : benchmarkSceneNames())
      known_names.push_back(scene_name);
    for (const std::string& known : known_names)
      names += (names.empty() ? "" : ", ") + known;
    throw std::invalid_argument("unknown benchmark sequence '" + name + "' (" + names + ")");
  }
  const std::vector<std::string> names = benchmarkSequenceNames();
  const std::uint64_t index = static_cast<std::uint64_t>(std::find(names.begin(), names.end(), name) - names.begin());
  return finish(spec, preset, frame_scale, up_world, 1 + index);
}

std::vector<SimulatedSequenceSpec>
makeBenchmarkSequences(const std::string& sequences, const std::string& sensors, double frame_scale)
{
  auto split = [](const std::string& text) {
    std::vector<std::string> items;
    std::stringstream stream(text);
    std::string item;
    while (std::getline(stream, item, ','))
      if (!item.empty())
        items.push_back(item);
    return items;
  };
  std::vector<std::string> known = benchmarkSequenceNames();
  const std::vector<std::string> names = sequences == "all" ? known : split(sequences);
  for (const std::string& scene_name : benchmarkSceneNames())
    known.push_back(scene_name);
  for (const std::string& name : names)
    if (std::find(known.begin(), known.end(), name) == known.end())
      makeBenchmarkSequence(name, DepthSensorPreset::ideal); // throws, naming the known sequences
  std::vector<DepthSensorPreset> presets;
  if (sensors == "benchmark")
    presets = benchmarkSensorPresets();
  else
    for (const std::string& name : split(sensors))
      presets.push_back(parseDepthSensorPreset(name));
  if (names.empty() || presets.empty())
    throw std::invalid_argument("makeBenchmarkSequences: no sequence or no sensor named ('" + sequences + "', '" +
                                sensors + "')");
  std::vector<SimulatedSequenceSpec> specs;
  for (const std::string& name : names)
    for (const DepthSensorPreset preset : presets)
      specs.push_back(makeBenchmarkSequence(name, preset, frame_scale));
  return specs;
}

} // namespace cad_tracking
} // namespace pcl
