// RealSense: the distortion models shared by the text and JSON layouts, and the choice between those layouts.

#include "camera_intrinsics_realsense.h"

#include "../common/text_parsing.h"

#include <algorithm>

namespace pcl {
namespace cad_tracking {
namespace detail {
namespace intrinsics_io {

namespace {

CameraIntrinsics
fromRealSenseFile(const std::string& path, const std::string& content, int width, int height,
                  const std::string& stream_name)
{
  const char first = firstContentCharacter(content);
  if (first == '{' || first == '[')
    return fromRealSenseJson(path, parseYamlDocument(path, content, "JSON"), width, height, stream_name);
  return fromRealSenseText(path, content, width, height, stream_name);
}

} // namespace

const char*
realSenseModelName(RealSenseModel model)
{
  switch (model) {
  case RealSenseModel::none:
    return "None";
  case RealSenseModel::modified_brown_conrady:
    return "Modified Brown Conrady";
  case RealSenseModel::inverse_brown_conrady:
    return "Inverse Brown Conrady";
  case RealSenseModel::ftheta:
    return "Ftheta";
  case RealSenseModel::brown_conrady:
    return "Brown Conrady";
  case RealSenseModel::kannala_brandt4:
    return "Kannala Brandt4";
  }
  return "?";
}

std::optional<RealSenseModel>
realSenseModelFromInteger(int value)
{
  if (value < 0 || value > static_cast<int>(RealSenseModel::kannala_brandt4))
    return std::nullopt;
  return static_cast<RealSenseModel>(value);
}

std::optional<RealSenseModel>
realSenseModelFromName(const std::string& name)
{
  std::string key = detail::lowerCase(detail::trimmed(name));
  if (key.compare(0, 11, "distortion.") == 0)
    key = key.substr(11);
  std::replace(key.begin(), key.end(), '_', ' ');
  std::replace(key.begin(), key.end(), '-', ' ');
  if (key == "none")
    return RealSenseModel::none;
  if (key == "brown conrady" || key == "brown")
    return RealSenseModel::brown_conrady;
  if (key == "inverse brown conrady" || key == "inverse brown")
    return RealSenseModel::inverse_brown_conrady;
  if (key == "modified brown conrady" || key == "modified brown")
    return RealSenseModel::modified_brown_conrady;
  if (key == "ftheta")
    return RealSenseModel::ftheta;
  if (key == "kannala brandt4")
    return RealSenseModel::kannala_brandt4;
  return std::nullopt;
}

BrownConradyDistortion
realSenseDistortion(const std::string& path, int line, RealSenseModel model, const std::vector<double>& coeffs)
{
  const bool all_zero = std::all_of(coeffs.begin(), coeffs.end(), [](double c) { return c == 0.0; });
  const std::string name = realSenseModelName(model);
  switch (model) {
  case RealSenseModel::brown_conrady: {
    // librealsense's Brown Conrady is OpenCV's: coefficients k1, k2, p1, p2, k3, undistorted to distorted.
    BrownConradyDistortion distortion;
    distortion.k1 = coeffs[0];
    distortion.k2 = coeffs[1];
    distortion.p1 = coeffs[2];
    distortion.p2 = coeffs[3];
    distortion.k3 = coeffs[4];
    return distortion;
  }
  case RealSenseModel::none:
    if (!all_zero)
      throw InputError(path, line, "distortion model None with non-zero coefficients; the file contradicts itself");
    return {};
  case RealSenseModel::inverse_brown_conrady:
  case RealSenseModel::modified_brown_conrady:
    // Both differ from Brown-Conrady only through their coefficients: with all of them zero they are the identity.
    if (!all_zero)
      throw InputError(path, line,
                       "unsupported distortion model '" + name +
                           "' with non-zero coefficients; only Brown Conrady (k1, k2, p1, p2, k3) is supported, "
                           "and '" +
                           name + "' when all its coefficients are zero");
    return {};
  case RealSenseModel::ftheta:
  case RealSenseModel::kannala_brandt4:
    break;
  }
  throw InputError(path, line,
                   "unsupported distortion model '" + name +
                       "' (a fisheye model, never a pinhole camera); only Brown Conrady is supported");
}

} // namespace intrinsics_io
} // namespace detail

CameraIntrinsics
loadRealSenseIntrinsics(const std::string& path, int width, int height, const std::string& stream_name)
{
  using namespace detail::intrinsics_io;
  requireNonNegativeSize("loadRealSenseIntrinsics", width, height);
  return fromRealSenseFile(path, readWholeFile(path), width, height, stream_name);
}

} // namespace cad_tracking
} // namespace pcl
