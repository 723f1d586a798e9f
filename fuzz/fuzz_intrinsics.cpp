// loadCameraIntrinsics() on one extension (FUZZ_EXTENSION: ".yaml", ".xml", ".json", ".txt"). It dispatches by
// extension and content: .yaml to the ROS or OpenCV FileStorage reader, .xml to the ViSP or OpenCV reader, .json to
// the Open3D, OpenCV or RealSense reader, .txt to the rs-enumerate-devices reader. Each input is read twice: without
// a size (0 x 0: the file must state it) and asking for 640 x 480 (picks among cameras / streams, sizes files
// without one, such as ViSP's model-based-tracker XML).
#include "fuzz_common.h"

#include <pcl/cad_tracking/io/camera_intrinsics_io.h>

#include <cstdint>
#include <string>

#ifndef FUZZ_EXTENSION
#error "FUZZ_EXTENSION (e.g. \".yaml\") must be defined"
#endif

namespace fuzz = pcl_cad_tracking_fuzz;
namespace ct = pcl::cad_tracking;

extern "C" int
LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
  const std::string path = fuzz::writeScratchFile(std::string("camera") + FUZZ_EXTENSION, data, size);
  fuzz::expectInputErrors([&] { (void)ct::loadCameraIntrinsics(path); });
  fuzz::expectInputErrors([&] { (void)ct::loadCameraIntrinsics(path, 640, 480); });
  return 0;
}
