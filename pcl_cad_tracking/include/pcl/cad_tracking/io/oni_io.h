#pragma once

#include <pcl/cad_tracking/io/depth_sequence.h>

#include <cmath>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>

namespace pcl {
namespace cad_tracking {

// ONI recordings through OpenNI2's own drivers (Debian: libopenni2-0, libopenni2-dev). Nothing here parses the ONI
// format: recording goes through openni::Recorder, playback through Debian's OniFile driver.
//
// How OpenNI2 finds its drivers (OpenNI 2.2 as Debian builds it, Source/Core/OniContext.cpp): it reads the fixed
// file /etc/openni2/OpenNI.ini and loads every lib*.so.0 (Debian's suffix) in <directory of
// libOpenNI2.so.0>/OpenNI2/Drivers, the directory being the path the dynamic loader recorded for libOpenNI2 (dladdr),
// unless that INI sets [Drivers] Repository (relative to the same directory, or absolute). Environment variables play
// no part. The build tree (and a prefix install) therefore holds a symbolic link lib/libOpenNI2.so.0 to Debian's
// library beside libpcl_cad_tracking_openni2.so, whose RUNPATH makes the loader take that link, and
// lib/OpenNI2/Drivers/ holds our driver and a link to Debian's libOniFile.so.0: one process sees both. The .deb instead
// puts the driver into Debian's own drivers folder (docs/PACKAGING.md). oniDriverFolder() says which folder a process
// actually uses.

/** \brief "pcl_cad_tracking://": the URI scheme of the virtual OpenNI2 device of this project's driver
 * (libpcl_cad_tracking_oni_driver.so.0). `pcl_cad_tracking://SPEC` serves the depth frames of
 * openDepthSequence(SPEC), e.g. `pcl_cad_tracking://castle-simu` or `pcl_cad_tracking:///path/to/folder`. */
inline const char*
oniVirtualDeviceScheme()
{
  return "pcl_cad_tracking://";
}

/** \brief URI scheme of the virtual driver's live cameras: `pcl_cad_tracking-camera://FPS/SPEC` streams
 * openDepthSequence(SPEC) on its own clock, frame i at i / FPS seconds after the stream starts, whether or not anyone
 * reads it, the way a connected camera does; after the last frame it delivers nothing more (an unplugged camera).
 * Build one with oniVirtualCameraUri(). */
inline const char*
oniVirtualCameraScheme()
{
  return "pcl_cad_tracking-camera://";
}

/** \brief The virtual live camera that streams openDepthSequence(`sequence_spec`) at `fps` frames per second. */
inline std::string
oniVirtualCameraUri(const std::string& sequence_spec, int fps)
{
  return oniVirtualCameraScheme() + std::to_string(fps) + "/" + sequence_spec;
}

/** \brief Environment variable: when it holds a virtual camera URI (oniVirtualCameraUri()), the virtual driver
 * announces that camera as connected, so that openni::ANY_DEVICE (`pcl_cad_track -sequence openni2`) finds it the way
 * it finds a plugged-in camera. Lets tests run the live path end to end without hardware. */
inline const char*
oniVirtualCameraEnvironmentVariable()
{
  return "PCL_CAD_TRACKING_VIRTUAL_CAMERA";
}

/** \brief What follows SPEC in a virtual device URI to give the sequence its intrinsics from a file (recordOni()). */
inline const char*
oniVirtualDeviceIntrinsicsQuery()
{
  return "?intrinsics=";
}

/** \brief File name of the virtual device's driver inside OpenNI2's driver folder. */
inline const char*
oniVirtualDriverFileName()
{
  return "libpcl_cad_tracking_oni_driver.so.0";
}

/** \brief The virtual device's depth stream command that serves one frame: data is an int, the 0-based frame index.
 * The stream delivers exactly the frame asked for and no other, so a recording loses none. */
constexpr int oni_command_serve_frame = 0x1D0F0001;
/** \brief The virtual device's depth stream property (int, read-only): the sequence's number of frames. */
constexpr int oni_property_frame_count = 0x1D0F0002;

/** \brief Depth in metres -> ONI_PIXEL_FORMAT_DEPTH_1_MM: round to the nearest millimetre; NaN, non-positive and
 * depth that rounds to 0 become 0 (OpenNI's "no depth"); beyond 65.535 m becomes 0 too (not representable). The
 * virtual driver encodes with this, so a test can compare a played-back recording against the source exactly. */
inline std::uint16_t
depthMetresToOniMillimetres(float depth_m)
{
  if (!(depth_m > 0.0f) || !std::isfinite(depth_m))
    return 0;
  const double millimetres = std::round(static_cast<double>(depth_m) * 1000.0);
  if (millimetres < 1.0 || millimetres > 65535.0)
    return 0;
  return static_cast<std::uint16_t>(millimetres);
}

/** \brief The folder OpenNI2 loads its drivers from in this process (see the comment above), computed as OpenNI2
 * computes it: from where libOpenNI2.so.0 was loaded and /etc/openni2/OpenNI.ini's [Drivers] Repository. */
std::string oniDriverFolder();

/** \brief What recordOni() wrote. */
struct OniRecording
{
  std::string oni_path;        ///< the recording
  std::string intrinsics_path; ///< its sidecar, oni_path + ".yaml" (ROS camera_info, exact intrinsics)
  int frames = 0;              ///< frames recorded, all of the sequence's (or max_frames)
  CameraIntrinsics intrinsics; ///< as written to the sidecar (depth_scale_m_per_unit 0.001: ONI's millimetres)
};

/** \brief Records the depth frames of openDepthSequence(sequence_spec) to an ONI file through OpenNI2 alone: opens
 * the virtual device `pcl_cad_tracking://SPEC` with openni::Device::open(), creates its depth VideoStream
 * (ONI_PIXEL_FORMAT_DEPTH_1_MM, depthMetresToOniMillimetres()), attaches an openni::Recorder losslessly
 * (attach(stream, false): OpenNI's 16z codec, no JPEG) and serves the frames one at a time, reading each back before
 * the next, so none is dropped. The recording carries the field of view as OniFile/PS1080 recordings do (xnFOV,
 * from ONI_STREAM_PROPERTY_HORIZONTAL_FOV / VERTICAL_FOV, hfov = 2 atan(w / (2 fx)) stored as float, which loses cx,
 * cy and fy != fx); the exact intrinsics go to the sidecar `oni_path + ".yaml"` (saveRosCameraInfoYaml), which
 * openOniSequence() prefers.
 *
 * OpenNI 2.2's Recorder drops, unreported, the frames that arrive before its thread has handled start(); recordOni()
 * therefore waits before the first frame and counts the frames OniFile finds in the finished file, recording again
 * with a longer wait when any is missing. (The Recorder also leaves the file about twice as long as its records,
 * zeros after the END record; OniFile reads such files, and so does every OpenNI2 tool.)
 * \param[in] sequence_spec as openDepthSequence() takes it
 * \param[in] oni_path the ONI file to create or overwrite
 * \param[in] max_frames record only the first max_frames frames; 0 = all
 * \param[in] intrinsics for sequences whose frames carry none (PCD folders, TUM folders without depth_camera.yaml) or
 *            to replace a dataset's (openDepthSequence()'s DepthSequenceOptions::intrinsics). They reach the driver as
 *            the sidecar, written first and named in the device URI (`pcl_cad_tracking://SPEC?intrinsics=SIDECAR`);
 *            OpenNI2 limits a URI to 255 characters, which a longer path exceeds (an error saying so).
 * \throws InputError for an unusable sequence or a frame that fails to load (naming it)
 * \throws std::runtime_error when OpenNI2 fails (its extended error included) or the driver is not installed */
OniRecording recordOni(const std::string& sequence_spec, const std::string& oni_path, int max_frames = 0,
                       const IntrinsicsSource& intrinsics = {});

/** \brief Plays an ONI file back as a DepthSequence through OpenNI2's OniFile driver: PlaybackControl speed -1
 * (each frame when read, reproducible) and repeat on. Depth in metres, NaN for OpenNI's 0; DEPTH_1_MM and
 * DEPTH_100_UM streams. Frames are read in order: increasing indices, as pcl_cad_track asks for them, cost one read
 * each; an earlier frame is reached by reading on through the player's wrap to frame 0 (up to size() reads), never
 * by reopening (closing an OniFile playback is what its player thread can crash on: see closePlayback() in
 * oni_io.cpp). Every frame's OniFile frame index is checked against the one asked for, so a recording shorter than
 * its header says is an error, not a repeated frame. frame() is serialized by a mutex (OpenNI's playback has one
 * position). PlaybackControl::seek() is not used: at speed -1 OniFile 2.2 never
 * completes a seek (its player thread waits for a frame request while seek() waits for it).
 *
 * Intrinsics, in this order: the sidecar `path + ".yaml"` when present; else `intrinsics` (values or a file); else
 * the recording's field of view with fx = w / (2 tan(hfov / 2)), fy likewise, cx = (w - 1) / 2, cy = (h - 1) / 2.
 * Which one was used, and the device's image registration mode, is printed when the file opens (pcl::console) and
 * returned by describeOniSequence(). No ground truth, no initial pose, no model.
 * \throws InputError naming the file when it is missing, not a regular file, not an ONI file, truncated, or holds no
 *         depth stream */
std::unique_ptr<DepthSequence> openOniSequence(const std::string& path, const IntrinsicsSource& intrinsics = {});

/** \brief What a live camera delivered and what was taken of it (liveCameraCounts()). */
struct LiveCameraCounts
{
  int taken_frames = 0;   ///< frames read from the device and handed out by next()
  int dropped_frames = 0; ///< frames the device delivered between two taken ones: the reader was too slow for them
  long long first_device_index = 0, last_device_index = 0; ///< the device's frame indices of the first and last taken
};

/** \brief Opens a connected OpenNI2 device (any driver in oniDriverFolder(): Debian's PS1080 and PSLink for PrimeSense
 * and Asus cameras, the virtual camera oniVirtualCameraUri()) as a live FrameSource: `uri` names it, empty opens
 * openni::ANY_DEVICE, the first connected one. Depth mirroring is switched off (refused where it cannot be).
 *
 * Live means real time, and a stream only: no length, no frame by index, no way back. The depth stream starts at the
 * first next() (not at opening, so that setting up a tracker costs no frames); each next() waits for a frame the
 * reader has not seen and takes the newest one (OpenNI2 keeps one frame per stream), so whatever the camera delivered
 * while the reader was busy is dropped, counted from the device's frame indices (liveCameraCounts()). A delivered frame
 * that cannot be used (unreadable, another size) is handed out with SequenceFrame::read_error and the stream goes on.
 * next() returns false once options.max_frames frames were handed out (when positive) or when no frame comes for
 * options.frame_timeout_s; endReason() says which. Intrinsics: `intrinsics` when given, else the stream's fields of
 * view with the principal point at the centre (as openOniSequence()). No ground truth, no initial pose.
 * \throws std::runtime_error when no device opens or it has no usable depth stream; std::invalid_argument for a
 *         recording (play it with openOniSequence()) or bad options */
std::unique_ptr<FrameSource> openOpenNi2Camera(const std::string& uri, const IntrinsicsSource& intrinsics = {},
                                               const LiveCameraOptions& options = {});

/** \brief For a source from openOpenNi2Camera(): what it took and dropped so far; nullopt for any other source. */
std::optional<LiveCameraCounts> liveCameraCounts(const FrameSource& source);

/** \brief For a source from openOniSequence() or openOpenNi2Camera(): where its intrinsics came from and its
 * registration mode (for a camera also its URI and rate), one line; empty for any other source. */
std::string describeOniSequence(const FrameSource& source);

} // namespace cad_tracking
} // namespace pcl
