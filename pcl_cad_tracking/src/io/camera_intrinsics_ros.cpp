// ROS camera_info YAML: the reader and the writer.

#include "camera_intrinsics_reading.h"

#include <algorithm>
#include <cctype>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace pcl {
namespace cad_tracking {
namespace detail {
namespace intrinsics_io {

namespace {

class RosCalibrationReader
{
public:
  RosCalibrationReader(const YamlReader& yaml, const YAML::Node& document)
      : yaml_(yaml)
      , document_(document)
  {}

  struct Matrix
  {
    YamlEntry data;
    std::vector<double> values;
  };

  /** Reads a `{rows, cols, data}` matrix of the expected size, row-major. */
  std::optional<Matrix> matrix(const std::string& key, int expected_rows, int expected_cols, bool required) const
  {
    const std::optional<YamlEntry> entry = yaml_.find(document_, key);
    if (!entry) {
      if (required)
        throw InputError(yaml_.path(), 0, "missing key '" + key + "'");
      return std::nullopt;
    }
    if (!entry->value.IsMap())
      yaml_.fail(entry->key, "'" + key + "' must be a mapping with rows, cols and data, got " + describe(entry->value));
    yaml_.rejectDuplicateKeys(entry->value);
    const std::string where = " in '" + key + "'";
    const int key_line = yamlLine(entry->key);
    const YamlEntry rows_entry = yaml_.require(entry->value, "rows", where, key_line);
    const YamlEntry cols_entry = yaml_.require(entry->value, "cols", where, key_line);
    const YamlEntry data_entry = yaml_.require(entry->value, "data", where, key_line);
    const int rows = yaml_.integer(rows_entry, key + ".rows");
    const int cols = yaml_.integer(cols_entry, key + ".cols");
    if (rows != expected_rows || cols != expected_cols)
      yaml_.fail(rows_entry.key, "'" + key + "' must be " + sizeText(expected_rows, expected_cols) + ", got rows " +
                                     std::to_string(rows) + ", cols " + std::to_string(cols));
    if (!data_entry.value.IsSequence())
      yaml_.fail(data_entry.key, "'" + key + ".data' must be a sequence of numbers, got " + describe(data_entry.value));
    const std::size_t expected_count = static_cast<std::size_t>(rows) * static_cast<std::size_t>(cols);
    if (data_entry.value.size() != expected_count)
      yaml_.fail(data_entry.key, "'" + key + ".data' has " + std::to_string(data_entry.value.size()) +
                                     " values, expected " + std::to_string(expected_count) + " (" +
                                     sizeText(rows, cols) + ")");
    return Matrix{data_entry, yaml_.numbers(data_entry, key + ".data")};
  }

  CameraIntrinsics read() const
  {
    if (!document_.IsMap())
      throw InputError(yaml_.path(), yamlLine(document_),
                       document_.IsNull() ? "the file holds no YAML mapping (only blank lines or comments)"
                                          : "the file must hold a YAML mapping of keys, got " + describe(document_));
    yaml_.rejectDuplicateKeys(document_);
    CameraIntrinsics intrinsics;
    intrinsics.width = yaml_.integer(yaml_.require(document_, "image_width", "", 0), "image_width");
    intrinsics.height = yaml_.integer(yaml_.require(document_, "image_height", "", 0), "image_height");
    if (const std::optional<YamlEntry> name = yaml_.find(document_, "camera_name"))
      if (name->value.IsMap() || name->value.IsSequence())
        yaml_.fail(name->key, "'camera_name' must be a single value, got " + describe(name->value));

    const Matrix k = *matrix("camera_matrix", 3, 3, true);
    if (!isPinholeRowMajor(k.values))
      yaml_.fail(k.data.key, "'camera_matrix' must have the form [fx, 0, cx, 0, fy, cy, 0, 0, 1] (no skew)");
    intrinsics.fx = k.values[0];
    intrinsics.cx = k.values[2];
    intrinsics.fy = k.values[4];
    intrinsics.cy = k.values[5];
    intrinsics.distortion = distortion();

    matrix("rectification_matrix", 3, 3, false);
    matrix("projection_matrix", 3, 4, false);

    if (const std::optional<YamlEntry> scale = yaml_.find(document_, "depth_scale_m_per_unit"))
      intrinsics.depth_scale_m_per_unit = yaml_.number(*scale, "depth_scale_m_per_unit");
    return intrinsics;
  }

private:
  BrownConradyDistortion distortion() const
  {
    // camera_calibration_parsers assumes plumb_bob when the key is absent ("for backwards compatibility").
    std::string model = "plumb_bob";
    const std::optional<YamlEntry> model_entry = yaml_.find(document_, "distortion_model");
    if (model_entry)
      model = yaml_.text(*model_entry, "distortion_model");
    if (model == "plumb_bob") {
      const Matrix d = *matrix("distortion_coefficients", 1, 5, true);
      return brownConradyFromOpenCvOrder(yaml_.path(), yamlLine(d.data.key), "'distortion_coefficients'", d.values);
    }
    if (model == "rational_polynomial") {
      const Matrix d = *matrix("distortion_coefficients", 1, 8, true);
      return brownConradyFromOpenCvOrder(yaml_.path(), yamlLine(d.data.key),
                                         "'distortion_coefficients' of distortion model 'rational_polynomial'",
                                         d.values);
    }
    yaml_.fail(model_entry->key, "unsupported distortion model '" + excerpt(model) +
                                     "'; only plumb_bob (k1, k2, p1, p2, k3) is supported, and rational_polynomial "
                                     "when its k4, k5, k6 are zero");
  }

  const YamlReader& yaml_;
  const YAML::Node& document_;
};

std::string
quoteIfNeeded(const std::string& text)
{
  const bool plain = !text.empty() && std::all_of(text.begin(), text.end(), [](unsigned char c) {
    return std::isalnum(c) != 0 || c == '_' || c == '-' || c == '.' || c == '/';
  });
  if (plain)
    return text;
  std::string quoted = "\"";
  for (const char c : text) {
    if (c == '"' || c == '\\')
      quoted += '\\';
    quoted += c;
  }
  return quoted + "\"";
}

std::string
formatSequence(const std::vector<double>& values)
{
  std::string text = "[";
  for (std::size_t i = 0; i < values.size(); ++i)
    text += (i == 0 ? "" : ", ") + formatDouble(values[i]);
  return text + "]";
}

} // namespace

CameraIntrinsics
fromRosYaml(const std::string& path, const std::string& content)
{
  const YAML::Node document = parseYamlDocument(path, content, "YAML");
  const YamlReader yaml(path);
  const CameraIntrinsics intrinsics = readYamlSafely(path, [&] { return RosCalibrationReader(yaml, document).read(); });
  validateOrThrow(path, intrinsics);
  return intrinsics;
}

} // namespace intrinsics_io
} // namespace detail

CameraIntrinsics
loadRosCameraInfoYaml(const std::string& path)
{
  using namespace detail::intrinsics_io;
  return fromRosYaml(path, readWholeFile(path));
}

void
saveRosCameraInfoYaml(const std::string& path, const CameraIntrinsics& intrinsics, const std::string& camera_name)
{
  using namespace detail::intrinsics_io;
  intrinsics.validate("saveRosCameraInfoYaml: " + path);
  if (camera_name.find_first_of("\r\n") != std::string::npos)
    throw std::invalid_argument("saveRosCameraInfoYaml: camera_name must be a single line");
  const BrownConradyDistortion& d = intrinsics.distortion;
  std::ostringstream out;
  out << "image_width: " << intrinsics.width << "\n"
      << "image_height: " << intrinsics.height << "\n"
      << "camera_name: " << quoteIfNeeded(camera_name) << "\n"
      << "camera_matrix:\n  rows: 3\n  cols: 3\n  data: "
      << formatSequence({intrinsics.fx, 0.0, intrinsics.cx, 0.0, intrinsics.fy, intrinsics.cy, 0.0, 0.0, 1.0}) << "\n"
      << "distortion_model: plumb_bob\n"
      << "distortion_coefficients:\n  rows: 1\n  cols: 5\n  data: " << formatSequence({d.k1, d.k2, d.p1, d.p2, d.k3})
      << "\n"
      << "rectification_matrix:\n  rows: 3\n  cols: 3\n  data: "
      << formatSequence({1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0}) << "\n"
      << "projection_matrix:\n  rows: 3\n  cols: 4\n  data: "
      << formatSequence(
             {intrinsics.fx, 0.0, intrinsics.cx, 0.0, 0.0, intrinsics.fy, intrinsics.cy, 0.0, 0.0, 0.0, 1.0, 0.0})
      << "\n"
      << "# Not part of ROS' format: metres per raw unit of this sensor's 16-bit depth images.\n"
      << "depth_scale_m_per_unit: " << formatDouble(intrinsics.depth_scale_m_per_unit) << "\n";
  std::ofstream file(path, std::ios::binary | std::ios::trunc);
  file << out.str();
  file.close();
  if (!file)
    throw std::runtime_error("saveRosCameraInfoYaml: cannot write " + path);
}

} // namespace cad_tracking
} // namespace pcl
