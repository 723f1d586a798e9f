// A ViSP dataset folder through openDepthSequence(): the Castle-simu layout (Depth/Depth_NNNN.bin,
// CameraPose/Camera_NNN.txt, Models/) or the castel layout (castel/depth_image_NNNN.bin), built from the input.
// The input lists files: each "@@ NAME" line starts one, the lines after it (up to the next "@@ ") are its bytes.
// A file whose bytes are "#frame W H" is written as a valid ViSP .bin frame of W x H pixels (at most 640 x 480), so
// that mutations can make whole frames cheaply; the .bin and pose readers' own parsing has its own targets.
// Names are kept inside the scratch folder (letters, digits, '_', '-', '.', '/'; no "..", at most 32 files).
// Every frame's header is read, the first frames are loaded, and the sequence's metadata is asked for.
#include "fuzz_common.h"

#include <pcl/cad_tracking/io/depth_sequence.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>

namespace fuzz = pcl_cad_tracking_fuzz;
namespace ct = pcl::cad_tracking;
namespace fs = std::filesystem;

namespace {

bool
safeName(const std::string& name)
{
  if (name.empty() || name.size() > 64 || name[0] == '/' || name.find("..") != std::string::npos)
    return false;
  return std::all_of(name.begin(), name.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '-' ||
           c == '.' || c == '/';
  });
}

/** A ViSP depth .bin: u32 height, u32 width (little-endian), then the values. */
std::string
binFrame(unsigned width, unsigned height)
{
  std::string bytes;
  const auto put32 = [&bytes](std::uint32_t value) {
    for (int i = 0; i < 4; ++i)
      bytes.push_back(static_cast<char>((value >> (8 * i)) & 0xFF));
  };
  put32(height);
  put32(width);
  for (unsigned i = 0; i < width * height; ++i) {
    const std::uint16_t value = static_cast<std::uint16_t>(i % 7 == 0 ? 0 : 20000 + (i % 640));
    bytes.push_back(static_cast<char>(value & 0xFF));
    bytes.push_back(static_cast<char>(value >> 8));
  }
  return bytes;
}

} // namespace

extern "C" int
LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
  const std::string input(reinterpret_cast<const char*>(data), size);
  const fs::path folder = fs::path(fuzz::scratchDir()) / "visp";
  std::error_code error;
  fs::remove_all(folder, error);
  fs::create_directories(folder, error);

  int files = 0;
  std::size_t at = input.find("@@ ");
  while (at != std::string::npos && files < 32) {
    const std::size_t name_end = input.find('\n', at);
    if (name_end == std::string::npos)
      break;
    const std::string name = input.substr(at + 3, name_end - at - 3);
    const std::size_t next = input.find("\n@@ ", name_end);
    std::string content =
        input.substr(name_end + 1, next == std::string::npos ? std::string::npos : next - name_end - 1);
    at = next == std::string::npos ? std::string::npos : next + 1;
    if (!safeName(name))
      continue;
    unsigned width = 0, height = 0;
    if (std::sscanf(content.c_str(), "#frame %u %u", &width, &height) == 2 && width <= 640 && height <= 480)
      content = binFrame(width, height);
    const fs::path file = folder / name;
    fs::create_directories(file.parent_path(), error);
    std::ofstream(file, std::ios::binary) << content;
    ++files;
  }

  fuzz::expectInputErrors([&] {
    const std::unique_ptr<ct::DepthSequence> sequence = ct::openDepthSequence(folder.string());
    (void)sequence->name();
    (void)sequence->intrinsics();
    (void)sequence->initialCameraFromModel();
    (void)sequence->hasGroundTruth();
    (void)sequence->modelParts();
    const int frames = sequence->size();
    for (int i = 0; i < std::min(frames, 64); ++i)
      fuzz::expectInputErrors([&] { (void)sequence->frameHeader(i); });
    for (int i = 0; i < std::min(frames, 3); ++i)
      fuzz::expectInputErrors([&] { (void)sequence->frame(i); });
  });
  return 0;
}
