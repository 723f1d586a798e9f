// The virtual OpenNI2 device of pcl_cad_tracking: an OpenNI2 driver (OniDriverAPI.h) whose devices are the depth
// sequences openDepthSequence() reads. URI `pcl_cad_tracking://SPEC` (oniVirtualDeviceScheme()) serves
// openDepthSequence(SPEC) as one depth stream, ONI_PIXEL_FORMAT_DEPTH_1_MM (depthMetresToOniMillimetres()): the
// millimetre is what OniFile / PS1080 recordings carry and what every OpenNI2 tool reads; sub-millimetre depth
// (rendered sequences) is rounded, and the round trip is exact against the source rounded the same way.
//
// Frames are served on request, not on a clock: the stream command oni_command_serve_frame delivers the frame it
// names before it returns, so a recorder sees every frame exactly once however slow the sequence's files load.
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

#include <cmath>
#include <cstdio>
#include <cstring>
#include <exception>
#include <memory>
#include <string>

namespace {

using pcl::cad_tracking::DepthSequence;

constexpr int nominal_fps = 30;

OniVideoMode
videoModeOf(const pcl::cad_tracking::CameraIntrinsics& intrinsics)
{
  OniVideoMode mode{};
  mode.pixelFormat = ONI_PIXEL_FORMAT_DEPTH_1_MM;
  mode.resolutionX = intrinsics.width;
  mode.resolutionY = intrinsics.height;
  mode.fps = nominal_fps;
  return mode;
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
  SequenceStream(const DepthSequence& sequence, oni::driver::DriverServices& services)
      : sequence_(sequence)
      , intrinsics_(sequence.intrinsics())
      , mode_(videoModeOf(intrinsics_))
      , services_(services)
  {}

  OniStatus start() override
  {
    started_ = true;
    return ONI_STATUS_OK;
  }
  void stop() override
  {
    started_ = false;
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
    return command == pcl::cad_tracking::oni_command_serve_frame ? TRUE : FALSE;
  }

  OniStatus invoke(int command, void* data, int data_size) override
  {
    if (command != pcl::cad_tracking::oni_command_serve_frame)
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
  bool started_ = false;
};

class SequenceDevice : public oni::driver::DeviceBase
{
public:
  SequenceDevice(std::unique_ptr<DepthSequence> sequence, oni::driver::DriverServices& services)
      : sequence_(std::move(sequence))
      , services_(services)
  {
    mode_ = videoModeOf(sequence_->intrinsics());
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
    return new SequenceStream(*sequence_, services_);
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
  OniVideoMode mode_{};
  OniSensorInfo sensor_{};
};

class SequenceDriver : public oni::driver::DriverBase
{
public:
  explicit SequenceDriver(OniDriverServices* services)
      : oni::driver::DriverBase(services)
  {}

  OniStatus tryDevice(const char* uri) override
  {
    const std::string scheme = pcl::cad_tracking::oniVirtualDeviceScheme();
    if (uri == nullptr || std::strncmp(uri, scheme.c_str(), scheme.size()) != 0 || std::strlen(uri) == scheme.size() ||
        std::strlen(uri) >= ONI_MAX_STR)
      return ONI_STATUS_ERROR;
    OniDeviceInfo info{};
    std::snprintf(info.uri, sizeof(info.uri), "%s", uri);
    std::snprintf(info.vendor, sizeof(info.vendor), "%s", "pcl_cad_tracking");
    std::snprintf(info.name, sizeof(info.name), "%s", "depth sequence");
    deviceConnected(&info);
    return ONI_STATUS_OK;
  }

  oni::driver::DeviceBase* deviceOpen(const char* uri, const char* /*mode*/) override
  {
    const std::string scheme = pcl::cad_tracking::oniVirtualDeviceScheme();
    try {
      const std::string spec = std::string(uri).substr(scheme.size());
      return new SequenceDevice(pcl::cad_tracking::openDepthSequence(spec), getServices());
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
};

} // namespace

ONI_EXPORT_DRIVER(SequenceDriver)
