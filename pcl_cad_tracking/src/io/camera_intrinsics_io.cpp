// loadCameraIntrinsics(): the choice of reader by extension and content; each format's reader is in its own
// camera_intrinsics_<format>.cpp.
//
// Parsers: YAML (ROS, OpenCV FileStorage) and JSON (Open3D, RealSense, OpenCV FileStorage) both go through yaml-cpp;
// JSON is a subset of YAML 1.2 by the YAML specification's design. For JSON, yaml-cpp was chosen over the two
// parsers the project could otherwise use:
// - boost::property_tree::json_parser recurses once per nesting level without a limit and crashes on hostile input
//   (measured: 1 MB of '[' is a segmentation fault with Debian 12's Boost 1.74), and it turns every value into a
//   string, so "525" could not be told from 525;
// - nlohmann-json would be a further dependency, while yaml-cpp is one already (for YAML) and keeps what the
//   readers need: the type of each scalar (quoted or plain), the line of each node, and a nesting-depth guard.
// XML (ViSP, OpenCV FileStorage) goes through boost::property_tree, behind a nesting-depth check (rejectDeepXml).

#include "camera_intrinsics_reading.h"

#include "../common/text_parsing.h"

namespace pcl {
namespace cad_tracking {

CameraIntrinsics
loadCameraIntrinsics(const std::string& path, int width, int height)
{
  using namespace detail::intrinsics_io;
  requireNonNegativeSize("loadCameraIntrinsics", width, height);
  const std::string extension = detail::lowerCaseExtension(path);
  const std::string content = readWholeFile(path);
  if (extension == ".yaml" || extension == ".yml") {
    if (looksLikeOpenCvYaml(content))
      return fromOpenCvFile(path, content, width, height);
    const CameraIntrinsics intrinsics = fromRosYaml(path, content);
    checkRequestedSize(path, width, height, intrinsics);
    return intrinsics;
  }
  if (extension == ".xml") {
    const ptree tree = parseXml(path, content);
    if (tree.get_child_optional("opencv_storage"))
      return fromOpenCvXml(path, tree, width, height);
    return fromVispXml(path, tree, width, height, VispCameraModel::without_distortion);
  }
  if (extension == ".json") {
    const YAML::Node root = parseYamlDocument(path, content, "JSON");
    if (readYamlSafely(path, [&] { return open3dIntrinsicObject(YamlReader(path), root).IsMap(); }))
      return fromOpen3dJson(path, root, width, height);
    if (content.find("opencv-matrix") != std::string::npos)
      return fromOpenCvYamlDocument(path, root, width, height);
    return fromRealSenseJson(path, root, width, height, "Depth");
  }
  if (extension == ".txt" || content.find(realsense_text_header) != std::string::npos)
    return fromRealSenseText(path, content, width, height, "Depth");
  throw InputError(path, 0,
                   "unknown calibration file extension '" + excerpt(extension) +
                       "'; accepted: .yaml / .yml (ROS camera_info or OpenCV FileStorage), .xml (OpenCV FileStorage "
                       "or ViSP), .json (Open3D PinholeCameraIntrinsic, RealSense intrinsics or OpenCV "
                       "FileStorage), .txt (rs-enumerate-devices -c output)");
}

} // namespace cad_tracking
} // namespace pcl
