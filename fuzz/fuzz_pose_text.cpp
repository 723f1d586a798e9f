// The pose readers (io/pose_io.h): loadPoseMatrixText() on the input as a file, parsePoseText() on it as a
// command-line string; and parseCadModelPart() (model/cad_model_io.h), the PATH@MATRIX@scale=S parser, which
// shares the matrix syntax.
#include "fuzz_common.h"

#include <pcl/cad_tracking/io/pose_io.h>
#include <pcl/cad_tracking/model/cad_model_io.h>

#include <cstdint>
#include <string>

namespace fuzz = pcl_cad_tracking_fuzz;
namespace ct = pcl::cad_tracking;

extern "C" int
LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
  const std::string path = fuzz::writeScratchFile("pose.txt", data, size);
  const std::string text(reinterpret_cast<const char*>(data), size);
  fuzz::expectInputErrors([&] { (void)ct::loadPoseMatrixText(path); });
  fuzz::expectInputErrors([&] { (void)ct::parsePoseText(text, "fuzz"); });
  fuzz::expectInputErrors([&] { (void)ct::parseCadModelPart(text); });
  return 0;
}
