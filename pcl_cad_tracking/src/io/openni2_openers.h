#pragma once

// How openDepthSequence() and openFrameSource() (io component) reach ONI recordings and live OpenNI2 cameras, which
// the openni2 component reads (oni_io.cpp): it registers its openers when it is loaded, so that io links no OpenNI2.
// Private to the library's components.

#include <pcl/cad_tracking/io/depth_sequence.h>

#include <memory>
#include <string>

namespace pcl {
namespace cad_tracking {
namespace detail {

using OniRecordingOpener = std::unique_ptr<DepthSequence> (*)(const std::string& path, const IntrinsicsSource& intrinsics);
using LiveCameraOpener = std::unique_ptr<FrameSource> (*)(const std::string& uri, const IntrinsicsSource& intrinsics,
                                                          const LiveCameraOptions& options);

/** Called by the openni2 component's static initializer. */
void registerOpenNi2Openers(OniRecordingOpener open_recording, LiveCameraOpener open_camera);

} // namespace detail
} // namespace cad_tracking
} // namespace pcl
