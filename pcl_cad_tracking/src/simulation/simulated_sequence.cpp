#include <pcl/cad_tracking/common/object_name.h>
#include <pcl/cad_tracking/common/pose_math.h>
#include <pcl/cad_tracking/io/camera_intrinsics_io.h>
#include <pcl/cad_tracking/io/depth_frame_io.h>
#include <pcl/cad_tracking/io/depth_sequence.h>
#include <pcl/cad_tracking/common/input_error.h>
#include <pcl/cad_tracking/io/pose_io.h>
#include <pcl/cad_tracking/model/cad_model_io.h>
#include <pcl/cad_tracking/model/mesh_primitives.h>
#include <pcl/cad_tracking/simulation/simulated_sequence.h>

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace pcl {
namespace cad_tracking {

namespace {

constexpr double pi = 3.14159265358979323846;

std::uint64_t
splitMix64(std::uint64_t& state)
{
  std::uint64_t x = (state += 0x9E3779B97F4A7C15ull);
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

/** Uniform in [0, 1) from a splitmix64 stream: the same trajectory on every platform, unlike std:: distributions. */
double
uniform(std::uint64_t& state)
{
  return static_cast<double>(splitMix64(state) >> 11) * (1.0 / 9007199254740992.0);
}

Eigen::Vector3d
catmullRom(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1, const Eigen::Vector3d& p2, const Eigen::Vector3d& p3,
           double s)
{
  const double s2 = s * s, s3 = s2 * s;
  return 0.5 * ((2.0 * p1) + (-p0 + p2) * s + (2.0 * p0 - 5.0 * p1 + 4.0 * p2 - p3) * s2 +
                (-p0 + 3.0 * p1 - 3.0 * p2 + p3) * s3);
}

/** world_from_camera rotation looking along `forward` with the image's up towards `up_world`. */
Eigen::Matrix3d
lookRotation(const Eigen::Vector3d& forward_world, const Eigen::Vector3d& up_world)
{
  const Eigen::Vector3d z = forward_world.normalized();
  const Eigen::Vector3d x = z.cross(up_world).normalized(); // camera x: right in the image
  const Eigen::Vector3d y = z.cross(x);                     // camera y: down in the image
  Eigen::Matrix3d rotation;
  rotation.col(0) = x;
  rotation.col(1) = y;
  rotation.col(2) = z;
  return rotation;
}

std::string
fixed(double value, int decimals)
{
  std::ostringstream text;
  text << std::fixed << std::setprecision(decimals) << value;
  return text.str();
}

/** The shortest text that reads back as exactly `value` (std::to_chars), so objects.txt loses nothing. */
std::string
shortest(double value)
{
  char text[32];
  const std::to_chars_result result = std::to_chars(text, text + sizeof(text), value);
  return std::string(text, result.ptr);
}

/** The objects of `spec` as writeSimulatedSequence() requires them (its header lists the rules), or
 * std::invalid_argument naming the sequence, the object and what is wrong. */
void
checkSceneObjects(const SimulatedSequenceSpec& spec)
{
  const std::vector<SceneObject>& objects = spec.scene.objects;
  if (objects.empty())
    return;
  const std::string where = "writeSimulatedSequence: sequence '" + spec.name + "'";
  for (std::size_t k = 0; k < objects.size(); ++k) {
    const SceneObject& object = objects[k];
    const std::string which = where + ", object " + std::to_string(k) + " '" + object.name + "'";
    if (!isObjectName(object.name))
      throw std::invalid_argument(which + ": a name must be one or more of A-Z a-z 0-9 _ . - (it names a file)");
    for (std::size_t other = 0; other < k; ++other)
      if (objects[other].name == object.name)
        throw std::invalid_argument(which + ": the name is already object " + std::to_string(other) + "'s");
    if (object.mesh_object_m.empty())
      throw std::invalid_argument(which + ": the mesh is empty");
    const Eigen::Matrix3d rotation = object.world_from_object.linear();
    if (!object.world_from_object.matrix().allFinite() ||
        object.world_from_object.matrix().row(3) != Eigen::RowVector4d(0.0, 0.0, 0.0, 1.0) ||
        !(rotation.transpose() * rotation).isApprox(Eigen::Matrix3d::Identity(), 1e-9) ||
        !(rotation.determinant() > 0.0))
      throw std::invalid_argument(which + ": world_from_object is not a finite rigid transform");
  }
  if (!spec.scene.real_object.empty())
    throw std::invalid_argument(where + ": a scene with objects cannot also have a real_object (the objects' meshes "
                                        "are what the camera sees)");
  const TriangleMesh union_world_m = objectsInWorld(objects);
  if (union_world_m.triangles != spec.scene.model.triangles ||
      union_world_m.vertices_model_m != spec.scene.model.vertices_model_m)
    throw std::invalid_argument(where + ": the model is not the union of the scene's objects (objectsInWorld)");
}

/** objects.txt, in the format the scene-objects reader parses. */
void
writeObjectsFile(const std::filesystem::path& file_path, const std::vector<SceneObject>& objects)
{
  std::ofstream file(file_path);
  if (!file)
    throw InputError(file_path.string(), 0, "cannot be opened for writing");
  file << "# pcl_cad_tracking scene objects: NAME MODEL_FILE then world_from_object as 16 numbers (4x4 row-major, "
          "metres), then optionally the word symmetric\n"
          "# the world is groundtruth.txt's frame; MODEL_FILE is relative to this folder\n";
  for (const SceneObject& object : objects) {
    file << object.name << " objects/" << object.name << ".ply";
    const Eigen::Matrix4d& world_from_object = object.world_from_object.matrix();
    for (int row = 0; row < 4; ++row)
      for (int col = 0; col < 4; ++col)
        file << ' ' << shortest(world_from_object(row, col));
    file << (object.symmetric ? " symmetric\n" : "\n");
  }
  if (!file.flush())
    throw InputError(file_path.string(), 0, "could not be written");
}

/** Of the pixels `alone` has, those where the scene's nearest surface is the object's own (within half a millimetre:
 * the object in the scene mesh and the object rendered alone differ by float rounding), as a fraction. */
double
visibleFraction(const DepthFrame& alone, const DepthFrame& scene)
{
  std::size_t covered = 0, visible = 0;
  for (std::size_t i = 0; i < alone.depth_m.size(); ++i) {
    if (!std::isfinite(alone.depth_m[i]))
      continue;
    ++covered;
    visible += std::isfinite(scene.depth_m[i]) && !(scene.depth_m[i] < alone.depth_m[i] - 0.0005f) ? 1 : 0;
  }
  return covered > 0 ? static_cast<double>(visible) / static_cast<double>(covered) : 0.0;
}

} // namespace

TriangleMesh
objectsInWorld(const std::vector<SceneObject>& objects)
{
  TriangleMesh union_world_m;
  for (const SceneObject& object : objects)
    union_world_m.append(object.mesh_object_m, object.world_from_object);
  return union_world_m;
}

bool
MovingOccluder::worldFromOccluder(double time_s, Eigen::Isometry3d& world_from_occluder) const
{
  if (!(time_s >= start_s && time_s <= end_s) || !(end_s > start_s))
    return false;
  const double s = (time_s - start_s) / (end_s - start_s);
  world_from_occluder = Eigen::Isometry3d::Identity();
  world_from_occluder.translation() = start_world_m + s * (end_world_m - start_world_m);
  return true;
}

TriangleMesh
SimulatedScene::staticGeometry() const
{
  TriangleMesh geometry = real_object.empty() ? model : real_object;
  geometry.append(unmodelled);
  return geometry;
}

Eigen::Vector3d
modelAxisNearestImageUp(const Eigen::Isometry3d& camera_from_model)
{
  const Eigen::Vector3d image_up_model = -camera_from_model.linear().transpose().col(1);
  Eigen::Index axis = 0;
  image_up_model.cwiseAbs().maxCoeff(&axis);
  Eigen::Vector3d up = Eigen::Vector3d::Zero();
  up[axis] = image_up_model[axis] > 0.0 ? 1.0 : -1.0;
  return up;
}

TriangleMesh
tableUnderModel(const TriangleMesh& model, const Eigen::Vector3d& up_model, double half_size_m)
{
  Eigen::Vector3f min_m, max_m;
  if (!model.bounds(min_m, max_m) || !(half_size_m > 0.0) || !(up_model.norm() > 0.0))
    throw std::invalid_argument("tableUnderModel: needs a model, a direction and a positive size");
  const Eigen::Vector3d up = up_model.normalized();
  const Eigen::Vector3d centre = (0.5 * (min_m + max_m)).cast<double>();
  double lowest = std::numeric_limits<double>::infinity();
  for (const Eigen::Vector3f& v : model.vertices_model_m)
    lowest = std::min(lowest, v.cast<double>().dot(up));
  Eigen::Isometry3d model_from_table = Eigen::Isometry3d::Identity();
  const Eigen::Vector3d x = up.unitOrthogonal();
  model_from_table.linear().col(0) = x;
  model_from_table.linear().col(1) = up.cross(x);
  model_from_table.linear().col(2) = up;
  model_from_table.translation() = centre + (lowest - 0.001 - centre.dot(up)) * up;
  TriangleMesh table;
  table.append(makePlaneMesh(half_size_m, half_size_m, 2), model_from_table);
  return table;
}

CameraTrajectory::CameraTrajectory(std::vector<CameraKeyframe> keyframes, const Eigen::Vector3d& up_world,
                                   const CameraShake& shake)
    : keyframes_(std::move(keyframes))
    , up_world_(up_world.normalized())
    , shake_(shake)
{
  if (keyframes_.size() < 2)
    throw std::invalid_argument("CameraTrajectory: needs at least two keyframes");
  if (!up_world.allFinite() || up_world.norm() == 0.0)
    throw std::invalid_argument("CameraTrajectory: up_world must be a finite, non-zero vector");
  for (std::size_t k = 0; k < keyframes_.size(); ++k) {
    const CameraKeyframe& key = keyframes_[k];
    if (!key.position_world_m.allFinite() || !key.look_at_world_m.allFinite() || !std::isfinite(key.time_s) ||
        !std::isfinite(key.roll_deg))
      throw std::invalid_argument("CameraTrajectory: keyframe " + std::to_string(k) + " is not finite");
    if (k > 0 && !(key.time_s > keyframes_[k - 1].time_s))
      throw std::invalid_argument("CameraTrajectory: keyframe times must increase (keyframe " + std::to_string(k) +
                                  ")");
    const Eigen::Vector3d forward = key.look_at_world_m - key.position_world_m;
    if (forward.norm() < 1e-6 || forward.normalized().cross(up_world_).norm() < 1e-3)
      throw std::invalid_argument("CameraTrajectory: keyframe " + std::to_string(k) +
                                  " looks at its own position or along the up direction");
  }
  std::uint64_t state = shake.seed;
  for (int k = 0; k < 12; ++k) {
    shake_phase_[k] = 2.0 * pi * uniform(state);
    shake_frequency_scale_[k] = 0.6 + 0.8 * uniform(state);
  }
}

double
CameraTrajectory::durationS() const
{
  return keyframes_.empty() ? 0.0 : keyframes_.back().time_s - keyframes_.front().time_s;
}

Eigen::Isometry3d
CameraTrajectory::cameraFromWorld(double time_s) const
{
  if (keyframes_.size() < 2)
    throw std::logic_error("CameraTrajectory::cameraFromWorld: empty trajectory");
  const double t = std::clamp(time_s, keyframes_.front().time_s, keyframes_.back().time_s);
  std::size_t i = 0;
  while (i + 2 < keyframes_.size() && t > keyframes_[i + 1].time_s)
    ++i;
  const CameraKeyframe& k1 = keyframes_[i];
  const CameraKeyframe& k2 = keyframes_[i + 1];
  const CameraKeyframe& k0 = keyframes_[i == 0 ? 0 : i - 1];
  const CameraKeyframe& k3 = keyframes_[std::min(i + 2, keyframes_.size() - 1)];
  const double s = (t - k1.time_s) / (k2.time_s - k1.time_s);
  Eigen::Vector3d position =
      catmullRom(k0.position_world_m, k1.position_world_m, k2.position_world_m, k3.position_world_m, s);
  const Eigen::Vector3d look_at =
      catmullRom(k0.look_at_world_m, k1.look_at_world_m, k2.look_at_world_m, k3.look_at_world_m, s);
  const double roll_rad = (k1.roll_deg + s * (k2.roll_deg - k1.roll_deg)) * pi / 180.0;

  Eigen::Matrix3d world_from_camera_rotation =
      lookRotation(look_at - position, up_world_) * Eigen::AngleAxisd(roll_rad, Eigen::Vector3d::UnitZ());
  if (shake_.position_amplitude_m > 0.0 || shake_.rotation_amplitude_deg > 0.0) {
    double wave[6];
    for (int axis = 0; axis < 6; ++axis) {
      const double f1 = shake_.frequency_hz * shake_frequency_scale_[2 * axis];
      const double f2 = 2.3 * shake_.frequency_hz * shake_frequency_scale_[2 * axis + 1];
      wave[axis] = 0.7 * std::sin(2.0 * pi * f1 * t + shake_phase_[2 * axis]) +
                   0.3 * std::sin(2.0 * pi * f2 * t + shake_phase_[2 * axis + 1]);
    }
    position += shake_.position_amplitude_m * Eigen::Vector3d(wave[0], wave[1], wave[2]);
    const double a = shake_.rotation_amplitude_deg * pi / 180.0;
    world_from_camera_rotation = world_from_camera_rotation * Eigen::AngleAxisd(a * wave[3], Eigen::Vector3d::UnitX()) *
                                 Eigen::AngleAxisd(a * wave[4], Eigen::Vector3d::UnitY()) *
                                 Eigen::AngleAxisd(a * wave[5], Eigen::Vector3d::UnitZ());
  }
  Eigen::Isometry3d world_from_camera = Eigen::Isometry3d::Identity();
  world_from_camera.linear() = world_from_camera_rotation;
  world_from_camera.translation() = position;
  return world_from_camera.inverse();
}

std::vector<CameraKeyframe>
retimeForMeanSpeed(std::vector<CameraKeyframe> keyframes, const Eigen::Vector3d& up_world, double mean_speed_m_per_s)
{
  if (!(mean_speed_m_per_s > 0.0) || !std::isfinite(mean_speed_m_per_s))
    throw std::invalid_argument("retimeForMeanSpeed: the speed must be positive");
  const CameraTrajectory path(keyframes, up_world);
  double length_m = 0.0;
  constexpr int samples = 2000;
  Eigen::Vector3d previous = path.cameraFromWorld(path.keyframes().front().time_s).inverse().translation();
  for (int k = 1; k <= samples; ++k) {
    const double t = path.keyframes().front().time_s + path.durationS() * k / samples;
    const Eigen::Vector3d position = path.cameraFromWorld(t).inverse().translation();
    length_m += (position - previous).norm();
    previous = position;
  }
  if (!(length_m > 0.0))
    throw std::invalid_argument("retimeForMeanSpeed: the path has no length");
  const double scale = (length_m / mean_speed_m_per_s) / path.durationS();
  const double start = keyframes.front().time_s;
  for (CameraKeyframe& key : keyframes)
    key.time_s = start + (key.time_s - start) * scale;
  return keyframes;
}

CameraTrajectory
makeHandHeldTrajectory(const Eigen::Vector3d& target_world_m, const Eigen::Vector3d& mean_view_direction_world,
                       const Eigen::Vector3d& up_world, double min_distance_m, double max_distance_m,
                       double max_angle_from_axis_deg, double look_at_jitter_m, int num_keyframes,
                       double mean_speed_m_per_s, std::uint64_t seed, const CameraShake& shake)
{
  if (!(min_distance_m > 0.0) || !(max_distance_m >= min_distance_m) || num_keyframes < 2 ||
      !(mean_speed_m_per_s > 0.0) || !(look_at_jitter_m >= 0.0))
    throw std::invalid_argument("makeHandHeldTrajectory: distances, keyframes, jitter and speed must be positive");
  const Eigen::Vector3d axis = mean_view_direction_world.normalized();
  // Two directions perpendicular to the axis, for the azimuth of each cap sample.
  const Eigen::Vector3d side = axis.unitOrthogonal();
  const Eigen::Vector3d side2 = axis.cross(side);
  const double cos_max = std::cos(max_angle_from_axis_deg * pi / 180.0);
  std::uint64_t state = seed;
  std::vector<CameraKeyframe> keyframes;
  for (int k = 0; k < num_keyframes; ++k) {
    const double cos_theta = 1.0 - uniform(state) * (1.0 - cos_max); // uniform over the cap's area
    const double sin_theta = std::sqrt(std::max(0.0, 1.0 - cos_theta * cos_theta));
    const double phi = 2.0 * pi * uniform(state);
    const Eigen::Vector3d direction = cos_theta * axis + sin_theta * (std::cos(phi) * side + std::sin(phi) * side2);
    const double distance = min_distance_m + uniform(state) * (max_distance_m - min_distance_m);
    CameraKeyframe key;
    key.time_s = k;
    key.position_world_m = target_world_m + distance * direction;
    key.look_at_world_m =
        target_world_m + look_at_jitter_m * Eigen::Vector3d(2.0 * uniform(state) - 1.0, 2.0 * uniform(state) - 1.0,
                                                            2.0 * uniform(state) - 1.0);
    key.roll_deg = 10.0 * (2.0 * uniform(state) - 1.0);
    keyframes.push_back(key);
  }
  return CameraTrajectory(retimeForMeanSpeed(keyframes, up_world, mean_speed_m_per_s), up_world, shake);
}

CameraTrajectory
makeOrbitTrajectory(const Eigen::Vector3d& centre_world_m, const Eigen::Vector3d& up_world, double radius_m,
                    double height_m, double start_deg, double sweep_deg, double speed_m_per_s, const CameraShake& shake)
{
  if (!(radius_m > 0.0) || !(sweep_deg > 0.0) || !(speed_m_per_s > 0.0))
    throw std::invalid_argument("makeOrbitTrajectory: radius, sweep and speed must be positive");
  const Eigen::Vector3d up = up_world.normalized();
  const Eigen::Vector3d x = up.unitOrthogonal(), y = up.cross(x);
  const int steps = std::max(2, static_cast<int>(std::ceil(sweep_deg / 15.0)));
  std::vector<CameraKeyframe> keyframes;
  for (int k = 0; k <= steps; ++k) {
    const double angle = (start_deg + sweep_deg * k / steps) * pi / 180.0;
    CameraKeyframe key;
    key.time_s = k;
    key.position_world_m = centre_world_m + radius_m * (std::cos(angle) * x + std::sin(angle) * y) + height_m * up;
    key.look_at_world_m = centre_world_m;
    keyframes.push_back(key);
  }
  return CameraTrajectory(retimeForMeanSpeed(keyframes, up, speed_m_per_s), up, shake);
}

CameraTrajectory
makeApproachRetreatTrajectory(const Eigen::Vector3d& target_world_m, const Eigen::Vector3d& view_direction_world,
                              const Eigen::Vector3d& up_world, double far_distance_m, double near_distance_m,
                              int sweeps, double speed_m_per_s, const CameraShake& shake)
{
  if (!(near_distance_m > 0.0) || !(far_distance_m > near_distance_m) || sweeps < 1 || !(speed_m_per_s > 0.0))
    throw std::invalid_argument("makeApproachRetreatTrajectory: need 0 < near < far, a sweep and a positive speed");
  const Eigen::Vector3d direction = view_direction_world.normalized();
  std::vector<CameraKeyframe> keyframes;
  for (int k = 0; k <= 2 * sweeps; ++k) {
    CameraKeyframe key;
    key.time_s = k;
    key.position_world_m = target_world_m + (k % 2 == 0 ? far_distance_m : near_distance_m) * direction;
    key.look_at_world_m = target_world_m;
    keyframes.push_back(key);
  }
  // Catmull-Rom through collinear keyframes stays on the line and stops at each turn, as a hand reversing does.
  return CameraTrajectory(retimeForMeanSpeed(keyframes, up_world, speed_m_per_s), up_world, shake);
}

void
renderScene(const SimulatedScene& scene, DepthRenderer& scene_renderer,
            std::vector<std::unique_ptr<DepthRenderer>>& occluder_renderers, const Eigen::Isometry3d& camera_from_world,
            double time_s, DepthFrame& depth, DepthFrame& scratch)
{
  scene_renderer.render(camera_from_world, depth);
  for (std::size_t k = 0; k < scene.occluders.size() && k < occluder_renderers.size(); ++k) {
    Eigen::Isometry3d world_from_occluder;
    if (!scene.occluders[k].worldFromOccluder(time_s, world_from_occluder))
      continue;
    occluder_renderers[k]->render(camera_from_world * world_from_occluder, scratch);
    for (std::size_t i = 0; i < depth.depth_m.size(); ++i)
      if (std::isfinite(scratch.depth_m[i]) && !(depth.depth_m[i] <= scratch.depth_m[i]))
        depth.depth_m[i] = scratch.depth_m[i];
  }
}

SimulatedSequenceSummary
writeSimulatedSequence(const SimulatedSequenceSpec& spec, const std::string& folder, DepthRendererBackend backend,
                       const std::function<void(int)>& on_frame)
{
  const auto start = std::chrono::steady_clock::now();
  if (spec.scene.model.empty())
    throw std::invalid_argument("writeSimulatedSequence: sequence '" + spec.name + "' has an empty model");
  if (spec.num_frames < 1 || !(spec.frame_rate_hz > 0.0))
    throw std::invalid_argument("writeSimulatedSequence: sequence '" + spec.name +
                                "' needs at least one frame and a positive frame rate");
  checkSceneObjects(spec);
  const DepthSensorSimulator simulator(spec.sensor, spec.intrinsics);
  const std::filesystem::path root(folder);
  std::error_code error;
  std::filesystem::create_directories(root / "depth", error);
  if (error)
    throw InputError(folder, 0, "cannot create the sequence folder: " + error.message());

  const TriangleMesh static_scene = spec.scene.staticGeometry();
  DepthRenderer scene_renderer(backend), model_renderer(backend);
  scene_renderer.setModel(static_scene);
  scene_renderer.setIntrinsics(spec.intrinsics);
  model_renderer.setModel(spec.scene.model);
  model_renderer.setIntrinsics(spec.intrinsics);
  std::vector<std::unique_ptr<DepthRenderer>> occluder_renderers;
  for (const MovingOccluder& occluder : spec.scene.occluders) {
    occluder_renderers.push_back(std::make_unique<DepthRenderer>(backend));
    occluder_renderers.back()->setModel(occluder.mesh_m);
    occluder_renderers.back()->setIntrinsics(spec.intrinsics);
  }
  std::vector<std::unique_ptr<DepthRenderer>> object_renderers;
  for (const SceneObject& object : spec.scene.objects) {
    object_renderers.push_back(std::make_unique<DepthRenderer>(backend));
    object_renderers.back()->setModel(object.mesh_object_m);
    object_renderers.back()->setIntrinsics(spec.intrinsics);
  }

  auto open = [&](const char* name) {
    std::ofstream file(root / name);
    if (!file)
      throw InputError((root / name).string(), 0, "cannot be opened for writing");
    return file;
  };
  std::ofstream depth_list = open("depth.txt");
  std::ofstream ground_truth = open("groundtruth.txt");
  std::ofstream frames_csv = open("frames.csv");
  depth_list << "# depth maps simulated by pcl_cad_tracking (" << spec.sensor.name << "), sequence " << spec.name
             << "\n# timestamp filename\n";
  ground_truth << "# ground truth of the simulation: world_from_camera, world = model frame\n"
                  "# timestamp tx ty tz qx qy qz qw\n";
  frames_csv << "frame,timestamp_s,model_pixels,model_coverage,scene_pixels,valid_pixels,speed_m_per_s,"
                "angular_speed_deg_per_s\n";

  SimulatedSequenceSummary summary;
  summary.frames = spec.num_frames;
  summary.min_model_coverage = 1.0;
  summary.object_visible_fraction.assign(spec.scene.objects.size(), std::vector<double>());
  DepthFrame ideal, scratch, model_only, raw, object_only;
  std::size_t scene_pixels_total = 0, lost_pixels_total = 0;
  double speed_sum = 0.0, angular_sum = 0.0;
  Eigen::Isometry3d previous_camera_from_world = Eigen::Isometry3d::Identity();
  const double image_pixels = static_cast<double>(spec.intrinsics.width) * spec.intrinsics.height;
  for (int frame = 0; frame < spec.num_frames; ++frame) {
    const double time_s = spec.trajectory.keyframes().front().time_s + frame / spec.frame_rate_hz;
    const Eigen::Isometry3d camera_from_world = spec.trajectory.cameraFromWorld(time_s);
    renderScene(spec.scene, scene_renderer, occluder_renderers, camera_from_world, time_s, ideal, scratch);
    model_renderer.render(camera_from_world, model_only);
    for (std::size_t k = 0; k < object_renderers.size(); ++k) {
      object_renderers[k]->render(camera_from_world * spec.scene.objects[k].world_from_object, object_only);
      summary.object_visible_fraction[k].push_back(visibleFraction(object_only, ideal));
    }
    // One seed per frame from the sequence's seed, so any frame can be regenerated alone.
    std::uint64_t frame_state = spec.seed * 0x100000001B3ull + static_cast<std::uint64_t>(frame);
    simulator.simulate(ideal, splitMix64(frame_state), raw);

    char name[32];
    std::snprintf(name, sizeof(name), "depth/%06d.png", frame);
    // Fast compression: with zlib's default, encoding was a third of the generation time.
    saveDepthPng((root / name).string(), raw, 5000.0, 1);
    const std::string timestamp = fixed(time_s, 6);
    depth_list << timestamp << ' ' << name << '\n';
    const Eigen::Isometry3d world_from_camera = camera_from_world.inverse();
    const Eigen::Quaterniond q(world_from_camera.linear());
    const Eigen::Vector3d t = world_from_camera.translation();
    ground_truth << timestamp << std::setprecision(9) << std::fixed << ' ' << t.x() << ' ' << t.y() << ' ' << t.z()
                 << ' ' << q.x() << ' ' << q.y() << ' ' << q.z() << ' ' << q.w() << '\n';

    const std::size_t model_pixels = model_only.countValid();
    const std::size_t scene_pixels = ideal.countValid(), valid_pixels = raw.countValid();
    scene_pixels_total += scene_pixels;
    std::size_t lost = 0;
    for (std::size_t i = 0; i < ideal.depth_m.size(); ++i)
      lost += std::isfinite(ideal.depth_m[i]) && !std::isfinite(raw.depth_m[i]) ? 1 : 0;
    lost_pixels_total += lost;
    const double coverage = static_cast<double>(model_pixels) / image_pixels;
    summary.mean_model_coverage += coverage / spec.num_frames;
    summary.min_model_coverage = std::min(summary.min_model_coverage, coverage);
    double speed = 0.0, angular = 0.0;
    if (frame > 0) {
      const PoseError motion = computePoseError(previous_camera_from_world, camera_from_world);
      speed = motion.camera_position_m * spec.frame_rate_hz;
      angular = motion.rotation_deg * spec.frame_rate_hz;
      speed_sum += speed;
      angular_sum += angular;
      summary.max_speed_m_per_s = std::max(summary.max_speed_m_per_s, speed);
      summary.max_angular_speed_deg_per_s = std::max(summary.max_angular_speed_deg_per_s, angular);
    }
    previous_camera_from_world = camera_from_world;
    frames_csv << frame << ',' << timestamp << ',' << model_pixels << ',' << fixed(coverage, 5) << ',' << scene_pixels
               << ',' << valid_pixels << ',' << fixed(speed, 4) << ',' << fixed(angular, 3) << '\n';
    if (on_frame)
      on_frame(frame + 1);
  }
  if (spec.num_frames > 1) {
    summary.mean_speed_m_per_s = speed_sum / (spec.num_frames - 1);
    summary.mean_angular_speed_deg_per_s = angular_sum / (spec.num_frames - 1);
  }
  summary.invalid_ratio =
      scene_pixels_total > 0 ? static_cast<double>(lost_pixels_total) / static_cast<double>(scene_pixels_total) : 0.0;

  saveRosCameraInfoYaml((root / tumCalibrationFileName()).string(), simulator.rawIntrinsics());
  saveMeshPly((root / "model.ply").string(), spec.scene.model);
  if (spec.scene.objects.empty()) {
    // A folder reused for a scene without objects must not keep the last scene's list, which a reader would trust.
    std::filesystem::remove(root / "objects.txt", error);
    if (error)
      throw InputError((root / "objects.txt").string(), 0, "a stale file that cannot be removed: " + error.message());
  } else {
    std::filesystem::create_directories(root / "objects", error);
    if (error)
      throw InputError((root / "objects").string(), 0, "cannot create the objects folder: " + error.message());
    for (const SceneObject& object : spec.scene.objects)
      saveMeshPly((root / "objects" / (object.name + ".ply")).string(), object.mesh_object_m);
    writeObjectsFile(root / "objects.txt", spec.scene.objects);
  }
  savePoseMatrixText((root / "initial_pose.txt").string(),
                     spec.trajectory.cameraFromWorld(spec.trajectory.keyframes().front().time_s));
  std::ofstream about = open("sequence.txt");
  const DepthSensorModel& m = spec.sensor;
  about << "sequence " << spec.name << ": " << spec.description << "\nscene " << spec.scene.name << ": model "
        << spec.scene.model.numTriangles() << " triangles, unmodelled " << spec.scene.unmodelled.numTriangles()
        << " triangles, " << spec.scene.occluders.size() << " moving occluder(s)\n";
  if (!spec.scene.objects.empty()) {
    about << "objects " << spec.scene.objects.size() << " (objects.txt):";
    for (const SceneObject& object : spec.scene.objects)
      about << ' ' << object.name << " (" << object.mesh_object_m.numTriangles() << " triangles"
            << (object.symmetric ? ", symmetric)" : ")");
    about << '\n';
  }
  about << "frames " << spec.num_frames << " at " << spec.frame_rate_hz << " Hz, seed " << spec.seed << "\n"
        << "sensor " << m.name << ": range " << m.min_depth_m << "-" << m.max_depth_m << " m, baseline " << m.baseline_m
        << " m, disparity focal " << m.disparity_focal_px << " px, disparity step " << m.disparity_step_px
        << " px, axial sigma " << m.axial_sigma_constant_m << " + " << m.axial_sigma_quadratic_per_m << " (z - "
        << m.axial_sigma_origin_m << ")^2 m, disparity sigma " << m.disparity_sigma_px << " px, lateral sigma "
        << m.lateral_sigma_px << " px, edge fattening " << m.edge_fattening_px << " px, shadows "
        << (m.occlusion_shadows ? "on" : "off") << ", flying pixels " << m.flying_pixel_probability << ", holes "
        << m.hole_fraction << ", incidence dropout " << m.incidence_dropout_start_deg << "-" << m.max_incidence_deg
        << " deg, output step " << m.output_step_m << " m, distortion k1 " << m.distortion.k1 << " k2 "
        << m.distortion.k2 << " p1 " << m.distortion.p1 << " p2 " << m.distortion.p2 << " k3 " << m.distortion.k3
        << "\n"
        << "camera speed mean " << summary.mean_speed_m_per_s << " m/s (max " << summary.max_speed_m_per_s
        << "), angular mean " << summary.mean_angular_speed_deg_per_s << " deg/s (max "
        << summary.max_angular_speed_deg_per_s << ")\n";
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return summary;
}

} // namespace cad_tracking
} // namespace pcl
