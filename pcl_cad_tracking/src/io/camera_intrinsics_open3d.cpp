// Open3D PinholeCameraIntrinsic JSON.

#include "camera_intrinsics_reading.h"

namespace pcl {
namespace cad_tracking {
namespace detail {
namespace intrinsics_io {

YAML::Node
open3dIntrinsicObject(const YamlReader& yaml, const YAML::Node& root)
{
  if (!root.IsMap())
    return YAML::Node();
  if (yaml.find(root, "intrinsic_matrix"))
    return root;
  if (const std::optional<YamlEntry> nested = yaml.find(root, "intrinsic"))
    if (nested->value.IsMap() && yaml.find(nested->value, "intrinsic_matrix"))
      return nested->value;
  return YAML::Node();
}

CameraIntrinsics
fromOpen3dJson(const std::string& path, const YAML::Node& root, int width, int height)
{
  const YamlReader yaml(path);
  const CameraIntrinsics intrinsics = readYamlSafely(path, [&] {
    const YAML::Node object = open3dIntrinsicObject(yaml, root);
    if (!object.IsMap())
      throw InputError(path, yamlLine(root),
                       "no 'intrinsic_matrix': expected {\"width\", \"height\", \"intrinsic_matrix\": [9 values]} as "
                       "Open3D writes a PinholeCameraIntrinsic");
    yaml.rejectDuplicateKeys(object);
    const int line = yamlLine(object);
    CameraIntrinsics result;
    result.width = yaml.integer(yaml.require(object, "width", "", line), "width");
    result.height = yaml.integer(yaml.require(object, "height", "", line), "height");
    const YamlEntry matrix_entry = yaml.require(object, "intrinsic_matrix", "", line);
    const std::vector<double> m = yaml.numbers(matrix_entry, "intrinsic_matrix");
    if (m.size() != 9)
      yaml.fail(matrix_entry.key,
                "'intrinsic_matrix' has " + std::to_string(m.size()) + " values, expected 9 (3 x 3, column-major)");
    // Column-major: [K00, K10, K20, K01, K11, K21, K02, K12, K22] = [fx, 0, 0, 0, fy, 0, cx, cy, 1].
    const bool column_major = m[1] == 0.0 && m[2] == 0.0 && m[3] == 0.0 && m[5] == 0.0 && m[8] == 1.0;
    if (!column_major)
      yaml.fail(matrix_entry.key,
                isPinholeRowMajor(m)
                    ? "'intrinsic_matrix' is written row-major ([fx, 0, cx, 0, fy, cy, 0, 0, 1]); Open3D stores it "
                      "column-major: [fx, 0, 0, 0, fy, 0, cx, cy, 1]"
                    : "'intrinsic_matrix' must be K = [fx 0 cx; 0 fy cy; 0 0 1] stored column-major: [fx, 0, 0, 0, "
                      "fy, 0, cx, cy, 1] (no skew)");
    result.fx = m[0];
    result.fy = m[4];
    result.cx = m[6];
    result.cy = m[7];
    return result;
  });
  checkRequestedSize(path, width, height, intrinsics);
  validateOrThrow(path, intrinsics);
  return intrinsics;
}

} // namespace intrinsics_io
} // namespace detail

CameraIntrinsics
loadOpen3dIntrinsicJson(const std::string& path, int width, int height)
{
  using namespace detail::intrinsics_io;
  requireNonNegativeSize("loadOpen3dIntrinsicJson", width, height);
  return fromOpen3dJson(path, parseYamlDocument(path, readWholeFile(path), "JSON"), width, height);
}

} // namespace cad_tracking
} // namespace pcl
