#pragma once

// Private to the camera intrinsics readers (src/io/camera_intrinsics_*.cpp, one file per format): what the readers
// share (reading the file, checking image sizes, OpenCV's distortion order, typed access to yaml-cpp and
// boost::property_tree documents) and each format's entry point, through which loadCameraIntrinsics() chooses.

#include "../common/text_parsing.h"

#include <pcl/cad_tracking/camera/camera_intrinsics.h>
#include <pcl/cad_tracking/io/camera_intrinsics_io.h>
#include <pcl/cad_tracking/common/input_error.h>

#include <boost/property_tree/ptree.hpp>
#include <yaml-cpp/yaml.h>

#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace pcl {
namespace cad_tracking {
namespace detail {
namespace intrinsics_io {

using boost::property_tree::ptree;

// ---------------------------------------------------------------------------------------------------------------
// Files, sizes and validation shared by every reader.

/** Shortest decimal text that reads back as exactly `value`. */
std::string formatDouble(double value);

/** A value from a file, shortened for an error message (hostile files can hold a megabyte on one line). */
std::string excerpt(const std::string& text);

/** "640 x 480", for messages. */
std::string sizeText(int width, int height);

/** The whole file, after the checks every reader shares: a regular file, not empty, at most
 * max_calibration_file_bytes. */
std::string readWholeFile(const std::string& path);

/** The first character that is not white space (or a UTF-8 byte order mark); 0 when there is none. */
char firstContentCharacter(const std::string& content);

/** CameraIntrinsics::validate(), its complaint an InputError naming the file. */
void validateOrThrow(const std::string& path, const CameraIntrinsics& intrinsics);

/** A negative size asked for is the caller's error, not the file's: std::invalid_argument naming `function`. */
void requireNonNegativeSize(const char* function, int width, int height);

/** Checks the size a file states against the one asked for (0 = any). */
void checkRequestedSize(const std::string& path, int width, int height, const CameraIntrinsics& intrinsics);

/** For formats whose files may lack a size: takes the one asked for, or checks it against the file's. */
void applySize(const std::string& path, int width, int height, CameraIntrinsics& intrinsics);

/** K = [fx 0 cx; 0 fy cy; 0 0 1], row-major. Our model has no skew and K's last row is fixed; anything else would be
 * silently misread. */
bool isPinholeRowMajor(const std::vector<double>& k);

/** Distortion coefficients in OpenCV's order k1, k2, p1, p2[, k3[, k4, k5, k6[, s1..s4[, tau_x, tau_y]]]] (ROS uses
 * the same order). Only the Brown-Conrady terms are representable; the longer layouts are accepted when every
 * further coefficient is zero, since the model then is Brown-Conrady exactly. */
BrownConradyDistortion brownConradyFromOpenCvOrder(const std::string& path, int line, const std::string& what,
                                                   const std::vector<double>& d);

// ---------------------------------------------------------------------------------------------------------------
// YAML and JSON through yaml-cpp.

/** The 1-based line of a mark or node, 0 when yaml-cpp knows none (as InputError takes it). */
int yamlLine(const YAML::Mark& mark);
int yamlLine(const YAML::Node& node);

/** A quoted scalar ('525', "525") is a string however it reads; yaml-cpp tags it "!", plain scalars "?". */
bool isQuoted(const YAML::Node& node);

/** What a node is, in words, for messages. */
std::string describe(const YAML::Node& node);

/** Parses `content` as one YAML document (JSON included); a null node when it holds none.
 *
 * Not YAML::LoadAll: Debian 12's yaml-cpp 0.7 parser can stop in the middle of a malformed flow collection and then
 * report a new document at the same place on every further call, and LoadAll loops on that for ever, a node per turn
 * (a 260-byte JSON file found by fuzzing: > 35 s and > 2.3 GB; the loop is yaml-cpp's, fixed upstream after 0.7).
 * So the documents are counted first, at most two parser calls, and only the first is built. */
YAML::Node parseYamlDocument(const std::string& path, const std::string& content, const std::string& format);

struct YamlEntry
{
  YAML::Node key;
  YAML::Node value;
};

/** Typed access to a parsed YAML / JSON document, every failure an InputError naming the file, key and line. */
class YamlReader
{
public:
  explicit YamlReader(std::string path)
      : path_(std::move(path))
  {}

  const std::string& path() const
  {
    return path_;
  }

  [[noreturn]] void fail(const YAML::Node& at, const std::string& problem) const
  {
    throw InputError(path_, yamlLine(at), problem);
  }

  /** The entry `key` of `mapping` (which must be a mapping), if there is one. */
  std::optional<YamlEntry> find(const YAML::Node& mapping, const std::string& key) const
  {
    for (auto it = mapping.begin(); it != mapping.end(); ++it)
      if (it->first.IsScalar() && it->first.Scalar() == key)
        return YamlEntry{it->first, it->second};
    return std::nullopt;
  }

  YamlEntry require(const YAML::Node& mapping, const std::string& key, const std::string& where, int line) const
  {
    if (std::optional<YamlEntry> entry = find(mapping, key))
      return *entry;
    throw InputError(path_, line, "missing key '" + key + "'" + where);
  }

  /** yaml-cpp keeps duplicate keys; YAML forbids them, and which one a reader takes would be arbitrary. */
  void rejectDuplicateKeys(const YAML::Node& mapping) const
  {
    std::set<std::string> seen;
    for (auto it = mapping.begin(); it != mapping.end(); ++it)
      if (it->first.IsScalar() && !seen.insert(it->first.Scalar()).second)
        fail(it->first, "duplicate key '" + excerpt(it->first.Scalar()) + "'");
  }

  /** The line of a value, or of its key when the value has no position (null). */
  int line(const YamlEntry& entry) const
  {
    const int value_line = yamlLine(entry.value);
    return value_line > 0 ? value_line : yamlLine(entry.key);
  }

  std::string text(const YamlEntry& entry, const std::string& name) const
  {
    if (!entry.value.IsScalar())
      throw InputError(path_, line(entry), "'" + name + "' must be a single value, got " + describe(entry.value));
    return entry.value.Scalar();
  }

  int integer(const YamlEntry& entry, const std::string& name) const
  {
    int value = 0;
    if (!entry.value.IsScalar() || isQuoted(entry.value) || !detail::parseInt(entry.value.Scalar(), value))
      throw InputError(path_, line(entry), "'" + name + "' must be an integer, got " + describe(entry.value));
    return value;
  }

  double number(const YAML::Node& node, const std::string& what, int fallback_line) const
  {
    double value = 0.0;
    if (!node.IsScalar() || isQuoted(node) || !detail::parseFiniteDouble(node.Scalar(), value)) {
      const int node_line = yamlLine(node);
      throw InputError(path_, node_line > 0 ? node_line : fallback_line,
                       what + " must be a finite number, got " + describe(node));
    }
    return value;
  }

  double number(const YamlEntry& entry, const std::string& name) const
  {
    return number(entry.value, "'" + name + "'", yamlLine(entry.key));
  }

  std::vector<double> numbers(const YamlEntry& entry, const std::string& name) const
  {
    if (!entry.value.IsSequence())
      throw InputError(path_, line(entry),
                       "'" + name + "' must be a sequence of numbers, got " + describe(entry.value));
    std::vector<double> values;
    values.reserve(entry.value.size());
    for (const auto& item : entry.value)
      values.push_back(number(item, "'" + name + "' value " + std::to_string(values.size() + 1), line(entry)));
    return values;
  }

private:
  std::string path_;
};

/** Runs `read`, turning yaml-cpp's own exceptions (which well-formed documents should never raise) into InputErrors. */
template <typename Read>
auto
readYamlSafely(const std::string& path, Read read) -> decltype(read())
{
  try {
    return read();
  } catch (const YAML::Exception& error) {
    throw InputError(path, yamlLine(error.mark), "unexpected structure: " + error.msg);
  }
}

// ---------------------------------------------------------------------------------------------------------------
// XML through boost::property_tree.

/** boost::property_tree's XML parser (rapidxml) recurses once per element level without a limit: measured on Debian
 * 12, 50,000 nested elements (350 kB) crash it. Calibration files nest a few levels, so anything deeper than
 * max_calibration_xml_depth is refused before parsing. The scan follows tags, comments, CDATA sections and quoted
 * attribute values well enough to count element depth; the parser itself judges the XML. */
void rejectDeepXml(const std::string& path, const std::string& content);

/** The XML document, after rejectDeepXml(); syntax errors are InputErrors with their line. */
ptree parseXml(const std::string& path, const std::string& content);

// ---------------------------------------------------------------------------------------------------------------
// Each format's reader, from the content of a file readWholeFile() returned (or its parsed document). Each returns
// validated intrinsics or throws InputError; `width` and `height` are the size asked for (0 = any).

/** ROS camera_info YAML (camera_intrinsics_ros.cpp). */
CameraIntrinsics fromRosYaml(const std::string& path, const std::string& content);

/** Whether a .yaml / .yml file is OpenCV FileStorage rather than ROS: FileStorage's "%YAML:" first line or an
 * "!!opencv-matrix" anywhere (camera_intrinsics_opencv.cpp). */
bool looksLikeOpenCvYaml(const std::string& content);

/** OpenCV FileStorage, XML when the content starts with '<', else YAML (camera_intrinsics_opencv.cpp). */
CameraIntrinsics fromOpenCvFile(const std::string& path, const std::string& content, int width, int height);

/** OpenCV FileStorage YAML or JSON, parsed (camera_intrinsics_opencv_yaml.cpp). */
CameraIntrinsics fromOpenCvYamlDocument(const std::string& path, const YAML::Node& root, int width, int height);

/** OpenCV FileStorage XML, parsed (camera_intrinsics_opencv_xml.cpp). */
CameraIntrinsics fromOpenCvXml(const std::string& path, const ptree& tree, int width, int height);

/** The header of a block of intrinsics in the text rs-enumerate-devices -c prints. */
constexpr std::string_view realsense_text_header = "Intrinsic of \"";

/** RealSense intrinsics as rs-enumerate-devices -c prints them (camera_intrinsics_realsense_text.cpp). */
CameraIntrinsics fromRealSenseText(const std::string& path, const std::string& content, int width, int height,
                                   const std::string& stream_name);

/** RealSense intrinsics as JSON, parsed (camera_intrinsics_realsense_json.cpp). */
CameraIntrinsics fromRealSenseJson(const std::string& path, const YAML::Node& root, int width, int height,
                                   const std::string& stream_name);

/** The object holding `intrinsic_matrix`: the top level (PinholeCameraIntrinsic) or `intrinsic`
 * (PinholeCameraParameters); a null node when neither has one (camera_intrinsics_open3d.cpp). */
YAML::Node open3dIntrinsicObject(const YamlReader& yaml, const YAML::Node& root);

/** Open3D's PinholeCameraIntrinsic (or PinholeCameraParameters) JSON, parsed (camera_intrinsics_open3d.cpp). */
CameraIntrinsics fromOpen3dJson(const std::string& path, const YAML::Node& root, int width, int height);

/** ViSP's vpXmlParserCamera or model-based-tracker XML, parsed (camera_intrinsics_visp.cpp). */
CameraIntrinsics fromVispXml(const std::string& path, const ptree& tree, int width, int height,
                             VispCameraModel preferred);

} // namespace intrinsics_io
} // namespace detail
} // namespace cad_tracking
} // namespace pcl
