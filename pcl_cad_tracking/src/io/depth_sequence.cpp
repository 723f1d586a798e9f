// The DepthSequence base class, the distortion-direction helpers, intrinsics resolution and the command-line entry
// point. The readers themselves are in depth_sequence_visp.cpp, depth_sequence_tum.cpp and depth_sequence_pcd.cpp.

#include <pcl/cad_tracking/common/input_error.h>
#include <pcl/cad_tracking/io/camera_intrinsics_io.h>
#include <pcl/cad_tracking/io/depth_frame_io.h>
#include <pcl/cad_tracking/io/depth_sequence.h>

#include "../common/component_loader.h"
#include "../common/file_checks.h"
#include "../common/little_endian.h"
#include "../common/text_parsing.h"
#include "openni2_openers.h"

#include <Eigen/Dense>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <utility>

namespace pcl {
namespace cad_tracking {

namespace {

/** The polynomial of `c` at `xy` and its 2x2 Jacobian with respect to xy. */
Eigen::Vector2d
evaluateWithJacobian(const BrownConradyDistortion& c, const Eigen::Vector2d& xy, Eigen::Matrix2d& jacobian)
{
  const double x = xy.x();
  const double y = xy.y();
  const double r2 = x * x + y * y;
  const double radial = 1.0 + r2 * (c.k1 + r2 * (c.k2 + r2 * c.k3));
  const double radial_by_r2 = c.k1 + r2 * (2.0 * c.k2 + 3.0 * r2 * c.k3); // d radial / d (r^2)
  jacobian(0, 0) = radial + 2.0 * x * x * radial_by_r2 + 2.0 * c.p1 * y + 6.0 * c.p2 * x;
  jacobian(0, 1) = 2.0 * x * y * radial_by_r2 + 2.0 * c.p1 * x + 2.0 * c.p2 * y;
  jacobian(1, 0) = jacobian(0, 1);
  jacobian(1, 1) = radial + 2.0 * y * y * radial_by_r2 + 6.0 * c.p1 * y + 2.0 * c.p2 * x;
  return c.distort(xy);
}

std::uint32_t
bigEndian32(const unsigned char* bytes)
{
  return std::uint32_t(bytes[0]) << 24 | std::uint32_t(bytes[1]) << 16 | std::uint32_t(bytes[2]) << 8 |
         std::uint32_t(bytes[3]);
}

ImageSize
checkedSize(const std::string& path, std::uint32_t width, std::uint32_t height)
{
  if (width == 0 || height == 0 || width > std::uint32_t(std::numeric_limits<int>::max()) ||
      height > std::uint32_t(std::numeric_limits<int>::max()))
    throw InputError(path, 0,
                     "the header gives an impossible size " + std::to_string(width) + " x " + std::to_string(height));
  return {static_cast<int>(width), static_cast<int>(height)};
}

ImageSize
pngSize(const std::string& path, std::ifstream& file)
{
  std::array<unsigned char, 24> header{};
  file.read(reinterpret_cast<char*>(header.data()), header.size());
  static const unsigned char signature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (file.gcount() != static_cast<std::streamsize>(header.size()) ||
      !std::equal(signature, signature + 8, header.begin()))
    throw InputError(path, 0, "not a PNG file (no PNG signature)");
  // The PNG specification requires IHDR to be the first chunk: length, "IHDR", width, height (big-endian).
  if (!std::equal(header.begin() + 12, header.begin() + 16, "IHDR"))
    throw InputError(path, 0, "corrupt PNG: the first chunk is not IHDR");
  return checkedSize(path, bigEndian32(&header[16]), bigEndian32(&header[20]));
}

ImageSize
vispBinSize(const std::string& path, std::ifstream& file)
{
  std::array<unsigned char, 8> header{};
  file.read(reinterpret_cast<char*>(header.data()), header.size());
  if (file.gcount() != static_cast<std::streamsize>(header.size()))
    throw InputError(path, 0, "shorter than the 8-byte header of a ViSP depth file");
  // ViSP writes the height first, then the width.
  return checkedSize(path, detail::littleEndian32(&header[4]), detail::littleEndian32(&header[0]));
}

ImageSize
pcdSize(const std::string& path, std::ifstream& file)
{
  // The PCD header is text even for binary clouds and ends with the DATA line; a dozen lines in practice.
  int width = -1;
  int height = -1;
  std::string line;
  int line_number = 0;
  while (std::getline(file, line) && line_number < 100) {
    ++line_number;
    std::istringstream tokens(line);
    std::string key;
    std::string value;
    tokens >> key >> value;
    if (key == "WIDTH" || key == "HEIGHT") {
      int number = 0;
      if (!detail::parseInt(value, number) || number <= 0)
        throw InputError(path, line_number, key + " must be a positive integer, got '" + value + "'");
      (key == "WIDTH" ? width : height) = number;
    } else if (key == "DATA") {
      break;
    }
  }
  if (width < 0 || height < 0)
    throw InputError(path, 0, "not a PCD file: no WIDTH and HEIGHT in the header");
  if (height == 1)
    throw InputError(path, 0, "an unorganized cloud (HEIGHT 1) cannot be a depth image");
  return {width, height};
}

/** The size from the first frame whose header reads; the first frame's error when none does. */
ImageSize
firstReadableSize(const std::vector<std::string>& frame_paths, const std::string& what)
{
  if (frame_paths.empty())
    throw std::invalid_argument(what + ": no frames to take the image size from");
  std::optional<InputError> first_error;
  for (const std::string& path : frame_paths) {
    try {
      return readDepthImageSize(path);
    } catch (const InputError& error) {
      if (!first_error)
        first_error = error;
    }
  }
  throw *first_error;
}

std::string
formatSize(int width, int height)
{
  return std::to_string(width) + " x " + std::to_string(height);
}

} // namespace

Eigen::Vector2d
invertBrownConrady(const BrownConradyDistortion& coefficients, const Eigen::Vector2d& target)
{
  if (coefficients.isZero())
    return target;
  constexpr double tolerance = 1e-12; // normalized units; 5e-10 px at the SR300's focal length
  Eigen::Vector2d xy = target;
  for (int iteration = 0; iteration < 50; ++iteration) {
    Eigen::Matrix2d jacobian;
    const Eigen::Vector2d error = target - evaluateWithJacobian(coefficients, xy, jacobian);
    if (error.norm() < tolerance)
      return xy;
    const double determinant = jacobian.determinant();
    // A vanishing Jacobian means the polynomial folds back here: beyond its valid radius there is no inverse.
    if (!(std::abs(determinant) > 1e-9))
      break;
    xy += jacobian.inverse() * error;
    if (!xy.allFinite())
      break;
  }
  const double nan = std::numeric_limits<double>::quiet_NaN();
  return {nan, nan};
}

Eigen::Vector2d
SensorDistortion::undistort(const Eigen::Vector2d& distorted_xy) const
{
  return direction == DistortionDirection::distorted_to_undistorted ? coefficients.distort(distorted_xy)
                                                                    : invertBrownConrady(coefficients, distorted_xy);
}

Eigen::Vector2d
SensorDistortion::distort(const Eigen::Vector2d& undistorted_xy) const
{
  return direction == DistortionDirection::undistorted_to_distorted ? coefficients.distort(undistorted_xy)
                                                                    : invertBrownConrady(coefficients, undistorted_xy);
}

ForwardDistortionFit
fitForwardBrownConrady(const SensorDistortion& sensor, const CameraIntrinsics& pinhole, int step_px)
{
  pinhole.validate("fitForwardBrownConrady");
  if (step_px < 1)
    throw std::invalid_argument("fitForwardBrownConrady: step_px must be at least 1, got " + std::to_string(step_px));
  ForwardDistortionFit fit;
  if (sensor.direction == DistortionDirection::undistorted_to_distorted) {
    fit.forward = sensor.coefficients;
    return fit;
  }

  // Raw pixels: a grid, plus every border pixel, because the corners are where the fit is worst.
  std::vector<Eigen::Vector2d> raw_px;
  for (int v = 0; v < pinhole.height; ++v)
    for (int u = 0; u < pinhole.width; ++u)
      if ((u % step_px == 0 && v % step_px == 0) || u == 0 || v == 0 || u == pinhole.width - 1 ||
          v == pinhole.height - 1)
        raw_px.emplace_back(u, v);

  std::vector<Eigen::Vector2d> distorted;
  std::vector<Eigen::Vector2d> undistorted;
  for (const Eigen::Vector2d& pixel : raw_px) {
    const Eigen::Vector2d xy_d((pixel.x() - pinhole.cx) / pinhole.fx, (pixel.y() - pinhole.cy) / pinhole.fy);
    const Eigen::Vector2d xy_u = sensor.undistort(xy_d);
    if (xy_u.allFinite()) {
      distorted.push_back(xy_d);
      undistorted.push_back(xy_u);
    }
  }

  // forward(xy_u) - xy_u is linear in (k1, k2, p1, p2, k3); rows are scaled by fx, fy to weigh errors in pixels.
  const Eigen::Index rows = 2 * static_cast<Eigen::Index>(undistorted.size());
  Eigen::MatrixXd design(rows, 5);
  Eigen::VectorXd rhs(rows);
  for (std::size_t i = 0; i < undistorted.size(); ++i) {
    const double x = undistorted[i].x();
    const double y = undistorted[i].y();
    const double r2 = x * x + y * y;
    const Eigen::Index row = 2 * static_cast<Eigen::Index>(i);
    design.row(row) << x * r2, x * r2 * r2, 2.0 * x * y, r2 + 2.0 * x * x, x * r2 * r2 * r2;
    design.row(row + 1) << y * r2, y * r2 * r2, r2 + 2.0 * y * y, 2.0 * x * y, y * r2 * r2 * r2;
    design.row(row) *= pinhole.fx;
    design.row(row + 1) *= pinhole.fy;
    rhs(row) = pinhole.fx * (distorted[i].x() - x);
    rhs(row + 1) = pinhole.fy * (distorted[i].y() - y);
  }
  const Eigen::VectorXd k = design.colPivHouseholderQr().solve(rhs);
  fit.forward.k1 = k(0);
  fit.forward.k2 = k(1);
  fit.forward.p1 = k(2);
  fit.forward.p2 = k(3);
  fit.forward.k3 = k(4);

  double sum_squared_px = 0.0;
  for (std::size_t i = 0; i < undistorted.size(); ++i) {
    const Eigen::Vector2d error = fit.forward.distort(undistorted[i]) - distorted[i];
    const double error_px = std::hypot(error.x() * pinhole.fx, error.y() * pinhole.fy);
    sum_squared_px += error_px * error_px;
    fit.max_residual_px = std::max(fit.max_residual_px, error_px);
  }
  fit.rms_residual_px = undistorted.empty() ? 0.0 : std::sqrt(sum_squared_px / static_cast<double>(undistorted.size()));
  return fit;
}

SensorDistortion
DepthSequence::sensorDistortion() const
{
  SensorDistortion distortion;
  distortion.coefficients = intrinsics().distortion;
  distortion.direction = DistortionDirection::undistorted_to_distorted;
  return distortion;
}

SequenceFrame
DepthSequence::frameHeader(int index) const
{
  if (index < 0 || index >= size())
    throw std::out_of_range(name() + ": frame " + std::to_string(index) + " is outside [0, " + std::to_string(size()) +
                            ")");
  return loadFrameHeader(index);
}

SequenceFrame
DepthSequence::loadFrameHeader(int index) const
{
  SequenceFrame header;
  header.index = index;
  return header;
}

SequenceFrame
DepthSequence::frame(int index) const
{
  if (index < 0 || index >= size())
    throw std::out_of_range(name() + ": frame " + std::to_string(index) + " is outside [0, " + std::to_string(size()) +
                            ")");
  SequenceFrame loaded = loadFrame(index);
  const CameraIntrinsics expected = intrinsics();
  // A frame of another size would be back-projected with the wrong principal point without any error.
  if (loaded.depth.width != expected.width || loaded.depth.height != expected.height)
    throw InputError(loaded.path, 0,
                     "the frame is " + formatSize(loaded.depth.width, loaded.depth.height) +
                         " pixels, the sequence's intrinsics are " + formatSize(expected.width, expected.height));
  return loaded;
}

SequenceFrame
DepthSequence::readFrame(int index) const
{
  try {
    return frame(index);
  } catch (const InputError& error) {
    // What is known without the file still comes with it (the timestamp, for a trajectory that keeps the frame).
    SequenceFrame header = frameHeader(index);
    header.read_error = error.what();
    return header;
  }
}

bool
DepthSequence::next(SequenceFrame& frame)
{
  if (position_ >= size()) {
    ended_ = true;
    return false;
  }
  frame = readFrame(position_);
  ++position_;
  return true;
}

std::string
DepthSequence::endReason() const
{
  return ended_ ? "the last of the " + std::to_string(size()) + " frames was read" : std::string();
}

void
DepthSequence::seek(int index)
{
  if (index < 0 || index > size())
    throw std::out_of_range(name() + ": stream position " + std::to_string(index) + " is outside [0, " +
                            std::to_string(size()) + "]");
  position_ = index;
  ended_ = false;
}

ImageSize
readDepthImageSize(const std::string& path)
{
  const std::string extension = detail::lowerCaseExtension(path);
  if (extension != ".png" && extension != ".pcd" && extension != ".bin")
    throw InputError(path, 0, "unknown depth image extension '" + extension + "'; expected .png, .pcd or .bin");
  detail::requireRegularFile(path, {"depth image file", max_depth_file_bytes, "max_depth_file_bytes"});
  std::ifstream file(path, std::ios::binary);
  if (!file)
    throw InputError(path, 0, "cannot open the depth image");
  if (extension == ".png")
    return pngSize(path, file);
  if (extension == ".bin")
    return vispBinSize(path, file);
  return pcdSize(path, file);
}

CameraIntrinsics
IntrinsicsSource::resolve(const std::vector<std::string>& frame_paths, const std::string& what) const
{
  if (intrinsics && !path.empty())
    throw std::invalid_argument(what + ": give intrinsics either as values or as a file, not both");
  if (!intrinsics && path.empty())
    throw std::invalid_argument(what + ": needs the depth camera's intrinsics (values or a calibration file); its "
                                       "files carry none");
  if (!path.empty()) {
    // The frames' size both sizes ViSP XML files that lack one and checks calibration files that have one.
    const ImageSize size = firstReadableSize(frame_paths, what);
    return loadCameraIntrinsics(path, size.width, size.height);
  }
  CameraIntrinsics resolved = *intrinsics;
  if ((resolved.width == 0) != (resolved.height == 0))
    throw std::invalid_argument(what + ": give both width and height, or neither (then the frames give them)");
  if (resolved.width == 0) {
    const ImageSize size = firstReadableSize(frame_paths, what);
    resolved.width = size.width;
    resolved.height = size.height;
  }
  resolved.validate(what);
  return resolved;
}

namespace {

/** \brief A sequence seen through other intrinsics than its reader's (the ViSP readers know their datasets' own).
 * Frames, ground truth and model are the wrapped sequence's; the depth scale stays the reader's, which decodes the
 * frames itself. */
class SequenceWithGivenIntrinsics : public DepthSequence
{
public:
  SequenceWithGivenIntrinsics(std::unique_ptr<DepthSequence> sequence, const CameraIntrinsics& intrinsics)
      : sequence_(std::move(sequence))
      , intrinsics_(intrinsics)
  {}

  std::string name() const override
  {
    return sequence_->name();
  }
  int size() const override
  {
    return sequence_->size();
  }
  CameraIntrinsics intrinsics() const override
  {
    return intrinsics_;
  }
  std::optional<Eigen::Isometry3d> initialCameraFromModel() const override
  {
    return sequence_->initialCameraFromModel();
  }
  bool hasGroundTruth() const override
  {
    return sequence_->hasGroundTruth();
  }
  std::vector<CadModelPart> modelParts() const override
  {
    return sequence_->modelParts();
  }
  std::vector<SceneObjectEntry> sceneObjects() const override
  {
    return sequence_->sceneObjects();
  }

protected:
  SequenceFrame loadFrame(int index) const override
  {
    return sequence_->frame(index);
  }
  SequenceFrame loadFrameHeader(int index) const override
  {
    return sequence_->frameHeader(index);
  }

private:
  std::unique_ptr<DepthSequence> sequence_;
  CameraIntrinsics intrinsics_;
};

/** The ViSP readers' sequences with `source`'s intrinsics when it names any, sized by the dataset's frames: a file
 * or values stating another size are an error naming both. */
std::unique_ptr<DepthSequence>
withGivenIntrinsics(std::unique_ptr<DepthSequence> sequence, const IntrinsicsSource& source)
{
  if (!source.intrinsics && source.path.empty())
    return sequence;
  const std::string what = sequence->name() + " with given intrinsics";
  if (source.intrinsics && !source.path.empty())
    throw std::invalid_argument(what + ": give intrinsics either as values or as a file, not both");
  const CameraIntrinsics own = sequence->intrinsics();
  const std::string frames_size = std::to_string(own.width) + " x " + std::to_string(own.height);
  CameraIntrinsics given;
  if (!source.path.empty()) {
    try {
      given = loadCameraIntrinsics(source.path, own.width, own.height);
    } catch (const InputError& error) {
      throw InputError(error.path(), error.line(),
                       error.problem() + " (the frames of " + sequence->name() + " are " + frames_size + ")");
    }
  } else {
    given = *source.intrinsics;
    if ((given.width != 0 || given.height != 0) && (given.width != own.width || given.height != own.height))
      throw std::invalid_argument(what + ": the intrinsics are for " + std::to_string(given.width) + " x " +
                                  std::to_string(given.height) + " pixels, the frames are " + frames_size);
    given.width = own.width;
    given.height = own.height;
    given.validate(what);
  }
  given.depth_scale_m_per_unit = own.depth_scale_m_per_unit;
  return std::make_unique<SequenceWithGivenIntrinsics>(std::move(sequence), given);
}

struct OpenNi2Openers
{
  std::mutex mutex;
  detail::OniRecordingOpener open_recording = nullptr;
  detail::LiveCameraOpener open_camera = nullptr;
};

OpenNi2Openers&
openNi2Openers()
{
  static OpenNi2Openers openers;
  return openers;
}

/** The openni2 component's openers, loading the component if it has not registered yet. */
std::pair<detail::OniRecordingOpener, detail::LiveCameraOpener>
requireOpenNi2(const std::string& spec)
{
  OpenNi2Openers& openers = openNi2Openers();
  {
    const std::lock_guard<std::mutex> lock(openers.mutex);
    if (openers.open_recording != nullptr)
      return {openers.open_recording, openers.open_camera};
  }
  const std::string problem = detail::loadComponent("openni2");
  const std::lock_guard<std::mutex> lock(openers.mutex);
  if (openers.open_recording == nullptr)
    throw std::runtime_error(spec + ": ONI recordings and OpenNI2 cameras are read by the pcl_cad_tracking::openni2 "
                                    "component, which is not available (" +
                             (problem.empty() ? std::string("it registered no reader") : problem) +
                             "); link pcl_cad_tracking::openni2");
  return {openers.open_recording, openers.open_camera};
}

} // namespace

void
detail::registerOpenNi2Openers(OniRecordingOpener open_recording, LiveCameraOpener open_camera)
{
  OpenNi2Openers& openers = openNi2Openers();
  const std::lock_guard<std::mutex> lock(openers.mutex);
  openers.open_recording = open_recording;
  openers.open_camera = open_camera;
}

std::unique_ptr<DepthSequence>
openDepthSequence(const std::string& spec, const DepthSequenceOptions& options)
{
  namespace fs = std::filesystem;
  if (spec == "castle-simu")
    return withGivenIntrinsics(openCastleSimuSequence(), options.intrinsics);
  if (spec == "castel")
    return withGivenIntrinsics(openVispCastelSequence(), options.intrinsics);
  if (detail::lowerCaseExtension(spec) == ".oni")
    return requireOpenNi2(spec).first(spec, options.intrinsics);
  if (isLiveCameraSpec(spec))
    throw std::invalid_argument(spec + " is a live camera, a stream without random access: open it with "
                                       "openFrameSource()");
  std::error_code error;
  const fs::path folder(spec);
  if (!detail::specialFileKind(spec).empty())
    throw InputError(spec, 0, "is " + detail::specialFileKind(spec) + ", not a depth sequence folder or recording");
  if (!fs::is_directory(folder, error))
    throw InputError(spec, 0, "neither a dataset name (castle-simu, castel) nor an existing folder");
  if (fs::is_directory(folder / "Depth", error) && fs::is_directory(folder / "CameraPose", error))
    return withGivenIntrinsics(openCastleSimuSequence(spec), options.intrinsics);
  if (fs::is_directory(folder / "castel", error))
    return withGivenIntrinsics(openVispCastelSequence(spec), options.intrinsics);
  // Anything named depth.txt makes a TUM folder, so that a FIFO or a device there is refused as what it is.
  if (detail::somethingExistsAt((folder / "depth.txt").string())) {
    TumSequenceOptions tum;
    tum.intrinsics = options.intrinsics;
    tum.depth_units_per_metre = options.tum_depth_units_per_metre;
    tum.max_ground_truth_time_difference_s = options.tum_max_ground_truth_time_difference_s;
    return openTumSequence(spec, tum);
  }
  for (const fs::directory_entry& entry : fs::directory_iterator(folder, error))
    if (entry.is_regular_file(error) && detail::lowerCaseExtension(entry.path().string()) == ".pcd") {
      PcdFolderOptions pcd;
      pcd.intrinsics = options.intrinsics;
      pcd.frames_per_second = options.pcd_frames_per_second;
      return openPcdFolderSequence(spec, pcd);
    }
  throw InputError(spec, 0,
                   "not a depth sequence folder: expected Depth/ and CameraPose/ (ViSP Castle-simu), castel/ (ViSP "
                   "castel), depth.txt (TUM RGB-D) or *.pcd files");
}

bool
isLiveCameraSpec(const std::string& spec)
{
  return spec == "openni2" || spec.rfind("openni2:", 0) == 0;
}

std::unique_ptr<FrameSource>
openFrameSource(const std::string& spec, const DepthSequenceOptions& options)
{
  // A connected camera, live: the first one, or the one a URI names (openni2:URI).
  if (isLiveCameraSpec(spec))
    return requireOpenNi2(spec).second(spec == "openni2" ? std::string() : spec.substr(8), options.intrinsics,
                                       options.live_camera);
  return openDepthSequence(spec, options);
}

} // namespace cad_tracking
} // namespace pcl
