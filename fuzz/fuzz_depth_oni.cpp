// ONI recordings through openOniSequence(): our own structural check of the file (checkOniRecording()), then
// OpenNI2's OniFile driver, which plays it back. The input is the whole .oni file; with no sidecar beside it, the
// intrinsics come from the recording's field of view. The first few frames are read (a frame that fails is its own
// expected error, as in pcl_cad_track, which flags it and goes on).
#include "fuzz_common.h"

#include <pcl/cad_tracking/io/oni_io.h>

#include <algorithm>
#include <cstdint>
#include <memory>
#include <string>

namespace fuzz = pcl_cad_tracking_fuzz;
namespace ct = pcl::cad_tracking;

extern "C" int
LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
  const std::string path = fuzz::writeScratchFile("recording.oni", data, size);
  fuzz::expectInputErrors([&] {
    const std::unique_ptr<ct::DepthSequence> sequence = ct::openOniSequence(path);
    (void)sequence->intrinsics();
    const int frames = sequence->size();
    for (int i = 0; i < std::min(frames, 4); ++i)
      fuzz::expectInputErrors([&] { (void)sequence->frame(i); });
  });
  return 0;
}
