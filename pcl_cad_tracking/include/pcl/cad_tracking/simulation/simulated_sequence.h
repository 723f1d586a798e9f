#pragma once

#include <pcl/cad_tracking/camera/camera_intrinsics.h>
#include <pcl/cad_tracking/model/triangle_mesh.h>
#include <pcl/cad_tracking/renderer/depth_renderer.h>
#include <pcl/cad_tracking/simulation/depth_sensor_model.h>

#include <Eigen/Geometry>

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace pcl {
namespace cad_tracking {

/** \brief Geometry that passes in front of the camera for a while, as a hand or a tool would: `mesh_m` (in its own
 * frame) translated from `start_world_m` to `end_world_m` between `start_s` and `end_s`, absent outside. */
struct MovingOccluder
{
  TriangleMesh mesh_m;
  Eigen::Vector3d start_world_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d end_world_m = Eigen::Vector3d::Zero();
  double start_s = 0.0;
  double end_s = 0.0;

  /** \brief Where the occluder is at `time_s` (world_from_occluder), or false while it is absent. */
  bool worldFromOccluder(double time_s, Eigen::Isometry3d& world_from_occluder) const;
};

/** \brief One object of a scene with several: its mesh in its own frame and where it stands in the world. Objects
 * are static in the world (the camera moves), so the ground truth of each is camera_from_world * world_from_object. */
struct SceneObject
{
  std::string name; ///< [A-Za-z0-9_.-]+, unique in its scene: it names objects/NAME.ply and a line of objects.txt
  TriangleMesh mesh_object_m;
  Eigen::Isometry3d world_from_object = Eigen::Isometry3d::Identity(); ///< rigid, metres
  bool symmetric = false; ///< a shape with rotational symmetries (a cube): pose errors should be ADD-S
};

/** \brief The union of `objects`, each placed by its world_from_object, in their order: what SimulatedScene::model
 * must be for a scene with objects. */
TriangleMesh objectsInWorld(const std::vector<SceneObject>& objects);

/** \brief What a simulated camera sees. The world frame is the model frame: ground truth is camera_from_model. */
struct SimulatedScene
{
  std::string name;
  TriangleMesh model; ///< the CAD model the tracker is given
  /** Several objects, each with its own model and ground truth. When non-empty, `model` is objectsInWorld(objects):
   * the static set of objects as one rigid body, so that model.ply, the coverage figures and a one-object tracker run
   * on the folder keep their meaning; `real_object` must then be empty. */
  std::vector<SceneObject> objects;
  /** The object as it really is, where it differs from its CAD model (Target 2's console); empty: it is `model`. */
  TriangleMesh real_object;
  TriangleMesh unmodelled; ///< static geometry the model lacks: the table, distractors, parts the CAD model misses
  std::vector<MovingOccluder> occluders;

  /** \brief What the camera sees apart from the occluders: the real object (or the model) and the unmodelled
   * geometry, in one mesh. */
  TriangleMesh staticGeometry() const;
};

/** \brief The model axis (+-x, +-y or +-z) nearest to the image's up direction (minus the camera's y) at
 * `camera_from_model`: the up of a model standing on a table, seen by a camera held upright. */
Eigen::Vector3d modelAxisNearestImageUp(const Eigen::Isometry3d& camera_from_model);

/** \brief A square table of half side `half_size_m`, perpendicular to `up_model` 1 mm below the model's lowest point
 * along it, centred under the centre of the model's bounding box: geometry a scene has and a CAD model lacks.
 * \throws std::invalid_argument for an empty model or a non-positive size */
TriangleMesh tableUnderModel(const TriangleMesh& model, const Eigen::Vector3d& up_model, double half_size_m);

/** \brief A pose the camera passes through at `time_s`: at `position_world_m`, looking at `look_at_world_m`, rolled
 * by `roll_deg` about its optical axis. */
struct CameraKeyframe
{
  double time_s = 0.0;
  Eigen::Vector3d position_world_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d look_at_world_m = Eigen::Vector3d::UnitX();
  double roll_deg = 0.0;
};

/** \brief The tremor of a hand-held camera on top of its path: a sum of sinusoids per axis (two each, frequencies
 * around `frequency_hz`, phases from the seed), so it is smooth and deterministic. */
struct CameraShake
{
  double position_amplitude_m = 0.0;   ///< per axis
  double rotation_amplitude_deg = 0.0; ///< per camera axis
  double frequency_hz = 1.5;
  std::uint64_t seed = 1;
};

/** \brief A smooth camera path through keyframes: Catmull-Rom splines of the positions and look-at points over the
 * keyframe index, each interval covered at its own pace (short intervals are fast segments), plus CameraShake.
 * Orientation: optical axis towards the look-at point, image up towards `up_world` (the camera's y axis, which points
 * down in the image, as close to -up_world as the optical axis allows), then the roll. */
class CameraTrajectory
{
public:
  CameraTrajectory() = default;
  /** \throws std::invalid_argument for fewer than two keyframes, times not increasing, or a keyframe looking at its
   *  own position or straight along up_world */
  CameraTrajectory(std::vector<CameraKeyframe> keyframes, const Eigen::Vector3d& up_world,
                   const CameraShake& shake = CameraShake());

  double durationS() const;
  Eigen::Isometry3d cameraFromWorld(double time_s) const;
  const std::vector<CameraKeyframe>& keyframes() const
  {
    return keyframes_;
  }

private:
  std::vector<CameraKeyframe> keyframes_;
  Eigen::Vector3d up_world_ = Eigen::Vector3d::UnitZ();
  CameraShake shake_;
  double shake_phase_[12] = {};
  double shake_frequency_scale_[12] = {};
};

/** \brief Smooth random hand-held motion around a target: `num_keyframes` random camera positions on a spherical
 * cap around `target_world_m` (distance in [min_distance_m, max_distance_m], within `max_angle_from_axis_deg` of
 * `mean_view_direction_world`, the direction from the target to the camera), each looking at the target displaced by
 * up to `look_at_jitter_m`, timed so that the mean speed along the path is `mean_speed_m_per_s`.
 * \throws std::invalid_argument for non-positive speeds or distances */
CameraTrajectory makeHandHeldTrajectory(const Eigen::Vector3d& target_world_m,
                                        const Eigen::Vector3d& mean_view_direction_world,
                                        const Eigen::Vector3d& up_world, double min_distance_m, double max_distance_m,
                                        double max_angle_from_axis_deg, double look_at_jitter_m, int num_keyframes,
                                        double mean_speed_m_per_s, std::uint64_t seed,
                                        const CameraShake& shake = CameraShake());

/** \brief An orbit: the camera circles `centre_world_m` at `radius_m` and `height_m` above it (along up_world), from
 * `start_deg` through `sweep_deg` (counter-clockwise seen from above), looking at the centre, at
 * `speed_m_per_s` along the circle. One keyframe every 15 degrees.
 * \throws std::invalid_argument for a non-positive radius, sweep or speed */
CameraTrajectory makeOrbitTrajectory(const Eigen::Vector3d& centre_world_m, const Eigen::Vector3d& up_world,
                                     double radius_m, double height_m, double start_deg, double sweep_deg,
                                     double speed_m_per_s, const CameraShake& shake = CameraShake());

/** \brief Approach and retreat: from `far_distance_m` along `view_direction_world` (from the target to the camera)
 * straight in to `near_distance_m` and back out, `sweeps` times, looking at the target, at `speed_m_per_s`. With a
 * near distance under the sensor's minimum range the frames lose their data, as a real sensor's do.
 * \throws std::invalid_argument for distances not 0 < near < far, no sweep or a non-positive speed */
CameraTrajectory makeApproachRetreatTrajectory(const Eigen::Vector3d& target_world_m,
                                               const Eigen::Vector3d& view_direction_world,
                                               const Eigen::Vector3d& up_world, double far_distance_m,
                                               double near_distance_m, int sweeps, double speed_m_per_s,
                                               const CameraShake& shake = CameraShake());

/** \brief Re-times keyframes so that the path through them is travelled at `mean_speed_m_per_s` on average, keeping
 * the ratios between the intervals' speeds (their fast segments). */
std::vector<CameraKeyframe> retimeForMeanSpeed(std::vector<CameraKeyframe> keyframes, const Eigen::Vector3d& up_world,
                                               double mean_speed_m_per_s);

/** \brief A sequence to simulate: scene, camera path, sensor. */
struct SimulatedSequenceSpec
{
  std::string name;
  SimulatedScene scene;
  CameraTrajectory trajectory;
  DepthSensorModel sensor;
  CameraIntrinsics intrinsics; ///< pinhole; the raw frames get the sensor's distortion
  int num_frames = 0;
  double frame_rate_hz = 30.0;
  std::uint64_t seed = 1;
  std::string description; ///< what the sequence is for, written into its sequence.txt
};

/** \brief Per-sequence figures of a simulation run, in metres, degrees and seconds. */
struct SimulatedSequenceSummary
{
  int frames = 0;
  double mean_speed_m_per_s = 0.0;
  double max_speed_m_per_s = 0.0;
  double mean_angular_speed_deg_per_s = 0.0;
  double max_angular_speed_deg_per_s = 0.0;
  /** Pixels the model covers (model-only render) over all frames, relative to the image, mean and minimum. */
  double mean_model_coverage = 0.0;
  double min_model_coverage = 0.0;
  /** Of the pixels where the ideal scene has a surface, the fraction the sensor delivers no depth for. */
  double invalid_ratio = 0.0;
  /** Per scene object (SimulatedScene::objects' order), per frame: of the pixels the object covers rendered alone,
   * the fraction where it is the nearest surface of the ideal scene (not hidden by another object, the unmodelled
   * geometry or an occluder); 0 while it is out of view. Empty for a scene without objects. */
  std::vector<std::vector<double>> object_visible_fraction;
  double seconds = 0.0; ///< wall time of the whole generation
};

/** \brief Renders, simulates and writes a sequence in the TUM RGB-D layout that openTumSequence() reads:
 * `depth/NNNNNN.png` (16-bit, 5000 units per metre as TUM's), `depth.txt`, `groundtruth.txt` (world_from_camera, the
 * world being the model frame), `depth_camera.yaml` (ROS camera_info with the sensor's distortion), `model.ply` (the
 * model the tracker is given), `initial_pose.txt` (camera_from_model of frame 0, 4x4), `frames.csv` (per frame: model
 * coverage, valid pixels, camera speed) and `sequence.txt` (what was simulated, seed and sensor parameters). A scene
 * with objects adds `objects/NAME.ply` (each object's mesh in its own frame) and `objects.txt`: two comment lines, then
 * per object `NAME objects/NAME.ply` and world_from_object as 16 numbers (4x4 row-major, metres, shortest text that
 * reads back exactly), then the word `symmetric` where it is; a scene without objects removes a stale objects.txt.
 * \param[in] spec the sequence
 * \param[in] folder created if missing; existing files of the same names are replaced
 * \param[in] backend the renderer (SOFTWARE needs no display)
 * \param[in] on_frame called after each frame with the number of frames done (for a progress bar); may be empty
 * \throws std::invalid_argument for an empty model or no frames, or objects with a bad or repeated name, an empty
 *         mesh, a placement that is not rigid, a model other than objectsInWorld(objects) or a real_object beside
 *         them; InputError when a file cannot be written */
SimulatedSequenceSummary writeSimulatedSequence(const SimulatedSequenceSpec& spec, const std::string& folder,
                                                DepthRendererBackend backend = DepthRendererBackend::SOFTWARE,
                                                const std::function<void(int)>& on_frame = {});

/** \brief Renders one frame of a scene at `camera_from_world` and time `time_s`: the nearest of the static scene
 * (model and unmodelled geometry) and the occluders present then. Renderers are set up by the caller:
 * `scene_renderer` holds staticGeometry(), `occluder_renderers[i]` holds occluder i's mesh. */
void renderScene(const SimulatedScene& scene, DepthRenderer& scene_renderer,
                 std::vector<std::unique_ptr<DepthRenderer>>& occluder_renderers,
                 const Eigen::Isometry3d& camera_from_world, double time_s, DepthFrame& depth, DepthFrame& scratch);

} // namespace cad_tracking
} // namespace pcl
