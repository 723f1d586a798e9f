// The depth-frame readers, one per target by FUZZ_EXTENSION: ".pcd" loadOrganizedPcd(), ".png" loadDepthPng(),
// ".bin" loadVispDepthBin(); each input also goes through readDepthImageSize(), the header-only reader that sizes
// intrinsics from a sequence's first frame.
#include "fuzz_common.h"

#include <pcl/cad_tracking/io/depth_frame_io.h>
#include <pcl/cad_tracking/io/depth_sequence.h>

#include <cstdint>
#include <string>

#ifndef FUZZ_EXTENSION
#error "FUZZ_EXTENSION (\".pcd\", \".png\" or \".bin\") must be defined"
#endif

namespace fuzz = pcl_cad_tracking_fuzz;
namespace ct = pcl::cad_tracking;

extern "C" int
LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
  static const std::string extension = FUZZ_EXTENSION;
  const std::string path = fuzz::writeScratchFile("frame" + extension, data, size);
  fuzz::expectInputErrors([&] {
    const ct::ImageSize image_size = ct::readDepthImageSize(path);
    (void)image_size;
  });
  fuzz::expectInputErrors([&] {
    if (extension == ".pcd") {
      (void)ct::loadOrganizedPcd(path);
    }
    else if (extension == ".png") {
      (void)ct::loadDepthPng(path, 5000.0); // TUM RGB-D's units
    }
    else {
      (void)ct::loadVispDepthBin(path, 1.0 / 32767.5); // ViSP Castle-simu's scale
    }
  });
  return 0;
}
