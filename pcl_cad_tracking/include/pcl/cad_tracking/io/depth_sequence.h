#pragma once

#include <pcl/cad_tracking/camera/camera_intrinsics.h>
#include <pcl/cad_tracking/depth/depth_frame.h>
#include <pcl/cad_tracking/depth/frame_source.h>
#include <pcl/cad_tracking/io/visp_castle_simu.h>
#include <pcl/cad_tracking/model/cad_model_io.h>
#include <pcl/memory.h>

#include <Eigen/Geometry>

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace pcl {
namespace cad_tracking {

/** \brief Which way a set of Brown-Conrady coefficients maps normalized image coordinates.
 *
 * The polynomial is the same in both cases (OpenCV's form and coefficient order k1, k2, p1, p2, k3, see
 * BrownConradyDistortion); what differs is which side of the lens it takes as input. */
enum class DistortionDirection {
  /** OpenCV, ROS `plumb_bob`, librealsense `RS2_DISTORTION_BROWN_CONRADY`: the polynomial maps the ideal pinhole
   * coordinates of a 3D point to where it appears in the raw image, so projection is a direct evaluation and
   * undistorting a raw pixel needs an inversion. */
  undistorted_to_distorted,
  /** librealsense `RS2_DISTORTION_INVERSE_BROWN_CONRADY`, used by the Intel F200 and SR300 depth and infrared
   * streams: the polynomial maps a raw pixel's normalized coordinates to ideal pinhole coordinates, so
   * back-projecting raw depth is a direct evaluation and projecting a point into the raw image needs an inversion. */
  distorted_to_undistorted
};

/** \brief A sensor's lens distortion exactly as the sensor (or its SDK) states it, direction included.
 *
 * CameraIntrinsics::distortion can only hold the undistorted_to_distorted direction; sequences whose sensor uses
 * the other one keep the exact model here (DepthSequence::sensorDistortion()) and put an approximation fitted with
 * fitForwardBrownConrady() into their intrinsics. */
struct SensorDistortion
{
  BrownConradyDistortion coefficients; ///< k1, k2, p1, p2, k3 in OpenCV's order and polynomial form
  DistortionDirection direction = DistortionDirection::undistorted_to_distorted;

  /** \brief Raw (distorted) normalized coordinates -> ideal pinhole ones: a direct evaluation of the polynomial for
   * distorted_to_undistorted, a Newton inversion of it otherwise. */
  Eigen::Vector2d undistort(const Eigen::Vector2d& distorted_xy) const;

  /** \brief Ideal pinhole normalized coordinates -> raw (distorted) ones: a direct evaluation for
   * undistorted_to_distorted, a Newton inversion otherwise. */
  Eigen::Vector2d distort(const Eigen::Vector2d& undistorted_xy) const;
};

/** \brief Solves polynomial(x) = target for x, where polynomial is `coefficients.distort()`, by Newton's method
 * with the analytic Jacobian, starting from `target`.
 *
 * BrownConradyDistortion::undistort() iterates x <- x + (target - distort(x)), which converges only while the
 * eigenvalues of the polynomial's Jacobian stay in (0, 2), and slowly near either end. That is fine for forward
 * coefficients of depth sensors, but inverting the SR300's inverse-direction polynomial (what projecting a point into
 * a raw SR300 image needs) meets eigenvalues near 1.9 in the image corners, where its 20 steps leave errors of up to
 * 19 px. Newton's method reaches 1e-12 there in a few steps.
 * \param[in] coefficients the polynomial
 * \param[in] target normalized coordinates to reach
 * \return x, or NaNs when the iteration does not reach 1e-12 (far outside the image, beyond the polynomial's
 *         turning point) */
Eigen::Vector2d invertBrownConrady(const BrownConradyDistortion& coefficients, const Eigen::Vector2d& target);

/** \brief How well forward (undistorted_to_distorted) coefficients reproduce a sensor's distortion. */
struct ForwardDistortionFit
{
  BrownConradyDistortion forward; ///< coefficients in CameraIntrinsics' (OpenCV's) direction
  double rms_residual_px = 0.0;   ///< over the sampled raw pixels: |K forward(undistort(p)) - p|, in pixels
  double max_residual_px = 0.0;   ///< the largest of those, in pixels (an image corner)
};

/** \brief Fits undistorted_to_distorted coefficients to `sensor` by linear least squares in raw pixel units.
 *
 * Samples every `step_px`-th raw pixel of `pinhole`'s image plus the whole border, maps each through
 * sensor.undistort(), and finds the forward coefficients that map the results back onto the raw pixels (the
 * polynomial is linear in its coefficients, so the fit is exact least squares, not an iteration). A sensor already
 * in the forward direction is returned as is with zero residual.
 * \param[in] sensor the exact model
 * \param[in] pinhole fx, fy, cx, cy, width and height of the raw image (its distortion is ignored)
 * \param[in] step_px sampling step in pixels, at least 1
 * \throws std::invalid_argument for invalid intrinsics or step */
ForwardDistortionFit fitForwardBrownConrady(const SensorDistortion& sensor, const CameraIntrinsics& pinhole,
                                            int step_px = 4);

/** \brief A sequence of depth frames from one depth camera, with what is known about it: intrinsics, an initial
 * pose, per-frame ground truth and the CAD model to track. A FrameSource (next() streams it from frame 0) with random
 * access added: frame(i), frameHeader(i), size().
 *
 * Frames are loaded on demand and independently of each other: frame(i) reads only frame i's file, so a missing or
 * corrupt file makes that one frame fail (InputError naming the file) while every other frame still loads; a caller
 * that reports the failure and moves on processes the rest of the sequence. frame() keeps no state and may be called
 * from several threads at once; next() and seek() move the one stream position the sequence keeps, so a thread that
 * streams needs the sequence to itself. */
/** \brief One object of a scene of several that a sequence names (a TUM folder's objects.txt): each object's pose is
 * fixed in the sequence's world, so its ground truth is camera_from_object = camera_from_world * world_from_object. */
struct SceneObjectEntry
{
  std::string name;  ///< [A-Za-z0-9_.-]+, unique within the scene: it names the object's outputs
  CadModelPart model; ///< the object's model, in its own frame
  Eigen::Isometry3d world_from_object = Eigen::Isometry3d::Identity();
  /** The object looks the same under some rotations (a cube, a cylinder): it is judged by ADD-S rather than by the
   * pose error, which a symmetric pose would inflate. */
  bool symmetric = false;
};

class DepthSequence : public FrameSource
{
public:
  using Ptr = pcl::shared_ptr<DepthSequence>;
  using ConstPtr = pcl::shared_ptr<const DepthSequence>;

  ~DepthSequence() override = default;

  /** \brief A short label for tables and file names, e.g. "castle-simu". */
  std::string name() const override = 0;

  /** \brief Number of frames, including any whose file turns out missing or corrupt when loaded. */
  virtual int size() const = 0;

  /** \brief size(): a sequence's length is always known. */
  std::optional<int> length() const final
  {
    return size();
  }

  /** \brief Intrinsics of the depth images, pixel centres at integers, with depth_scale_m_per_unit the metres per
   * raw unit of the sensor's files. Their distortion is in OpenCV's direction; see sensorDistortion(). */
  CameraIntrinsics intrinsics() const override = 0;

  /** \brief The sensor's distortion as the sensor states it. Default: intrinsics().distortion, forward direction. */
  virtual SensorDistortion sensorDistortion() const;

  /** \brief A known pose of the depth camera at frame 0, camera_from_model, to start tracking from. */
  std::optional<Eigen::Isometry3d> initialCameraFromModel() const override = 0;

  /** \brief True when at least one frame carries a ground-truth pose. */
  bool hasGroundTruth() const override = 0;

  /** \brief The CAD model parts to track, placed in the model frame; empty when the sequence does not say. */
  virtual std::vector<CadModelPart> modelParts() const
  {
    return {};
  }

  /** \brief The objects of a scene of several, each with its own model and fixed world pose; empty for a
   * one-object sequence (the usual case: then modelParts() is the object). */
  virtual std::vector<SceneObjectEntry> sceneObjects() const
  {
    return {};
  }

  /** \brief Loads frame `index`.
   * \throws std::out_of_range for an index outside [0, size())
   * \throws InputError naming the frame's file when it is missing, corrupt, or not of intrinsics()' width and
   *         height */
  SequenceFrame frame(int index) const;

  /** \brief What is known of frame `index` without reading its depth: index, timestamp, path and ground truth, with
   * an empty `depth`; so that a frame whose file cannot be read still carries its timestamp (e.g. in a trajectory).
   * \throws std::out_of_range for an index outside [0, size()) */
  SequenceFrame frameHeader(int index) const;

  /** \brief frame(index) as a stream hands it out: a file that cannot be read (InputError) gives frameHeader(index)
   * with SequenceFrame::read_error set instead of an exception. next() reads through it.
   * \throws std::out_of_range for an index outside [0, size()) */
  SequenceFrame readFrame(int index) const;

  /** \brief The frame at the stream position (readFrame()), which then moves on by one; false after the last frame.
   * The position starts at 0; seek() moves it. */
  bool next(SequenceFrame& frame) override;

  /** \brief "the last of the N frames was read" once next() has returned false; empty before. */
  std::string endReason() const override;

  /** \brief Sets the index next() reads next, in [0, size()] (size(): the stream is at its end).
   * \throws std::out_of_range outside that range */
  void seek(int index);

  /** \brief The index next() reads next. */
  int position() const
  {
    return position_;
  }

protected:
  /** \brief Reads frame `index` (already range-checked); frame() then checks its size against intrinsics(). */
  virtual SequenceFrame loadFrame(int index) const = 0;

  /** \brief frameHeader()'s part, `index` already range-checked. Readers that know timestamps and ground truth
   * without the depth file override it; this default knows only the index (timestamp 0). */
  virtual SequenceFrame loadFrameHeader(int index) const;

private:
  int position_ = 0; ///< next()'s stream position
  bool ended_ = false;
};

/** \brief Size of an image, in pixels. */
struct ImageSize
{
  int width = 0;
  int height = 0;
};

/** \brief Width and height of a depth image file read from its header alone, without decoding the pixels.
 *
 * Used to size intrinsics given without an image size. By extension (case-insensitive): `.png` (the IHDR chunk),
 * `.pcd` (the WIDTH and HEIGHT header lines), `.bin` (ViSP's two uint32 header words).
 * \throws InputError naming the file when it is missing, of another extension, or its header is unreadable */
ImageSize readDepthImageSize(const std::string& path);

/** \brief Where a reader whose files carry no calibration (TUM RGB-D, PCD folders) takes its intrinsics from:
 * given values or a calibration file, exactly one of the two. */
struct IntrinsicsSource
{
  /** \brief Given intrinsics; width and height 0 mean "from the first frame's header". */
  std::optional<CameraIntrinsics> intrinsics;
  /** \brief Or a calibration file for loadCameraIntrinsics() (ROS YAML, ViSP XML), sized by the first frame. */
  std::string path;

  /** \brief The intrinsics, validated. Width and height, where they are needed, come from the header of the first
   * of `frame_paths` whose header reads (readDepthImageSize()), so that one bad file does not stop a sequence.
   * \param[in] frame_paths the sequence's frame files, in order
   * \param[in] what names the sequence in messages
   * \throws std::invalid_argument when neither or both sources are set, or given intrinsics fail validate()
   * \throws InputError from the calibration file, or naming the first frame when no frame header reads */
  CameraIntrinsics resolve(const std::vector<std::string>& frame_paths, const std::string& what) const;
};

/** \brief ViSP's `mbt-depth/Castle-simu` (CastleSimuDataset): 40 rendered frames with exact ground truth, the
 * depth camera's camera_from_model per frame. The initial pose is frame 0's ground truth. The dataset states no
 * frame rate; timestamps are index / 30 Hz, a nominal rate. Model: CastleSimuDataset::modelParts().
 * \throws InputError when the folder is not a Castle-simu folder */
std::unique_ptr<DepthSequence> openCastleSimuSequence(const std::string& root = CastleSimuDataset::defaultRoot());

/** \brief /usr/share/visp-images-data/ViSP-images/mbt-depth/castel */
std::string vispCastelDefaultRoot();

/** \brief The castel SR300's depth-stream distortion exactly as librealsense states it (coeffs k1, k2, p1, p2, k3 =
 * 0.165056542, -0.0508309528, 0.00435937941, 0.00541406544, 0.250085592, inverse Brown-Conrady), from ViSP's example
 * for the sequence; the `sr300` sensor preset uses its forward fit. */
SensorDistortion vispCastelSensorDistortion();

/** \brief ViSP's `mbt-depth/castel`: 30 real Intel SR300 depth frames (`castel/depth_image_%04d.bin`, 640x480,
 * 0.000124986647 m per unit) of the castle model `chateau.cao` (floor, tower, front door and slope), no ground
 * truth. See datasets/README.md for where each number comes from.
 *
 * - Intrinsics: fx 476.0536499, fy 476.0535889, cx 311.4845581, cy 246.2832184 (librealsense's pixel centres are at
 *   integers, like ours). The SR300 depth stream's distortion is inverse Brown-Conrady (distorted_to_undistorted),
 *   kept exactly in sensorDistortion(); intrinsics().distortion holds forward coefficients fitted to it with
 *   fitForwardBrownConrady() (per pixel: median 0.24 px, 99 % within 0.93 px, 2.75 px in the corners).
 * - Initial pose: ViSP's initial depth-camera pose for this sequence, translation (0.04431452054, 0.09294637757,
 *   0.3357760654) m, theta-u (-2.677922443, 0.121297639, -0.6028463357) rad, camera_from_model.
 * - Frames: every `depth_image_NNNN.bin` in `castel/` (the folder also holds `image_NNNN.pgm`, not counted); size()
 *   is the highest number + 1, so a gap in the numbering becomes a frame that fails to load, not a shifted index.
 *   Timestamps are index / 30 Hz, a nominal rate (the dataset states none).
 * \param[in] root the `castel` folder holding `chateau.cao` and the `castel/` frame folder
 * \throws InputError when `root/castel` is not a folder or holds no depth_image_*.bin */
std::unique_ptr<DepthSequence> openVispCastelSequence(const std::string& root = vispCastelDefaultRoot());

/** \brief The most bytes a TUM folder's `depth.txt` or `groundtruth.txt` may have (256 MiB): both are read whole
 * before they are parsed. A depth.txt line is about 46 bytes and a ground-truth line about 90, so the cap holds
 * 3 million ground-truth lines, 8 hours of TUM's 100 Hz motion capture (TUM's longest sequence is 2 minutes, 1e6
 * lines about 90 MB); a file larger than that is a wrong path, a sparse file or worse, and reading it line by line
 * used to allocate until memory ran out (a link to /dev/zero: 16.8 GB). */
constexpr std::uint64_t max_tum_list_file_bytes = std::uint64_t{256} << 20;

/** \brief Options of openTumSequence(). */
struct TumSequenceOptions
{
  /** Required unless the folder holds tumCalibrationFileName(); TUM's recommended values for its registered depth:
   * tumDefaultIntrinsics(). */
  IntrinsicsSource intrinsics;
  double depth_units_per_metre = 5000.0; ///< raw PNG units per metre; 5000 in all TUM RGB-D sequences
  /** \brief A ground-truth pose is associated with a depth frame when their timestamps differ by strictly less than
   * this; 0.02 s is the default `--max_difference` of TUM's associate.py. */
  double max_ground_truth_time_difference_s = 0.02;
};

/** \brief "depth_camera.yaml": the intrinsics file a TUM-layout folder may hold (see openTumSequence()). */
inline const char*
tumCalibrationFileName()
{
  return "depth_camera.yaml";
}

/** \brief "model.ply": the CAD model file a TUM-layout folder may hold (see openTumSequence()). */
inline const char*
tumModelFileName()
{
  return "model.ply";
}

/** \brief "objects.txt": the scene file a TUM-layout folder may hold when it shows several objects (see
 * openTumSequence()). */
inline const char*
tumSceneObjectsFileName()
{
  return "objects.txt";
}

/** \brief The most bytes objects.txt may have (1 MiB: a line per object, about 300 bytes each). */
constexpr std::uint64_t max_scene_objects_file_bytes = std::uint64_t{1} << 20;

/** \brief fx = fy = 525, cx = 319.5, cy = 239.5, 640x480, 0.0002 m per unit: what TUM recommends for its depth
 * images, which the Kinect's driver registered to the colour camera (so the colour camera's ground truth applies). */
CameraIntrinsics tumDefaultIntrinsics();

/** \brief A sequence in the TUM RGB-D benchmark's layout.
 *
 * - `depth.txt`: one frame per line, `timestamp filename` (seconds; a path relative to the folder); lines starting
 *   with `#` and blank lines are skipped. Timestamps must increase. Frames are the lines, in order.
 * - The depth files: 16-bit PNG, options.depth_units_per_metre raw units per metre (loadDepthPng()).
 * - `groundtruth.txt` (optional): `timestamp tx ty tz qx qy qz qw`, the colour camera's position and orientation in
 *   the motion-capture world, i.e. world_from_camera, the quaternion normalised (it must be within 1e-3 of unit
 *   length). Our poses are camera_from_model with the model frame = TUM's world, so each frame's ground truth is
 *   the inverse: camera_from_world = world_from_camera^-1. Each depth frame takes the ground-truth line of nearest
 *   timestamp (ties: the earlier) when the difference is below max_ground_truth_time_difference_s; otherwise it has
 *   none. Unlike associate.py, which matches the two lists one-to-one greedily, a line may serve several frames;
 *   with TUM's 100 Hz ground truth against 30 Hz depth both give the same pairs.
 * - initialCameraFromModel(): frame 0's ground truth, when it has one.
 * - Two optional files of this project's own (pcl_cad_simulate writes them; TUM's sequences have neither): the
 *   intrinsics as `depth_camera.yaml` (tumCalibrationFileName(), ROS camera_info YAML), used when `options` gives
 *   no intrinsics, and the CAD model as `model.ply` (tumModelFileName()), in the ground truth's world frame, which
 *   modelParts() then returns. Without it there is no CAD model.
 * - A third such file for scenes of several objects: `objects.txt` (tumSceneObjectsFileName()), one object per line,
 *   `NAME MODEL_FILE` and world_from_object as 16 numbers (4x4 row-major, metres, a rigid transform as
 *   parsePoseText() checks it), optionally followed by the word `symmetric`; MODEL_FILE relative to the folder (or
 *   absolute); `#` comments and blank lines skipped; names [A-Za-z0-9_.-]+ and unique. sceneObjects() returns them.
 * Every one of these files must be a regular file (a FIFO, a device or a link to /dev/zero in the place of one is
 * refused in words before it is opened, not skipped), depth.txt and groundtruth.txt at most max_tum_list_file_bytes.
 * \throws InputError with path and line for a missing folder or depth.txt, for one of the files above that is not a
 * regular file or is too large, and for malformed lines
 * \throws std::invalid_argument for missing intrinsics or non-positive options */
std::unique_ptr<DepthSequence> openTumSequence(const std::string& folder, const TumSequenceOptions& options);

/** \brief Options of openPcdFolderSequence(). */
struct PcdFolderOptions
{
  IntrinsicsSource intrinsics;     ///< required: the clouds' fx, fy, cx, cy (width and height may come from them)
  double frames_per_second = 30.0; ///< timestamps are index / frames_per_second
};

/** \brief A folder of organized PCD clouds (loadOrganizedPcd()), one frame per file, camera frame, metres.
 *
 * Frames are the folder's `*.pcd` files (extension case-insensitive) in natural order: runs of digits compare as
 * numbers, so `frame_2.pcd` precedes `frame_10.pcd` whether or not the numbers are zero-padded, and names that
 * differ only in padding fall back to plain byte order. No ground truth, no initial pose, no model.
 * The intrinsics are not estimated from the points (organized clouds of a pinhole camera would allow it); they must
 * be given, which also keeps a cloud from a different camera from passing silently.
 * \throws InputError for a missing folder or one without .pcd files
 * \throws std::invalid_argument for missing intrinsics or a non-positive frame rate */
std::unique_ptr<DepthSequence> openPcdFolderSequence(const std::string& folder, const PcdFolderOptions& options);

/** \brief Options of a live camera (openOpenNi2Camera() in io/oni_io.h). */
struct LiveCameraOptions
{
  int max_frames = 0;           ///< frames to take before the stream ends; 0: until the camera stops
  double frame_timeout_s = 3.0; ///< no new frame for this long: the camera has stopped (the stream's end)
};

/** \brief Options of openDepthSequence() and openFrameSource(); each applies only to the kinds of sequence named. */
struct DepthSequenceOptions
{
  /** TUM and PCD folders (required there); for the ViSP datasets, when set, replaces the dataset's own intrinsics
   * (sized by its frames: a file or values stating another size are an error naming both; the depth scale stays
   * the dataset's) */
  IntrinsicsSource intrinsics;
  double tum_depth_units_per_metre = 5000.0;            ///< TUM
  double tum_max_ground_truth_time_difference_s = 0.02; ///< TUM
  double pcd_frames_per_second = 30.0;                  ///< PCD folders
  LiveCameraOptions live_camera;                        ///< `openni2`, `openni2:URI`
};

/** \brief Opens the dataset a command line names, with random access. `spec` is one of
 * - `castle-simu` or `castel`: ViSP's sequence at its Debian location (visp-images-data); a folder of one of these
 *   names in the working directory is reached as `./castel`;
 * - a file ending in `.oni` (any case): an OpenNI2 recording, played back by openOniSequence() (io/oni_io.h) with
 *   `options.intrinsics` used when the recording has no sidecar `FILE.oni.yaml`;
 * - a folder, recognised by its content, checked in this order: a Castle-simu root (`Depth/` and `CameraPose/`), a
 *   castel root (a `castel/` frame folder), a TUM RGB-D folder (`depth.txt`), a folder of `*.pcd` files.
 * A live camera (`openni2`, `openni2:URI`) is a stream without random access: openFrameSource() opens it.
 * \throws InputError naming `spec` when it is neither a dataset name nor a folder, or a folder of none of these
 *         kinds, and whatever the chosen reader throws
 * \throws std::invalid_argument for a live camera's spec (naming openFrameSource()) */
std::unique_ptr<DepthSequence> openDepthSequence(const std::string& spec,
                                                 const DepthSequenceOptions& options = DepthSequenceOptions());

/** \brief True for the specs openFrameSource() opens as a live camera: `openni2` and `openni2:URI`. */
bool isLiveCameraSpec(const std::string& spec);

/** \brief Opens any source a command line names as a stream: what openDepthSequence() opens, and
 * `openni2` or `openni2:URI`: a connected OpenNI2 camera, live (openOpenNi2Camera() in io/oni_io.h: real time, frames
 * dropped when the reader is slower than the camera, the end when it stops delivering, options.live_camera), the first
 * one or the one URI names.
 * \throws what openDepthSequence() and openOpenNi2Camera() throw */
std::unique_ptr<FrameSource> openFrameSource(const std::string& spec,
                                             const DepthSequenceOptions& options = DepthSequenceOptions());

} // namespace cad_tracking
} // namespace pcl
