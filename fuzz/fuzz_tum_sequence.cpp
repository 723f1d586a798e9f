// A TUM RGB-D folder through openDepthSequence(): the input is depth.txt, optionally followed by a line
// "#### groundtruth.txt ####" and groundtruth.txt (the separator is a TUM comment line, so a mutated separator just
// stays in depth.txt). The folder also holds depth/00.png, a valid 4 x 3 frame matching the given intrinsics, and
// depth/adir.png, a directory. Every frame's header is read, and the first few frames are loaded.
#include "fuzz_common.h"

#include <pcl/cad_tracking/io/depth_frame_io.h>
#include <pcl/cad_tracking/io/depth_sequence.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <string>

namespace fuzz = pcl_cad_tracking_fuzz;
namespace ct = pcl::cad_tracking;

namespace {

const char* const separator = "\n#### groundtruth.txt ####\n";

ct::CameraIntrinsics
frameIntrinsics()
{
  ct::CameraIntrinsics intrinsics;
  intrinsics.fx = intrinsics.fy = 5.0;
  intrinsics.cx = 1.5;
  intrinsics.cy = 1.0;
  intrinsics.width = 4;
  intrinsics.height = 3;
  intrinsics.depth_scale_m_per_unit = 0.0002;
  return intrinsics;
}

std::string
folder()
{
  return fuzz::scratchDir() + "/tum";
}

} // namespace

extern "C" int
LLVMFuzzerInitialize(int*, char***)
{
  std::filesystem::create_directories(folder() + "/depth/adir.png");
  ct::DepthFrame frame(4, 3);
  for (std::size_t i = 0; i < frame.depth_m.size(); ++i)
    frame.depth_m[i] = (i % 5 == 0) ? std::numeric_limits<float>::quiet_NaN() : 0.5f + 0.01f * static_cast<float>(i);
  ct::saveDepthPng(folder() + "/depth/00.png", frame, 5000.0);
  return 0;
}

extern "C" int
LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
  const std::string input(reinterpret_cast<const char*>(data), size);
  const std::size_t split = input.find(separator);
  const std::string depth_txt = input.substr(0, split);
  fuzz::writeScratchFile("tum/depth.txt", reinterpret_cast<const std::uint8_t*>(depth_txt.data()), depth_txt.size());
  if (split == std::string::npos) {
    std::remove((folder() + "/groundtruth.txt").c_str());
  }
  else {
    const std::string ground_truth = input.substr(split + std::char_traits<char>::length(separator));
    fuzz::writeScratchFile("tum/groundtruth.txt", reinterpret_cast<const std::uint8_t*>(ground_truth.data()),
                           ground_truth.size());
  }

  fuzz::expectInputErrors([&] {
    ct::DepthSequenceOptions options;
    options.intrinsics.intrinsics = frameIntrinsics();
    const std::unique_ptr<ct::DepthSequence> sequence = ct::openDepthSequence(folder(), options);
    (void)sequence->name();
    (void)sequence->intrinsics();
    (void)sequence->initialCameraFromModel();
    (void)sequence->hasGroundTruth();
    (void)sequence->modelParts();
    const int frames = sequence->size();
    for (int i = 0; i < frames; ++i)
      (void)sequence->frameHeader(i);
    // Frames fail one by one (a missing file, a directory): each is its own expected error.
    for (int i = 0; i < std::min(frames, 4); ++i)
      fuzz::expectInputErrors([&] { (void)sequence->frame(i); });
  });
  return 0;
}
