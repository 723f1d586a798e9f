// OpenCV FileStorage XML (parsed by boost::property_tree).

#include "camera_intrinsics_opencv.h"

#include "../common/text_parsing.h"

#include <cmath>
#include <sstream>

namespace pcl {
namespace cad_tracking {
namespace detail {
namespace intrinsics_io {

namespace {

class OpenCvXmlReader
{
public:
  OpenCvXmlReader(std::string path, const ptree& storage)
      : path_(std::move(path))
      , storage_(storage)
  {}

  OpenCvCalibration read() const
  {
    const OpenCvKeys& keys = chooseOpenCvKeys(path_, [this](const char* key) { return storage_.count(key) != 0; });
    OpenCvCalibration calibration;
    calibration.camera_matrix = matrix(keys.camera_matrix);
    if (storage_.count(keys.distortion) == 0)
      throw InputError(path_, 0,
                       "missing element <" + std::string(keys.distortion) + "> (the distortion belonging to <" +
                           keys.camera_matrix + ">)");
    calibration.distortion = matrix(keys.distortion);
    readSize(calibration);
    if (storage_.count("fisheye_model") != 0)
      calibration.fisheye = integer(element("fisheye_model"), "<fisheye_model>") != 0;
    return calibration;
  }

private:
  const ptree& element(const std::string& name) const
  {
    if (storage_.count(name) > 1)
      throw InputError(path_, 0, "duplicate element <" + name + ">");
    return storage_.get_child(name);
  }

  int integer(const ptree& node, const std::string& what) const
  {
    const std::string text = detail::trimmed(node.data());
    int value = 0;
    if (!node.empty() || !detail::parseInt(text, value))
      throw InputError(path_, 0, what + " must be an integer, got '" + excerpt(text) + "'");
    return value;
  }

  std::vector<double> numbers(const ptree& node, const std::string& what) const
  {
    if (!node.empty())
      throw InputError(path_, 0, what + " must hold numbers separated by white space, not elements");
    std::istringstream stream(node.data());
    std::vector<double> values;
    std::string token;
    while (stream >> token) {
      double value = 0.0;
      if (!detail::parseFiniteDouble(token, value))
        throw InputError(path_, 0,
                         what + " value " + std::to_string(values.size() + 1) + " must be a finite number, got '" +
                             excerpt(token) + "'");
      values.push_back(value);
    }
    return values;
  }

  const ptree& child(const ptree& parent, const std::string& name, const std::string& where) const
  {
    const std::size_t count = parent.count(name);
    if (count == 0)
      throw InputError(path_, 0, "missing element <" + name + "> in " + where);
    if (count > 1)
      throw InputError(path_, 0, "duplicate element <" + name + "> in " + where);
    return parent.get_child(name);
  }

  OpenCvMatrix matrix(const std::string& key) const
  {
    const ptree& node = element(key);
    const std::string where = "<" + key + ">";
    const auto type = node.get_optional<std::string>("<xmlattr>.type_id");
    if (type && *type != "opencv-matrix")
      throw InputError(path_, 0, where + " has type_id \"" + excerpt(*type) + "\", expected \"opencv-matrix\"");
    OpenCvMatrix matrix;
    matrix.key = key;
    matrix.rows = integer(child(node, "rows", where), where + "<rows>");
    matrix.cols = integer(child(node, "cols", where), where + "<cols>");
    if (matrix.rows < 0 || matrix.cols < 0)
      throw InputError(path_, 0, where + " has a negative size " + sizeText(matrix.rows, matrix.cols));
    matrix.values = numbers(child(node, "data", where), where + "<data>");
    const std::size_t expected = static_cast<std::size_t>(matrix.rows) * static_cast<std::size_t>(matrix.cols);
    if (matrix.values.size() != expected)
      throw InputError(path_, 0,
                       where + "<data> has " + std::to_string(matrix.values.size()) + " values, expected " +
                           std::to_string(expected) + " (" + sizeText(matrix.rows, matrix.cols) + ")");
    return matrix;
  }

  void readSize(OpenCvCalibration& calibration) const
  {
    for (const auto& [width_key, height_key] : opencv_size_keys) {
      const bool has_width = storage_.count(width_key) != 0;
      const bool has_height = storage_.count(height_key) != 0;
      if (!has_width && !has_height)
        continue;
      if (!has_width || !has_height)
        throw InputError(path_, 0,
                         "<" + std::string(has_width ? width_key : height_key) + "> without <" +
                             (has_width ? height_key : width_key) + ">");
      calibration.width = integer(element(width_key), "<" + std::string(width_key) + ">");
      calibration.height = integer(element(height_key), "<" + std::string(height_key) + ">");
      return;
    }
    if (storage_.count("image_size") != 0) {
      // cv::Size is written as "width height".
      const std::vector<double> values = numbers(element("image_size"), "<image_size>");
      if (values.size() != 2 || values[0] != std::floor(values[0]) || values[1] != std::floor(values[1]) ||
          std::abs(values[0]) > 1e9 || std::abs(values[1]) > 1e9)
        throw InputError(path_, 0, "<image_size> must be \"width height\" in whole pixels");
      calibration.width = static_cast<int>(values[0]);
      calibration.height = static_cast<int>(values[1]);
    }
  }

  std::string path_;
  const ptree& storage_;
};

} // namespace

CameraIntrinsics
fromOpenCvXml(const std::string& path, const ptree& tree, int width, int height)
{
  const auto storage = tree.get_child_optional("opencv_storage");
  if (!storage)
    throw InputError(path, 0, "not an OpenCV FileStorage XML file (no <opencv_storage> root element)");
  return intrinsicsFromOpenCv(path, OpenCvXmlReader(path, *storage).read(), width, height);
}

} // namespace intrinsics_io
} // namespace detail

} // namespace cad_tracking
} // namespace pcl
