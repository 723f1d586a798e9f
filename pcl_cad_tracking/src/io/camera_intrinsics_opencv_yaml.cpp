// OpenCV FileStorage YAML and JSON (both parsed by yaml-cpp).

#include "camera_intrinsics_opencv.h"

#include <cmath>
#include <optional>

namespace pcl {
namespace cad_tracking {
namespace detail {
namespace intrinsics_io {

namespace {

class OpenCvYamlReader
{
public:
  OpenCvYamlReader(const YamlReader& yaml, const YAML::Node& root)
      : yaml_(yaml)
      , root_(root)
  {}

  OpenCvCalibration read() const
  {
    if (!root_.IsMap())
      throw InputError(yaml_.path(), yamlLine(root_),
                       "an OpenCV FileStorage file must hold a mapping of keys, got " + describe(root_));
    yaml_.rejectDuplicateKeys(root_);
    const OpenCvKeys& keys =
        chooseOpenCvKeys(yaml_.path(), [this](const char* key) { return yaml_.find(root_, key).has_value(); });
    OpenCvCalibration calibration;
    calibration.camera_matrix = matrix(*yaml_.find(root_, keys.camera_matrix));
    const std::optional<YamlEntry> distortion = yaml_.find(root_, keys.distortion);
    if (!distortion)
      throw InputError(yaml_.path(), 0,
                       "missing key '" + std::string(keys.distortion) + "' (the distortion belonging to '" +
                           keys.camera_matrix + "')");
    calibration.distortion = matrix(*distortion);
    readSize(calibration);
    if (const std::optional<YamlEntry> fisheye = yaml_.find(root_, "fisheye_model")) {
      calibration.fisheye = yaml_.integer(*fisheye, "fisheye_model") != 0;
      calibration.fisheye_line = yamlLine(fisheye->key);
    }
    return calibration;
  }

private:
  OpenCvMatrix matrix(const YamlEntry& entry) const
  {
    const std::string key = entry.key.Scalar();
    if (!entry.value.IsMap())
      yaml_.fail(entry.key,
                 "'" + key + "' must be an opencv-matrix mapping {rows, cols, dt, data}, got " + describe(entry.value));
    yaml_.rejectDuplicateKeys(entry.value);
    const std::string where = " in '" + key + "'";
    OpenCvMatrix matrix;
    matrix.key = key;
    matrix.line = yamlLine(entry.key);
    matrix.rows = yaml_.integer(yaml_.require(entry.value, "rows", where, matrix.line), key + ".rows");
    matrix.cols = yaml_.integer(yaml_.require(entry.value, "cols", where, matrix.line), key + ".cols");
    if (matrix.rows < 0 || matrix.cols < 0)
      yaml_.fail(entry.key, "'" + key + "' has a negative size " + sizeText(matrix.rows, matrix.cols));
    if (const std::optional<YamlEntry> dt = yaml_.find(entry.value, "dt"))
      yaml_.text(*dt, key + ".dt");
    const YamlEntry data = yaml_.require(entry.value, "data", where, matrix.line);
    matrix.values = yaml_.numbers(data, key + ".data");
    const std::size_t expected = static_cast<std::size_t>(matrix.rows) * static_cast<std::size_t>(matrix.cols);
    if (matrix.values.size() != expected)
      yaml_.fail(data.key, "'" + key + ".data' has " + std::to_string(matrix.values.size()) + " values, expected " +
                               std::to_string(expected) + " (" + sizeText(matrix.rows, matrix.cols) + ")");
    return matrix;
  }

  void readSize(OpenCvCalibration& calibration) const
  {
    for (const auto& [width_key, height_key] : opencv_size_keys) {
      const std::optional<YamlEntry> width = yaml_.find(root_, width_key);
      const std::optional<YamlEntry> height = yaml_.find(root_, height_key);
      if (!width && !height)
        continue;
      if (!width || !height)
        throw InputError(yaml_.path(), 0,
                         "'" + std::string(width ? width_key : height_key) + "' without '" +
                             (width ? height_key : width_key) + "'");
      calibration.width = yaml_.integer(*width, width_key);
      calibration.height = yaml_.integer(*height, height_key);
      return;
    }
    if (const std::optional<YamlEntry> size = yaml_.find(root_, "image_size")) {
      // cv::Size is written as the sequence [width, height].
      const std::vector<double> values = yaml_.numbers(*size, "image_size");
      if (values.size() != 2 || values[0] != std::floor(values[0]) || values[1] != std::floor(values[1]) ||
          std::abs(values[0]) > 1e9 || std::abs(values[1]) > 1e9)
        yaml_.fail(size->key, "'image_size' must be [width, height] in whole pixels");
      calibration.width = static_cast<int>(values[0]);
      calibration.height = static_cast<int>(values[1]);
    }
  }

  const YamlReader& yaml_;
  const YAML::Node& root_;
};

} // namespace

CameraIntrinsics
fromOpenCvYamlDocument(const std::string& path, const YAML::Node& root, int width, int height)
{
  const YamlReader yaml(path);
  const OpenCvCalibration calibration = readYamlSafely(path, [&] { return OpenCvYamlReader(yaml, root).read(); });
  return intrinsicsFromOpenCv(path, calibration, width, height);
}

} // namespace intrinsics_io
} // namespace detail

} // namespace cad_tracking
} // namespace pcl
