// A folder of organized PCD clouds as a DepthSequence, frames in natural file-name order.

#include <pcl/cad_tracking/io/depth_frame_io.h>
#include <pcl/cad_tracking/io/depth_sequence.h>
#include <pcl/cad_tracking/common/input_error.h>

#include "../common/text_parsing.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <stdexcept>

namespace pcl {
namespace cad_tracking {

namespace {

bool
isDigit(char c)
{
  return c >= '0' && c <= '9';
}

/** Natural order: digit runs compare by value (leading zeros ignored), everything else byte by byte; names equal in
 * that order (`a01`, `a1`) fall back to byte order, so the order is total and does not depend on the file system. */
bool
naturalLess(const std::string& a, const std::string& b)
{
  std::size_t i = 0;
  std::size_t j = 0;
  while (i < a.size() && j < b.size()) {
    if (isDigit(a[i]) && isDigit(b[j])) {
      std::size_t a_end = i;
      while (a_end < a.size() && isDigit(a[a_end]))
        ++a_end;
      std::size_t b_end = j;
      while (b_end < b.size() && isDigit(b[b_end]))
        ++b_end;
      std::size_t a_start = i;
      while (a_start + 1 < a_end && a[a_start] == '0')
        ++a_start;
      std::size_t b_start = j;
      while (b_start + 1 < b_end && b[b_start] == '0')
        ++b_start;
      // Without leading zeros, the longer run is the larger number; equal lengths compare digit by digit.
      if (a_end - a_start != b_end - b_start)
        return a_end - a_start < b_end - b_start;
      const int digits = a.compare(a_start, a_end - a_start, b, b_start, b_end - b_start);
      if (digits != 0)
        return digits < 0;
      i = a_end;
      j = b_end;
    } else {
      if (a[i] != b[j])
        return static_cast<unsigned char>(a[i]) < static_cast<unsigned char>(b[j]);
      ++i;
      ++j;
    }
  }
  const bool a_done = i == a.size();
  const bool b_done = j == b.size();
  if (a_done != b_done)
    return a_done;
  return a < b;
}

std::string
folderName(const std::string& folder)
{
  std::filesystem::path path = std::filesystem::path(folder).lexically_normal();
  if (path.filename().empty())
    path = path.parent_path();
  return path.filename().string();
}

class PcdFolderSequence : public DepthSequence
{
public:
  PcdFolderSequence(const std::string& folder, const PcdFolderOptions& options)
      : name_(folderName(folder))
      , frames_per_second_(options.frames_per_second)
  {
    if (!(options.frames_per_second > 0.0) || !std::isfinite(options.frames_per_second))
      throw std::invalid_argument("PCD folder sequence: frames_per_second must be positive, got " +
                                  std::to_string(options.frames_per_second));
    namespace fs = std::filesystem;
    std::error_code error;
    if (!fs::is_directory(folder, error))
      throw InputError(folder, 0, "not a directory; expected a folder of organized .pcd clouds");
    std::vector<std::string> names;
    for (const fs::directory_entry& entry : fs::directory_iterator(folder, error))
      if (entry.is_regular_file(error) && detail::lowerCaseExtension(entry.path().string()) == ".pcd")
        names.push_back(entry.path().filename().string());
    if (names.empty())
      throw InputError(folder, 0, "holds no .pcd files");
    std::sort(names.begin(), names.end(), naturalLess);
    for (const std::string& name : names)
      paths_.push_back(folder + "/" + name);
    intrinsics_ = options.intrinsics.resolve(paths_, "PCD folder " + folder);
  }

  std::string name() const override
  {
    return name_;
  }
  int size() const override
  {
    return static_cast<int>(paths_.size());
  }
  CameraIntrinsics intrinsics() const override
  {
    return intrinsics_;
  }
  std::optional<Eigen::Isometry3d> initialCameraFromModel() const override
  {
    return std::nullopt;
  }
  bool hasGroundTruth() const override
  {
    return false;
  }

protected:
  SequenceFrame loadFrame(int index) const override
  {
    SequenceFrame frame = loadFrameHeader(index);
    frame.depth = loadOrganizedPcd(frame.path);
    return frame;
  }
  SequenceFrame loadFrameHeader(int index) const override
  {
    SequenceFrame frame;
    frame.index = index;
    frame.timestamp_s = index / frames_per_second_;
    frame.path = paths_[static_cast<std::size_t>(index)];
    return frame;
  }

private:
  std::string name_;
  double frames_per_second_;
  std::vector<std::string> paths_;
  CameraIntrinsics intrinsics_;
};

} // namespace

std::unique_ptr<DepthSequence>
openPcdFolderSequence(const std::string& folder, const PcdFolderOptions& options)
{
  return std::make_unique<PcdFolderSequence>(folder, options);
}

} // namespace cad_tracking
} // namespace pcl
