#include <pcl/cad_tracking/common/input_error.h>
#include <pcl/cad_tracking/io/camera_intrinsics_io.h>

#include "openni2_openers.h"
#include <pcl/cad_tracking/io/oni_io.h>

#include "oni_file_check.h"

#include "../common/file_checks.h"

#include <pcl/console/print.h>

#include <OpenNI.h>
#include <dlfcn.h>

#include <array>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace pcl {
namespace cad_tracking {

namespace {

namespace fs = std::filesystem;

/** How long playback waits for OniFile to deliver a frame before it calls the recording truncated. */
constexpr int frame_timeout_ms = 5000;

std::string
openniError(const std::string& what)
{
  const char* extended = openni::OpenNI::getExtendedError();
  return what + (extended != nullptr && *extended != '\0' ? std::string(": ") + extended : std::string());
}

/** OpenNI2 counts initialize() and shutdown() calls; one of these per user keeps them paired. The first one in a
 * process also takes a reference it never gives back: OpenNI2 loads every driver of its folder at its first
 * initialize() and unloads them at the last shutdown(), and Debian's camera drivers take about 0.3 s each to load
 * (PS1080 and PSLink, measured), which every recording opened would otherwise pay again. */
class OpenNiSession
{
public:
  OpenNiSession()
  {
    static const bool process_reference = openni::OpenNI::initialize() == openni::STATUS_OK;
    if (!process_reference || openni::OpenNI::initialize() != openni::STATUS_OK)
      throw std::runtime_error(openniError("OpenNI2 failed to initialize (drivers in " + oniDriverFolder() + ")"));
  }
  ~OpenNiSession()
  {
    openni::OpenNI::shutdown();
  }
  OpenNiSession(const OpenNiSession&) = delete;
  OpenNiSession& operator=(const OpenNiSession&) = delete;
};

/** The [Drivers] Repository value of an OpenNI.ini, empty when absent or commented out (';'). */
std::string
iniRepository(const std::string& ini_path)
{
  if (!detail::somethingExistsAt(ini_path))
    return {};
  std::istringstream file(
      detail::readRegularFile(ini_path, {"OpenNI2 configuration file", std::uint64_t{1} << 20, nullptr, true}));
  std::string line;
  bool in_drivers = false;
  while (std::getline(file, line)) {
    const std::size_t first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == ';' || line[first] == '#')
      continue;
    line = line.substr(first);
    if (line[0] == '[') {
      in_drivers = line.rfind("[Drivers]", 0) == 0;
      continue;
    }
    const std::size_t equals = line.find('=');
    if (in_drivers && equals != std::string::npos &&
        line.substr(0, line.find_last_not_of(" \t", equals - 1) + 1) == "Repository") {
      std::string value = line.substr(equals + 1);
      value.erase(0, value.find_first_not_of(" \t\""));
      value.erase(value.find_last_not_of(" \t\r\"") + 1);
      return value;
    }
  }
  return {};
}

double
focalFromFieldOfView(double size_px, double fov_rad)
{
  return size_px / (2.0 * std::tan(fov_rad / 2.0));
}

/** Checks what OpenNI2 would otherwise report as a crash or a hang: the file is there, regular, and holds a
 * well-formed ONI recording (detail::checkOniRecording(): every record, size and compressed frame, since OniFile
 * trusts them all, in a thread of its own). Returns the depth node's frame count. */
std::uint32_t
checkOniFile(const std::string& path)
{
  const detail::OniRecordingSummary recording = detail::checkOniRecording(path);
  for (const detail::OniNodeSummary& node : recording.nodes)
    if (node.node_type == 2 && node.frames > 0) // the first depth node with frames: the one OpenNI2 opens
      return node.frames;
  throw InputError(path, 0, "the depth stream holds no frames (an unfinished or truncated recording)");
}

std::string
registrationModeName(openni::ImageRegistrationMode mode)
{
  return mode == openni::IMAGE_REGISTRATION_DEPTH_TO_COLOR ? "depth registered to colour" : "registration off";
}

/** Intrinsics of an OpenNI2 depth stream of `width` x `height` pixels: the given ones (values or a file) when there
 * are any, else from the stream's fields of view, fx = w / (2 tan(hfov / 2)), fy likewise, cx = (w - 1) / 2,
 * cy = (h - 1) / 2 (OpenNI2 states no principal point). `described` says which. */
CameraIntrinsics
intrinsicsOfStream(const std::string& what, openni::VideoStream& stream, int width, int height,
                   const IntrinsicsSource& source, const std::string& nothing_given, std::string& described)
{
  CameraIntrinsics intrinsics;
  if (source.intrinsics || !source.path.empty()) {
    IntrinsicsSource sized = source;
    if (sized.intrinsics && sized.intrinsics->width == 0 && sized.intrinsics->height == 0) {
      sized.intrinsics->width = width;
      sized.intrinsics->height = height;
    }
    intrinsics = sized.path.empty() ? *sized.intrinsics : loadCameraIntrinsics(sized.path, width, height);
    intrinsics.validate(what + " with given intrinsics");
    if (intrinsics.width != width || intrinsics.height != height)
      throw std::invalid_argument(what + ": the given intrinsics are for " + std::to_string(intrinsics.width) + " x " +
                                  std::to_string(intrinsics.height) + " pixels, the depth stream is " +
                                  std::to_string(width) + " x " + std::to_string(height));
    described = "given intrinsics";
    return intrinsics;
  }
  const double hfov = stream.getHorizontalFieldOfView();
  const double vfov = stream.getVerticalFieldOfView();
  if (!(hfov > 0.0 && hfov < M_PI) || !(vfov > 0.0 && vfov < M_PI))
    throw InputError(what, 0, nothing_given + ", and no field of view in the depth stream");
  intrinsics.width = width;
  intrinsics.height = height;
  intrinsics.fx = focalFromFieldOfView(width, hfov);
  intrinsics.fy = focalFromFieldOfView(height, vfov);
  intrinsics.cx = (width - 1) / 2.0;
  intrinsics.cy = (height - 1) / 2.0;
  intrinsics.validate(what);
  described = "intrinsics from the depth stream's field of view (cx = (w-1)/2, cy = (h-1)/2)";
  return intrinsics;
}

/** An OpenNI2 depth frame in metres (`unit_m` per count: 0.001 for DEPTH_1_MM), NaN where OpenNI says 0 (no depth). */
DepthFrame
depthOfFrame(const std::string& path, const openni::VideoFrameRef& frame, double unit_m)
{
  // OpenNI2 sizes the frame from the stream's video mode and copies at most its required frame size of data: check
  // that the rows the mode promises are all there before reading them.
  const std::int64_t width = frame.getWidth(), height = frame.getHeight(), stride = frame.getStrideInBytes();
  const std::int64_t pixel_bytes = static_cast<std::int64_t>(sizeof(openni::DepthPixel));
  if (width <= 0 || height <= 0 || stride < width * pixel_bytes || stride % pixel_bytes != 0 ||
      frame.getData() == nullptr || frame.getDataSize() < (height - 1) * stride + width * pixel_bytes)
    throw InputError(path, 0,
                     "frame " + std::to_string(frame.getFrameIndex() - 1) + " of " + std::to_string(width) + " x " +
                         std::to_string(height) + " pixels (stride " + std::to_string(stride) + " bytes) holds only " +
                         std::to_string(frame.getDataSize()) + " bytes");
  DepthFrame depth(frame.getWidth(), frame.getHeight());
  const auto* data = static_cast<const openni::DepthPixel*>(frame.getData());
  const int stride_px = frame.getStrideInBytes() / static_cast<int>(sizeof(openni::DepthPixel));
  const float unit = static_cast<float>(unit_m);
  for (int v = 0; v < frame.getHeight(); ++v)
    for (int u = 0; u < frame.getWidth(); ++u) {
      const openni::DepthPixel raw =
          data[static_cast<std::size_t>(v) * static_cast<std::size_t>(stride_px) + static_cast<std::size_t>(u)];
      if (raw != 0)
        depth.at(u, v) = static_cast<float>(raw) * unit;
    }
  return depth;
}

/** Ends an OniFile playback in the one state Debian's libOniFile (OpenNI 2.2) survives it. Its player thread walks
 * the device's stream list without a lock at the top of each loop (every 10 ms while no stream runs), and destroying
 * a stream deletes the list's node: a segfault in that thread, seen under CPU load in about one close in 300 with
 * repeat off (the thread then spins on that walk once the recording ends). Repeating (see OniSequence::open()), the
 * thread waits for the next read inside its locked part, which it reaches a moment after it delivered a frame; so
 * the stream is destroyed only while it runs and after that moment (settle_ms). Closing the device before destroying
 * the stream, or stopping it first, is worse: the thread then hands OpenNI2 a frame for a stream it has let go of. */
void
closePlayback(openni::Device& device, openni::VideoStream& stream)
{
  constexpr int settle_ms = 10;
  if (stream.isValid()) {
    std::this_thread::sleep_for(std::chrono::milliseconds(settle_ms));
    stream.destroy(); // stops the stream itself, within the same call
  }
  if (device.isValid())
    device.close();
}

/** An ONI file played back through OniFile. */
class OniSequence : public DepthSequence
{
public:
  OniSequence(const std::string& path, const IntrinsicsSource& source)
      : path_(path)
  {
    const std::uint32_t checked_frames = checkOniFile(path_);
    open();
    const openni::VideoMode mode = stream_.getVideoMode();
    const int width = mode.getResolutionX();
    const int height = mode.getResolutionY();
    pixel_format_ = mode.getPixelFormat();
    if (pixel_format_ != openni::PIXEL_FORMAT_DEPTH_1_MM && pixel_format_ != openni::PIXEL_FORMAT_DEPTH_100_UM)
      throw InputError(path_, 0,
                       "the depth stream's pixel format (" + std::to_string(pixel_format_) +
                           ") is neither DEPTH_1_MM nor DEPTH_100_UM");
    const double unit_m = pixel_format_ == openni::PIXEL_FORMAT_DEPTH_100_UM ? 0.0001 : 0.001;
    frames_ = device_.getPlaybackControl()->getNumberOfFrames(stream_);
    if (frames_ <= 0)
      throw InputError(path_, 0, "the depth stream holds no frames (an unfinished or truncated recording)");
    if (static_cast<std::uint32_t>(frames_) != checked_frames)
      throw InputError(path_, 0,
                       "OniFile counts " + std::to_string(frames_) + " depth frames where the recording holds " +
                           std::to_string(checked_frames));
    registration_ = registrationModeName(device_.getImageRegistrationMode());

    const std::string sidecar = path_ + ".yaml";
    // Taken when anything is there by that name, so that the calibration reader refuses a FIFO or a device in words.
    if (detail::somethingExistsAt(sidecar)) {
      intrinsics_ = loadRosCameraInfoYaml(sidecar);
      intrinsics_source_ = "intrinsics from " + sidecar;
      if (intrinsics_.width != width || intrinsics_.height != height)
        throw InputError(sidecar, 0,
                         "states " + std::to_string(intrinsics_.width) + " x " + std::to_string(intrinsics_.height) +
                             " pixels, the recording " + path_ + " is " + std::to_string(width) + " x " +
                             std::to_string(height));
    } else {
      intrinsics_ = intrinsicsOfStream(path_, stream_, width, height, source,
                                       "no sidecar " + sidecar + ", no given intrinsics", intrinsics_source_);
      if (intrinsics_source_ != "given intrinsics")
        intrinsics_source_ += " (the ONI file does not carry the principal point; give -intrinsics or a " + sidecar +
                              " for exact ones)";
    }
    intrinsics_.depth_scale_m_per_unit = unit_m;
    pcl::console::print_info("%s: %d frames, %d x %d, %s, %s\n", path_.c_str(), frames_, width, height,
                             intrinsics_source_.c_str(), registration_.c_str());
  }

  ~OniSequence() override
  {
    close();
  }

  std::string name() const override
  {
    return fs::path(path_).stem().string();
  }
  int size() const override
  {
    return frames_;
  }
  CameraIntrinsics intrinsics() const override
  {
    return intrinsics_;
  }
  std::optional<Eigen::Isometry3d> initialCameraFromModel() const override
  {
    return std::nullopt;
  }
  bool hasGroundTruth() const override
  {
    return false;
  }

  std::string description() const
  {
    return intrinsics_source_ + "; " + registration_;
  }

protected:
  SequenceFrame loadFrame(int index) const override
  {
    std::lock_guard<std::mutex> lock(mutex_);
    // The player repeats (see open()), so any frame is reached by reading on: an earlier one after the wrap.
    openni::VideoFrameRef frame;
    const int reads = (index - next_index_ + frames_) % frames_ + 1;
    for (int read = 0; read < reads; ++read) {
      // waitForAnyStream() pokes the player (speed -1) and, unlike readFrame(), gives up: a recording that ends
      // before its stated number of frames is an error, not a hang.
      openni::VideoStream* streams[] = {&stream_};
      int ready = -1;
      if (openni::OpenNI::waitForAnyStream(streams, 1, &ready, frame_timeout_ms) != openni::STATUS_OK)
        throw InputError(path_, 0,
                         "frame " + std::to_string(next_index_) + " of " + std::to_string(frames_) +
                             " did not arrive within " + std::to_string(frame_timeout_ms / 1000) +
                             " s: a truncated recording");
      if (stream_.readFrame(&frame) != openni::STATUS_OK || !frame.isValid())
        throw InputError(path_, 0, openniError("frame " + std::to_string(next_index_) + " cannot be read"));
      // OniFile numbers a recording's frames from 1. Repeating, a recording that holds fewer frames than its
      // header states wraps early: that shows here instead of as a wrong frame.
      if (frame.getFrameIndex() != next_index_ + 1)
        throw InputError(path_, 0,
                         "frame " + std::to_string(next_index_) + " of " + std::to_string(frames_) +
                             ": OniFile delivered the recording's frame " + std::to_string(frame.getFrameIndex() - 1) +
                             " (a truncated or damaged recording)");
      next_index_ = (next_index_ + 1) % frames_;
    }
    if (frame.getWidth() != intrinsics_.width || frame.getHeight() != intrinsics_.height)
      throw InputError(path_, 0,
                       "frame " + std::to_string(index) + " is " + std::to_string(frame.getWidth()) + " x " +
                           std::to_string(frame.getHeight()) + " pixels");
    SequenceFrame loaded;
    loaded.index = index;
    loaded.timestamp_s = static_cast<double>(frame.getTimestamp()) * 1e-6;
    loaded.path = path_;
    loaded.depth = depthOfFrame(path_, frame, intrinsics_.depth_scale_m_per_unit);
    return loaded;
  }

private:
  void open() const
  {
    if (device_.open(path_.c_str()) != openni::STATUS_OK)
      throw InputError(path_, 0, openniError("OpenNI2's OniFile driver cannot open it"));
    openni::PlaybackControl* playback = device_.getPlaybackControl();
    if (playback == nullptr) {
      device_.close();
      throw InputError(path_, 0, "OpenNI2 opened it as a live device, not as a recording");
    }
    // Speed -1: the player delivers a frame when one is read, never skips one, whatever the reader's pace.
    playback->setSpeed(-1.0f);
    // Repeat, although a DepthSequence ends: without it OniFile's player thread spins once the last frame is read,
    // walking its stream list without a lock, and closePlayback()'s stream destroy then races it (a segfault in
    // libOniFile's thread, seen under CPU load). Repeating, the thread waits inside its locked part for the next read.
    playback->setRepeatEnabled(true);
    if (!device_.hasSensor(openni::SENSOR_DEPTH) ||
        stream_.create(device_, openni::SENSOR_DEPTH) != openni::STATUS_OK) {
      device_.close();
      throw InputError(path_, 0, openniError("the recording holds no depth stream"));
    }
    if (stream_.start() != openni::STATUS_OK) {
      closePlayback(device_, stream_);
      throw InputError(path_, 0, openniError("its depth stream does not start"));
    }
    next_index_ = 0;
  }

  void close() const
  {
    closePlayback(device_, stream_);
  }

  std::string path_;
  OpenNiSession session_;
  mutable std::mutex mutex_;
  mutable openni::Device device_;
  mutable openni::VideoStream stream_; // after device_: destroyed before it, closePlayback()'s order
  mutable int next_index_ = 0;
  int frames_ = 0;
  int pixel_format_ = 0;
  CameraIntrinsics intrinsics_;
  std::string intrinsics_source_;
  std::string registration_;
};

/** A connected OpenNI2 device, read live: see openOpenNi2Camera(). */
class LiveCamera : public FrameSource
{
public:
  LiveCamera(const std::string& uri, const IntrinsicsSource& source, const LiveCameraOptions& options)
      : options_(options)
  {
    if (options_.max_frames < 0)
      throw std::invalid_argument("openOpenNi2Camera: max_frames must be 0 (until the camera stops) or positive");
    if (!(options_.frame_timeout_s > 0.0) || !(options_.frame_timeout_s <= 3600.0))
      throw std::invalid_argument("openOpenNi2Camera: frame_timeout_s must be in (0, 3600] s");
    const char* open_uri = uri.empty() ? openni::ANY_DEVICE : uri.c_str();
    if (device_.open(open_uri) != openni::STATUS_OK) {
      openni::Array<openni::DeviceInfo> devices;
      openni::OpenNI::enumerateDevices(&devices);
      const std::string what = !uri.empty()             ? "OpenNI2 cannot open " + uri
                               : devices.getSize() == 0 ? std::string("no OpenNI2 camera is connected")
                                                        : "none of the " + std::to_string(devices.getSize()) +
                                                              " connected OpenNI2 devices opens";
      throw std::runtime_error(openniError(what) + " (drivers loaded from " + oniDriverFolder() + ")");
    }
    const openni::DeviceInfo& info = device_.getDeviceInfo();
    uri_ = info.getUri();
    name_ = std::string(info.getVendor()) + " " + info.getName();
    if (device_.getPlaybackControl() != nullptr) {
      device_.close();
      throw std::invalid_argument(uri_ + " is a recording: play it with -sequence FILE.oni (frame by frame)");
    }
    if (!device_.hasSensor(openni::SENSOR_DEPTH) || stream_.create(device_, openni::SENSOR_DEPTH) != openni::STATUS_OK) {
      device_.close();
      throw std::runtime_error(openniError(uri_ + " has no depth stream"));
    }
    // Depth mirroring (PS1080's default) would flip the image against the pinhole model; refused where it sticks.
    if (stream_.getMirroringEnabled())
      stream_.setMirroringEnabled(false);
    if (stream_.getMirroringEnabled()) {
      close();
      throw std::runtime_error(uri_ + ": its depth stream is mirrored and cannot be set unmirrored");
    }
    const openni::VideoMode mode = stream_.getVideoMode();
    const int pixel_format = mode.getPixelFormat();
    if (pixel_format != openni::PIXEL_FORMAT_DEPTH_1_MM && pixel_format != openni::PIXEL_FORMAT_DEPTH_100_UM) {
      close();
      throw std::runtime_error(uri_ + ": the depth stream's pixel format (" + std::to_string(pixel_format) +
                               ") is neither DEPTH_1_MM nor DEPTH_100_UM");
    }
    fps_ = mode.getFps();
    try {
      intrinsics_ = intrinsicsOfStream(uri_, stream_, mode.getResolutionX(), mode.getResolutionY(), source,
                                       "no given intrinsics", intrinsics_source_);
    } catch (...) {
      close();
      throw;
    }
    intrinsics_.depth_scale_m_per_unit = pixel_format == openni::PIXEL_FORMAT_DEPTH_100_UM ? 0.0001 : 0.001;
    registration_ = registrationModeName(device_.getImageRegistrationMode());
    pcl::console::print_info("%s (%s): live, %d x %d at %d fps, %s, %s\n", uri_.c_str(), name_.c_str(),
                             intrinsics_.width, intrinsics_.height, fps_, intrinsics_source_.c_str(),
                             registration_.c_str());
  }

  ~LiveCamera() override
  {
    close();
  }

  std::string name() const override
  {
    return "openni2";
  }
  std::optional<int> length() const override
  {
    return std::nullopt; // options_.max_frames is where the reader stops, not what the camera holds
  }
  bool isLive() const override
  {
    return true;
  }
  CameraIntrinsics intrinsics() const override
  {
    return intrinsics_;
  }
  std::optional<Eigen::Isometry3d> initialCameraFromModel() const override
  {
    return std::nullopt;
  }
  bool hasGroundTruth() const override
  {
    return false;
  }

  LiveCameraCounts counts() const
  {
    std::lock_guard<std::mutex> lock(mutex_);
    return counts_;
  }
  std::string description() const
  {
    return uri_ + " (" + name_ + "), " + std::to_string(fps_) + " fps, " + intrinsics_source_ + "; " + registration_;
  }

  bool next(SequenceFrame& frame) override
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!end_reason_.empty())
      return false;
    if (options_.max_frames > 0 && handed_out_ >= options_.max_frames) {
      end_reason_ = "took the " + std::to_string(options_.max_frames) + " frames asked for";
      return false;
    }
    const int index = handed_out_;
    try {
      if (!takeNewest(index, frame))
        return false;
    } catch (const InputError& error) {
      // One frame the device delivered but that cannot be used: a failed frame, and the stream goes on.
      frame = SequenceFrame();
      frame.index = index;
      frame.path = uri_;
      frame.read_error = error.what();
    }
    ++handed_out_;
    return true;
  }

  std::string endReason() const override
  {
    std::lock_guard<std::mutex> lock(mutex_);
    return end_reason_;
  }

private:
  /** Waits for a frame the tracker has not seen and takes the newest: OpenNI2 keeps one frame per stream, so the
   * frames the camera delivered meanwhile are gone, and the device's frame indices say how many. */
  bool takeNewest(int index, SequenceFrame& taken)
  {
    // The stream starts when the first frame is asked for, not when the camera opens: what the reader sets up in
    // between (a tracker, its renderer) would otherwise cost the first frames.
    if (!started_) {
      if (stream_.start() != openni::STATUS_OK)
        throw std::runtime_error(openniError(uri_ + ": its depth stream does not start"));
      started_ = true;
    }
    openni::VideoStream* streams[] = {&stream_};
    int ready = -1;
    const int timeout_ms = static_cast<int>(std::lround(options_.frame_timeout_s * 1000.0));
    if (openni::OpenNI::waitForAnyStream(streams, 1, &ready, timeout_ms) != openni::STATUS_OK) {
      end_reason_ = uri_ + " delivered no frame for " + fixedText(options_.frame_timeout_s) + " s: the camera stopped";
      return false;
    }
    openni::VideoFrameRef frame;
    if (stream_.readFrame(&frame) != openni::STATUS_OK || !frame.isValid())
      throw InputError(uri_, 0, openniError("frame " + std::to_string(index) + " cannot be read"));
    const long long device_index = frame.getFrameIndex();
    if (counts_.taken_frames > 0 && device_index > counts_.last_device_index)
      counts_.dropped_frames += static_cast<int>(device_index - counts_.last_device_index - 1);
    if (counts_.taken_frames == 0)
      counts_.first_device_index = device_index;
    counts_.last_device_index = device_index;
    ++counts_.taken_frames;

    taken.index = index;
    taken.read_error.clear();
    taken.ground_truth_camera_from_model.reset();
    taken.timestamp_s = static_cast<double>(frame.getTimestamp()) * 1e-6;
    taken.path = uri_ + " frame " + std::to_string(device_index);
    if (frame.getWidth() != intrinsics_.width || frame.getHeight() != intrinsics_.height)
      throw InputError(uri_, 0,
                       "frame " + std::to_string(device_index) + " is " + std::to_string(frame.getWidth()) + " x " +
                           std::to_string(frame.getHeight()) + " pixels, the stream's mode " +
                           std::to_string(intrinsics_.width) + " x " + std::to_string(intrinsics_.height));
    taken.depth = depthOfFrame(uri_, frame, intrinsics_.depth_scale_m_per_unit);
    return true;
  }

  static std::string fixedText(double value)
  {
    std::ostringstream text;
    text << value;
    return text.str();
  }

  void close()
  {
    // A live device's driver thread is the driver's own (no OniFile player): OpenNI2's usual order.
    stream_.destroy();
    if (device_.isValid())
      device_.close();
  }

  LiveCameraOptions options_;
  OpenNiSession session_;
  std::string uri_, name_, intrinsics_source_, registration_;
  int fps_ = 0;
  CameraIntrinsics intrinsics_;
  mutable std::mutex mutex_; // next() against counts() and endReason() called from another thread
  openni::Device device_;
  openni::VideoStream stream_;
  bool started_ = false;
  LiveCameraCounts counts_;
  int handed_out_ = 0;     ///< frames next() returned, unreadable ones included: the next frame's index
  std::string end_reason_; ///< set when the stream ended; next() then returns false
};

/** One recording of `frames` frames of the virtual device `uri` to `oni_path`. */
void
recordOniOnce(const std::string& uri, const std::string& sequence_spec, const std::string& oni_path, int frames,
              int start_wait_ms)
{
  openni::Device device;
  if (device.open(uri.c_str()) != openni::STATUS_OK)
    throw std::runtime_error(openniError("recordOni: OpenNI2 cannot open " + uri));
  openni::VideoStream stream;
  if (stream.create(device, openni::SENSOR_DEPTH) != openni::STATUS_OK)
    throw std::runtime_error(openniError("recordOni: no depth stream on " + uri));
  openni::Recorder recorder;
  if (recorder.create(oni_path.c_str()) != openni::STATUS_OK)
    throw std::runtime_error(openniError("recordOni: cannot create " + oni_path));
  // Lossless: depth always goes through OpenNI's 16z codec; false also refuses JPEG for any colour stream.
  if (recorder.attach(stream, false) != openni::STATUS_OK || stream.start() != openni::STATUS_OK ||
      recorder.start() != openni::STATUS_OK)
    throw std::runtime_error(openniError("recordOni: cannot record " + uri + " to " + oni_path));
  std::this_thread::sleep_for(std::chrono::milliseconds(start_wait_ms));

  openni::VideoFrameRef frame;
  for (int index = 0; index < frames; ++index) {
    int requested = index;
    if (stream.invoke(oni_command_serve_frame, requested) != openni::STATUS_OK)
      throw InputError(sequence_spec, 0, openniError("frame " + std::to_string(index) + " cannot be served"));
    // The driver delivered the frame before invoke() returned; reading it keeps the reader in step with it.
    openni::VideoStream* streams[] = {&stream};
    int ready = -1;
    if (openni::OpenNI::waitForAnyStream(streams, 1, &ready, 5000) != openni::STATUS_OK ||
        stream.readFrame(&frame) != openni::STATUS_OK)
      throw std::runtime_error(openniError("recordOni: frame " + std::to_string(index) + " did not arrive"));
  }
  recorder.stop();
  // destroy() waits for the recorder's thread to write every queued frame and the seek table.
  recorder.destroy();
  stream.stop();
  stream.destroy();
  device.close();
}

/** The number of depth frames OniFile finds in a recording; 0 when it cannot open it. */
int
countOniFrames(const std::string& oni_path)
{
  openni::Device device;
  if (device.open(oni_path.c_str()) != openni::STATUS_OK || device.getPlaybackControl() == nullptr)
    return 0;
  openni::VideoStream stream;
  int count = 0;
  if (stream.create(device, openni::SENSOR_DEPTH) == openni::STATUS_OK)
    count = device.getPlaybackControl()->getNumberOfFrames(stream);
  closePlayback(device, stream);
  return count;
}

} // namespace

std::string
oniDriverFolder()
{
  Dl_info info{};
  if (dladdr(reinterpret_cast<void*>(&oniInitialize), &info) == 0 || info.dli_fname == nullptr)
    return "(unknown: libOpenNI2's path is not known to the dynamic loader)";
  const fs::path library_dir = fs::path(info.dli_fname).parent_path();
  const std::string repository = iniRepository("/etc/openni2/OpenNI.ini");
  const fs::path folder = repository.empty() ? library_dir / "OpenNI2" / "Drivers" : library_dir / repository;
  return folder.lexically_normal().string();
}

OniRecording
recordOni(const std::string& sequence_spec, const std::string& oni_path, int max_frames,
          const IntrinsicsSource& intrinsics)
{
  if (max_frames < 0)
    throw std::invalid_argument("recordOni: max_frames must be 0 (all) or positive, got " + std::to_string(max_frames));
  // The driver opens the sequence itself from the URI; opening it here too gives its size and exact intrinsics.
  DepthSequenceOptions options;
  options.intrinsics = intrinsics;
  const std::unique_ptr<DepthSequence> sequence = openDepthSequence(sequence_spec, options);
  const int frames = max_frames == 0 ? sequence->size() : std::min(max_frames, sequence->size());
  CameraIntrinsics recorded_intrinsics = sequence->intrinsics();
  recorded_intrinsics.depth_scale_m_per_unit = 0.001;
  const std::string sidecar = oni_path + ".yaml";
  std::string uri = std::string(oniVirtualDeviceScheme()) + sequence_spec;
  const bool intrinsics_given = intrinsics.intrinsics || !intrinsics.path.empty();
  if (intrinsics_given) {
    // The driver gets them the way a player does: the sidecar, written before the recording and named in the URI.
    saveRosCameraInfoYaml(sidecar, recorded_intrinsics, sequence->name());
    uri += oniVirtualDeviceIntrinsicsQuery() + fs::absolute(sidecar).lexically_normal().string();
  }
  if (uri.size() >= static_cast<std::size_t>(ONI_MAX_STR))
    throw std::runtime_error("recordOni: the device URI " + uri + " is " + std::to_string(uri.size()) +
                             " characters long, OpenNI2 takes at most " + std::to_string(ONI_MAX_STR - 1) +
                             " (shorten the sequence's or the recording's path)");

  OpenNiSession session;
  const std::string driver = (fs::path(oniDriverFolder()) / oniVirtualDriverFileName()).string();
  std::error_code error;
  if (!fs::exists(driver, error))
    throw std::runtime_error("recordOni: OpenNI2 loads its drivers from " + oniDriverFolder() + ", which holds no " +
                             oniVirtualDriverFileName() + " (see oni_io.h for how the build tree arranges it)");
  // OpenNI2's Recorder accepts frames only once its own thread has handled start() (Recorder::record() drops the
  // frames that come earlier, unreported), and says nowhere when that is. So the first frame waits a moment, and the
  // finished file is checked: OniFile must count every frame, otherwise the recording is made again, waiting longer.
  int recorded = 0;
  for (const int start_wait_ms : {100, 1000, 5000}) {
    recordOniOnce(uri, sequence_spec, oni_path, frames, start_wait_ms);
    recorded = countOniFrames(oni_path);
    if (recorded == frames)
      break;
  }
  if (recorded != frames)
    throw std::runtime_error("recordOni: OpenNI2's Recorder wrote " + std::to_string(recorded) + " of " +
                             std::to_string(frames) + " frames of " + uri + " to " + oni_path);

  OniRecording recording;
  recording.oni_path = oni_path;
  recording.intrinsics_path = oni_path + ".yaml";
  recording.frames = frames;
  recording.intrinsics = recorded_intrinsics;
  if (!intrinsics_given)
    saveRosCameraInfoYaml(recording.intrinsics_path, recording.intrinsics, sequence->name());
  return recording;
}

std::unique_ptr<DepthSequence>
openOniSequence(const std::string& path, const IntrinsicsSource& intrinsics)
{
  return std::make_unique<OniSequence>(path, intrinsics);
}

std::string
describeOniSequence(const FrameSource& source)
{
  if (const auto* oni = dynamic_cast<const OniSequence*>(&source))
    return oni->description();
  if (const auto* live = dynamic_cast<const LiveCamera*>(&source))
    return live->description();
  return std::string();
}

std::unique_ptr<FrameSource>
openOpenNi2Camera(const std::string& uri, const IntrinsicsSource& intrinsics, const LiveCameraOptions& options)
{
  return std::make_unique<LiveCamera>(uri, intrinsics, options);
}

std::optional<LiveCameraCounts>
liveCameraCounts(const FrameSource& source)
{
  if (const auto* live = dynamic_cast<const LiveCamera*>(&source))
    return live->counts();
  return std::nullopt;
}

namespace {

/** Registers the ONI and camera openers with openDepthSequence() / openFrameSource() (io) when the openni2 component is
 * loaded (linked by the program, or loaded on demand by those functions). */
const bool kRegistered = [] {
  detail::registerOpenNi2Openers(
      [](const std::string& path, const IntrinsicsSource& intrinsics) { return openOniSequence(path, intrinsics); },
      [](const std::string& uri, const IntrinsicsSource& intrinsics, const LiveCameraOptions& options) {
        return openOpenNi2Camera(uri, intrinsics, options);
      });
  return true;
}();

} // namespace

} // namespace cad_tracking
} // namespace pcl
