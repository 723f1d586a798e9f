// OpenCV FileStorage: what its YAML, JSON and XML layouts share, and the choice between them.

#include "camera_intrinsics_opencv.h"

namespace pcl {
namespace cad_tracking {
namespace detail {
namespace intrinsics_io {

namespace {

/** FileStorage writes "%YAML:1.0" as its first line, a YAML 1.0 directive spelling that YAML 1.1 and 1.2 reject;
 * blanking that line (not deleting it) keeps yaml-cpp's line numbers those of the file. */
std::string
withoutOpenCvYamlHeader(std::string content)
{
  const std::size_t start = content.compare(0, 3, "\xEF\xBB\xBF") == 0 ? 3 : 0;
  if (content.compare(start, 6, "%YAML:") == 0) {
    const std::size_t end = content.find('\n', start);
    content.erase(start, (end == std::string::npos ? content.size() : end) - start);
  }
  return content;
}

} // namespace

CameraIntrinsics
intrinsicsFromOpenCv(const std::string& path, const OpenCvCalibration& calibration, int width, int height)
{
  if (calibration.fisheye)
    throw InputError(path, calibration.fisheye_line,
                     "'fisheye_model' is set: the coefficients are OpenCV's fisheye (Kannala-Brandt) model, which is "
                     "not supported; only Brown-Conrady (k1, k2, p1, p2, k3) is");
  const OpenCvMatrix& k = calibration.camera_matrix;
  if (k.rows != 3 || k.cols != 3)
    throw InputError(path, k.line, "'" + k.key + "' must be 3 x 3, got " + sizeText(k.rows, k.cols));
  if (!isPinholeRowMajor(k.values))
    throw InputError(path, k.line, "'" + k.key + "' must have the form [fx, 0, cx, 0, fy, cy, 0, 0, 1] (no skew)");
  const OpenCvMatrix& d = calibration.distortion;
  if (d.rows != 1 && d.cols != 1 && !d.values.empty())
    throw InputError(path, d.line, "'" + d.key + "' must be a 1 x N or N x 1 vector, got " + sizeText(d.rows, d.cols));

  CameraIntrinsics intrinsics;
  intrinsics.fx = k.values[0];
  intrinsics.cx = k.values[2];
  intrinsics.fy = k.values[4];
  intrinsics.cy = k.values[5];
  intrinsics.distortion = brownConradyFromOpenCvOrder(path, d.line, "'" + d.key + "'", d.values);
  intrinsics.width = calibration.width;
  intrinsics.height = calibration.height;
  applySize(path, width, height, intrinsics);
  validateOrThrow(path, intrinsics);
  return intrinsics;
}

bool
looksLikeOpenCvYaml(const std::string& content)
{
  const std::size_t start = content.compare(0, 3, "\xEF\xBB\xBF") == 0 ? 3 : 0;
  return content.compare(start, 6, "%YAML:") == 0 || content.find("!!opencv-matrix") != std::string::npos;
}

CameraIntrinsics
fromOpenCvFile(const std::string& path, const std::string& content, int width, int height)
{
  if (firstContentCharacter(content) == '<')
    return fromOpenCvXml(path, parseXml(path, content), width, height);
  const YAML::Node root = parseYamlDocument(path, withoutOpenCvYamlHeader(content), "YAML");
  return fromOpenCvYamlDocument(path, root, width, height);
}

} // namespace intrinsics_io
} // namespace detail

CameraIntrinsics
loadOpenCvCameraFile(const std::string& path, int width, int height)
{
  using namespace detail::intrinsics_io;
  requireNonNegativeSize("loadOpenCvCameraFile", width, height);
  return fromOpenCvFile(path, readWholeFile(path), width, height);
}

} // namespace cad_tracking
} // namespace pcl
