// The virtual OpenNI2 device of pcl_cad_tracking: an OpenNI2 driver (OniDriverAPI.h) whose devices are the depth
// sequences openDepthSequence() reads. URI `pcl_cad_tracking://SPEC` (oniVirtualDeviceScheme()) serves
// openDepthSequence(SPEC) as one depth stream, ONI_PIXEL_FORMAT_DEPTH_1_MM (depthMetresToOniMillimetres()): the
// millimetre is what OniFile / PS1080 recordings carry and what every OpenNI2 tool reads; sub-millimetre depth
// (rendered sequences) is rounded, and the round trip is exact against the source rounded the same way.
//
// `pcl_cad_tracking://SPEC` serves frames on request, not on a clock: the stream command oni_command_serve_frame
// delivers the frame it names before it returns, so a recorder sees every frame exactly once however slow the
// sequence's files load. `pcl_cad_tracking-camera://FPS/SPEC` is a live camera instead: once started, the stream
// delivers frame i at i / FPS seconds on a thread of its own, whether or not anyone reads, so a reader that is slower
// than the camera loses frames exactly as with a real one (OpenNI2 keeps only the newest frame of a stream), and
// after the last frame it goes quiet.
// Intrinsics: the horizontal and vertical fields of view (ONI_STREAM_PROPERTY_HORIZONTAL_FOV / VERTICAL_FOV, radians,
// hfov = 2 atan(w / (2 fx))), the only calibration OpenNI2's Recorder writes (xnFOV); recordOni() writes the exact
// ones beside the recording.
//
// OpenNI2 calls into the driver through C functions (ONI_EXPORT_DRIVER): no exception may cross them, so each entry
// point that can throw reports through the driver's error logger (openni::OpenNI::getExtendedError()) instead.

#include <pcl/cad_tracking/io/depth_sequence.h>
#include <pcl/cad_tracking/io/oni_io.h>

// ONI_EXPORT_DRIVER allocates with XnLib's macros, which OpenNI2's development package does not ship.
#define XN_NEW(type, argument) new type(argument)
#define XN_DELETE(pointer) delete (pointer)
#include <Driver/OniDriverAPI.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>

namespace {

using pcl::cad_tracking::DepthSequence;

constexpr int nominal_fps = 30;

OniVideoMode
videoModeOf(const pcl::cad_tracking::CameraIntrinsics& intrinsics, int camera_fps)
{
  OniVideoMode mode{};
  mode.pixelFormat = ONI_PIXEL_FORMAT_DEPTH_1_MM;
  mode.resolutionX = intrinsics.width;
  mode.resolutionY = intrinsics.height;
  mode.fps = camera_fps > 0 ? camera_fps : nominal_fps;
  return mode;
}

/** What a URI of this driver names: the sequence spec and the camera rate (0 for frames on request); empty spec when
 * the URI is not this driver's or is malformed. */
struct VirtualDeviceUri
{
  std::string spec;
  int camera_fps = 0;
  std::string intrinsics_path; ///< after oniVirtualDeviceIntrinsicsQuery(): the sequence's intrinsics (a file)
};

VirtualDeviceUri
parseVirtualDeviceUri(const char* uri)
{
  VirtualDeviceUri parsed;
  if (uri == nullptr || std::strlen(uri) >= ONI_MAX_STR)
    return parsed;
  const std::string text = uri;
  const std::string on_request = pcl::cad_tracking::oniVirtualDeviceScheme();
  const std::string camera = pcl::cad_tracking::oniVirtualCameraScheme();
  if (text.compare(0, on_request.size(), on_request) == 0) {
    parsed.spec = text.substr(on_request.size());
  } else if (text.compare(0, camera.size(), camera) == 0) {
    const std::size_t slash = text.find('/', camera.size());
    if (slash == std::string::npos)
      return parsed;
    const std::string fps = text.substr(camera.size(), slash - camera.size());
    if (fps.empty() || fps.size() > 4 || fps.find_first_not_of("0123456789") != std::string::npos)
      return parsed;
    parsed.camera_fps = std::atoi(fps.c_str());
    if (parsed.camera_fps < 1 || parsed.camera_fps > 1000)
      return VirtualDeviceUri();
    parsed.spec = text.substr(slash + 1);
  }
  const std::size_t query = parsed.spec.find(pcl::cad_tracking::oniVirtualDeviceIntrinsicsQuery());
  if (query != std::string::npos) {
    parsed.intrinsics_path =
        parsed.spec.substr(query + std::strlen(pcl::cad_tracking::oniVirtualDeviceIntrinsicsQuery()));
    parsed.spec.erase(query);
    if (parsed.intrinsics_path.empty())
      return VirtualDeviceUri();
  }
  // A device that is itself an OpenNI2 camera would open OpenNI2 from inside its driver.
  if (parsed.spec.rfind("openni2", 0) == 0)
    return VirtualDeviceUri();
  return parsed;
}

template <typename Value>
OniStatus
writeProperty(const Value& value, void* data, int* data_size)
{
  if (data == nullptr || data_size == nullptr || *data_size != static_cast<int>(sizeof(Value)))
    return ONI_STATUS_BAD_PARAMETER;
  std::memcpy(data, &value, sizeof(Value));
  return ONI_STATUS_OK;
}

class SequenceStream : public oni::driver::StreamBase
{
public:
  /** camera_fps 0: frames on request (oni_command_serve_frame); otherwise a live camera at that rate. */
  SequenceStream(const DepthSequence& sequence, oni::driver::DriverServices& services, int camera_fps)
      : sequence_(sequence)
      , intrinsics_(sequence.intrinsics())
      , mode_(videoModeOf(intrinsics_, camera_fps))
      , services_(services)
      , camera_fps_(camera_fps)
  {}

  ~SequenceStream() override
  {
    stop();
  }

  OniStatus start() override
  {
    if (started_)
      return ONI_STATUS_OK;
    started_ = true;
    if (camera_fps_ > 0) {
      {
        std::lock_guard<std::mutex> lock(camera_mutex_);
        camera_stopping_ = false;
      }
      camera_ = std::thread([this] { runCamera(); });
    }
    return ONI_STATUS_OK;
  }
  void stop() override
  {
    started_ = false;
    if (camera_.joinable()) {
      {
        std::lock_guard<std::mutex> lock(camera_mutex_);
        camera_stopping_ = true;
      }
      camera_wakeup_.notify_all();
      camera_.join();
    }
  }

  OniBool isPropertySupported(int property) override
  {
    switch (property) {
    case ONI_STREAM_PROPERTY_VIDEO_MODE:
    case ONI_STREAM_PROPERTY_HORIZONTAL_FOV:
    case ONI_STREAM_PROPERTY_VERTICAL_FOV:
    case ONI_STREAM_PROPERTY_MAX_VALUE:
    case ONI_STREAM_PROPERTY_MIN_VALUE:
    case ONI_STREAM_PROPERTY_STRIDE:
    case ONI_STREAM_PROPERTY_MIRRORING:
    case ONI_STREAM_PROPERTY_CROPPING:
    case pcl::cad_tracking::oni_property_frame_count:
      return TRUE;
    default:
      return FALSE;
    }
  }

  OniStatus getProperty(int property, void* data, int* data_size) override
  {
    switch (property) {
    case ONI_STREAM_PROPERTY_VIDEO_MODE:
      return writeProperty(mode_, data, data_size);
    case ONI_STREAM_PROPERTY_HORIZONTAL_FOV:
      return writeProperty(static_cast<float>(2.0 * std::atan(intrinsics_.width / (2.0 * intrinsics_.fx))), data,
                           data_size);
    case ONI_STREAM_PROPERTY_VERTICAL_FOV:
      return writeProperty(static_cast<float>(2.0 * std::atan(intrinsics_.height / (2.0 * intrinsics_.fy))), data,
                           data_size);
    case ONI_STREAM_PROPERTY_MAX_VALUE:
      return writeProperty(65535, data, data_size);
    case ONI_STREAM_PROPERTY_MIN_VALUE:
      return writeProperty(0, data, data_size);
    case ONI_STREAM_PROPERTY_STRIDE:
      return writeProperty(static_cast<int>(intrinsics_.width * sizeof(OniDepthPixel)), data, data_size);
    case ONI_STREAM_PROPERTY_MIRRORING:
      return writeProperty(OniBool(FALSE), data, data_size);
    case ONI_STREAM_PROPERTY_CROPPING: {
      // OniFile drops every frame of a stream whose recording states no cropping, so the full frame is stated.
      OniCropping cropping{};
      cropping.enabled = FALSE;
      cropping.width = mode_.resolutionX;
      cropping.height = mode_.resolutionY;
      return writeProperty(cropping, data, data_size);
    }
    case pcl::cad_tracking::oni_property_frame_count:
      return writeProperty(sequence_.size(), data, data_size);
    default:
      return ONI_STATUS_NOT_SUPPORTED;
    }
  }

  OniStatus setProperty(int property, const void* data, int data_size) override
  {
    // The one video mode may be set again (OpenNI2 tools do); anything else is the sequence's, read-only.
    if (property == ONI_STREAM_PROPERTY_VIDEO_MODE && data != nullptr &&
        data_size == static_cast<int>(sizeof(OniVideoMode))) {
      const auto* mode = static_cast<const OniVideoMode*>(data);
      return mode->pixelFormat == mode_.pixelFormat && mode->resolutionX == mode_.resolutionX &&
                     mode->resolutionY == mode_.resolutionY
                 ? ONI_STATUS_OK
                 : ONI_STATUS_NOT_SUPPORTED;
    }
    if (property == ONI_STREAM_PROPERTY_MIRRORING && data != nullptr && data_size == static_cast<int>(sizeof(OniBool)))
      return *static_cast<const OniBool*>(data) == FALSE ? ONI_STATUS_OK : ONI_STATUS_NOT_SUPPORTED;
    return ONI_STATUS_NOT_SUPPORTED;
  }

  OniBool isCommandSupported(int command) override
  {
    return command == pcl::cad_tracking::oni_command_serve_frame && camera_fps_ == 0 ? TRUE : FALSE;
  }

  OniStatus invoke(int command, void* data, int data_size) override
  {
    if (command != pcl::cad_tracking::oni_command_serve_frame || camera_fps_ > 0)
      return ONI_STATUS_NOT_SUPPORTED;
    if (data == nullptr || data_size != static_cast<int>(sizeof(int)))
      return ONI_STATUS_BAD_PARAMETER;
    if (!started_) {
      services_.errorLoggerAppend("pcl_cad_tracking: the depth stream is not started");
      return ONI_STATUS_BAD_PARAMETER;
    }
    int index = 0;
    std::memcpy(&index, data, sizeof(int));
    try {
      serve(index);
      return ONI_STATUS_OK;
    } catch (const std::exception& error) {
      services_.errorLoggerAppend("pcl_cad_tracking: %s", error.what());
      return ONI_STATUS_ERROR;
    }
  }

private:
  /** The live camera's clock: frame i at start + i / fps, on time however long the previous one took to load (a
   * frame due while the thread was still loading is delivered at once: the camera never runs ahead). */
  void runCamera()
  {
    const auto start = std::chrono::steady_clock::now();
    for (int index = 0; index < sequence_.size(); ++index) {
      const auto due = start + std::chrono::microseconds(static_cast<long long>(index) * 1000000 / camera_fps_);
      std::unique_lock<std::mutex> lock(camera_mutex_);
      if (camera_wakeup_.wait_until(lock, due, [this] { return camera_stopping_; }))
        return;
      lock.unlock();
      try {
        serve(index);
      } catch (const std::exception& error) {
        // A frame the sequence cannot read is a frame the camera does not deliver; the reader sees the gap.
        services_.errorLoggerAppend("pcl_cad_tracking camera: %s", error.what());
      }
    }
  }

  void serve(int index)
  {
    const pcl::cad_tracking::SequenceFrame loaded = sequence_.frame(index);
    OniFrame* frame = getServices().acquireFrame();
    if (frame == nullptr)
      throw std::runtime_error("OpenNI2 has no frame buffer for frame " + std::to_string(index));
    const std::size_t pixels = loaded.depth.depth_m.size();
    if (static_cast<std::size_t>(frame->dataSize) < pixels * sizeof(OniDepthPixel)) {
      getServices().releaseFrame(frame);
      throw std::runtime_error("OpenNI2's frame buffer is too small for frame " + std::to_string(index));
    }
    auto* depth = static_cast<OniDepthPixel*>(frame->data);
    for (std::size_t i = 0; i < pixels; ++i)
      depth[i] = pcl::cad_tracking::depthMetresToOniMillimetres(loaded.depth.depth_m[i]);
    frame->dataSize = static_cast<int>(pixels * sizeof(OniDepthPixel));
    frame->sensorType = ONI_SENSOR_DEPTH;
    frame->timestamp = static_cast<uint64_t>(std::llround(loaded.timestamp_s * 1e6));
    frame->frameIndex = index + 1; // OpenNI2 devices and OniFile count frames from 1
    frame->width = mode_.resolutionX;
    frame->height = mode_.resolutionY;
    frame->videoMode = mode_;
    frame->croppingEnabled = FALSE;
    frame->cropOriginX = 0;
    frame->cropOriginY = 0;
    frame->stride = mode_.resolutionX * static_cast<int>(sizeof(OniDepthPixel));
    raiseNewFrame(frame);
    getServices().releaseFrame(frame);
  }

  const DepthSequence& sequence_;
  pcl::cad_tracking::CameraIntrinsics intrinsics_;
  OniVideoMode mode_;
  oni::driver::DriverServices& services_;
  int camera_fps_ = 0;
  std::atomic<bool> started_{false};
  std::thread camera_;
  std::mutex camera_mutex_;
  std::condition_variable camera_wakeup_;
  bool camera_stopping_ = false;
};

class SequenceDevice : public oni::driver::DeviceBase
{
public:
  SequenceDevice(std::unique_ptr<DepthSequence> sequence, oni::driver::DriverServices& services, int camera_fps)
      : sequence_(std::move(sequence))
      , services_(services)
      , camera_fps_(camera_fps)
  {
    mode_ = videoModeOf(sequence_->intrinsics(), camera_fps_);
    sensor_.sensorType = ONI_SENSOR_DEPTH;
    sensor_.numSupportedVideoModes = 1;
    sensor_.pSupportedVideoModes = &mode_;
  }

  OniStatus getSensorInfoList(OniSensorInfo** sensors, int* count) override
  {
    *sensors = &sensor_;
    *count = 1;
    return ONI_STATUS_OK;
  }

  oni::driver::StreamBase* createStream(OniSensorType type) override
  {
    if (type != ONI_SENSOR_DEPTH)
      return nullptr;
    return new SequenceStream(*sequence_, services_, camera_fps_);
  }

  void destroyStream(oni::driver::StreamBase* stream) override
  {
    delete stream;
  }

  OniBool isPropertySupported(int property) override
  {
    return property == ONI_DEVICE_PROPERTY_IMAGE_REGISTRATION ? TRUE : FALSE;
  }

  OniStatus getProperty(int property, void* data, int* data_size) override
  {
    if (property == ONI_DEVICE_PROPERTY_IMAGE_REGISTRATION)
      return writeProperty(ONI_IMAGE_REGISTRATION_OFF, data, data_size);
    return ONI_STATUS_NOT_SUPPORTED;
  }

private:
  std::unique_ptr<DepthSequence> sequence_;
  oni::driver::DriverServices& services_;
  int camera_fps_ = 0;
  OniVideoMode mode_{};
  OniSensorInfo sensor_{};
};

class SequenceDriver : public oni::driver::DriverBase
{
public:
  explicit SequenceDriver(OniDriverServices* services)
      : oni::driver::DriverBase(services)
  {}

  OniStatus initialize(oni::driver::DeviceConnectedCallback connected,
                       oni::driver::DeviceDisconnectedCallback disconnected,
                       oni::driver::DeviceStateChangedCallback state_changed, void* cookie) override
  {
    const OniStatus status = oni::driver::DriverBase::initialize(connected, disconnected, state_changed, cookie);
    // A virtual camera named in the environment is "plugged in": enumerated like a real one (see oni_io.h).
    const char* camera = std::getenv(pcl::cad_tracking::oniVirtualCameraEnvironmentVariable());
    if (status == ONI_STATUS_OK && camera != nullptr && parseVirtualDeviceUri(camera).camera_fps > 0)
      announce(camera);
    return status;
  }

  OniStatus tryDevice(const char* uri) override
  {
    if (parseVirtualDeviceUri(uri).spec.empty())
      return ONI_STATUS_ERROR;
    announce(uri);
    return ONI_STATUS_OK;
  }

  oni::driver::DeviceBase* deviceOpen(const char* uri, const char* /*mode*/) override
  {
    try {
      const VirtualDeviceUri parsed = parseVirtualDeviceUri(uri);
      if (parsed.spec.empty())
        throw std::invalid_argument(std::string("not a pcl_cad_tracking device URI: ") + (uri ? uri : "(null)"));
      pcl::cad_tracking::DepthSequenceOptions options;
      options.intrinsics.path = parsed.intrinsics_path;
      return new SequenceDevice(pcl::cad_tracking::openDepthSequence(parsed.spec, options), getServices(),
                                parsed.camera_fps);
    } catch (const std::exception& error) {
      getServices().errorLoggerAppend("pcl_cad_tracking: %s", error.what());
      return nullptr;
    }
  }

  void deviceClose(oni::driver::DeviceBase* device) override
  {
    delete device;
  }

  void shutdown() override {}

private:
  void announce(const char* uri)
  {
    const bool camera = parseVirtualDeviceUri(uri).camera_fps > 0;
    OniDeviceInfo info{};
    std::snprintf(info.uri, sizeof(info.uri), "%s", uri);
    std::snprintf(info.vendor, sizeof(info.vendor), "%s", "pcl_cad_tracking");
    std::snprintf(info.name, sizeof(info.name), "%s", camera ? "virtual depth camera" : "depth sequence");
    deviceConnected(&info);
  }
};

} // namespace

ONI_EXPORT_DRIVER(SequenceDriver)
