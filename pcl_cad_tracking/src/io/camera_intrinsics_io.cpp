#include <pcl/cad_tracking/io/camera_intrinsics_io.h>

#include "../common/text_parsing.h"
#include <pcl/cad_tracking/common/input_error.h>

#include <boost/property_tree/ptree.hpp>
#include <boost/property_tree/xml_parser.hpp>
#include <yaml-cpp/depthguard.h>
#include <yaml-cpp/eventhandler.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstddef>
#include <filesystem>
#include <fstream>
#include <optional>
#include <set>
#include <sstream>
#include <stdexcept>
#include <utility>
#include <vector>

// Parsers: YAML (ROS, OpenCV FileStorage) and JSON (Open3D, RealSense, OpenCV FileStorage) both go through yaml-cpp;
// JSON is a subset of YAML 1.2 by the YAML specification's design. For JSON, yaml-cpp was chosen over the two
// parsers the project could otherwise use:
// - boost::property_tree::json_parser recurses once per nesting level without a limit and crashes on hostile input
//   (measured: 1 MB of '[' is a segmentation fault with Debian 12's Boost 1.74), and it turns every value into a
//   string, so "525" could not be told from 525;
// - nlohmann-json would be a further dependency, while yaml-cpp is one already (for YAML) and keeps what the
//   readers need: the type of each scalar (quoted or plain), the line of each node, and a nesting-depth guard.
// XML (ViSP, OpenCV FileStorage) goes through boost::property_tree, behind a nesting-depth check (rejectDeepXml).

namespace pcl {
namespace cad_tracking {
namespace {

using boost::property_tree::ptree;

/** Shortest decimal text that reads back as exactly `value`. */
std::string
formatDouble(double value)
{
  std::array<char, 64> buffer{};
  const auto result = std::to_chars(buffer.data(), buffer.data() + buffer.size(), value);
  return std::string(buffer.data(), result.ptr);
}

/** A value from a file, shortened for an error message (hostile files can hold a megabyte on one line). */
std::string
excerpt(const std::string& text)
{
  constexpr std::size_t max_chars = 40;
  return text.size() <= max_chars ? text : text.substr(0, max_chars) + "...";
}

std::string
sizeText(int width, int height)
{
  return std::to_string(width) + " x " + std::to_string(height);
}

// ---------------------------------------------------------------------------------------------------------------
// Files, sizes and validation shared by every reader.

std::string
readWholeFile(const std::string& path)
{
  std::error_code error;
  const std::filesystem::file_status status = std::filesystem::status(path, error);
  if (error || !std::filesystem::exists(status))
    throw InputError(path, 0, "cannot open the file (missing or unreadable)");
  if (std::filesystem::is_directory(status))
    throw InputError(path, 0, "is a directory, not a calibration file");
  // Devices such as /dev/zero never end, and pipes cannot be re-read: only regular files are calibration files.
  if (!std::filesystem::is_regular_file(status))
    throw InputError(path, 0, "is not a regular file (a device, pipe or socket), so it is no calibration file");
  std::ifstream file(path, std::ios::binary);
  if (!file)
    throw InputError(path, 0, "cannot open the file (missing or unreadable)");
  std::string text(max_calibration_file_bytes + 1, '\0');
  file.read(text.data(), static_cast<std::streamsize>(text.size()));
  if (file.bad())
    throw InputError(path, 0, "read error");
  text.resize(static_cast<std::size_t>(file.gcount()));
  if (text.size() > max_calibration_file_bytes)
    throw InputError(path, 0, "the file is larger than 1 MiB; calibration files are a few kB (is it the right file?)");
  if (detail::trimmed(text).empty())
    throw InputError(path, 0, "the file is empty");
  return text;
}

/** The first character that is not white space (or a UTF-8 byte order mark); 0 when there is none. */
char
firstContentCharacter(const std::string& content)
{
  std::size_t i = content.compare(0, 3, "\xEF\xBB\xBF") == 0 ? 3 : 0;
  while (i < content.size() && std::isspace(static_cast<unsigned char>(content[i])) != 0)
    ++i;
  return i < content.size() ? content[i] : '\0';
}

void
validateOrThrow(const std::string& path, const CameraIntrinsics& intrinsics)
{
  try {
    intrinsics.validate("camera intrinsics");
  } catch (const std::invalid_argument& error) {
    throw InputError(path, 0, error.what());
  }
}

void
requireNonNegativeSize(const char* function, int width, int height)
{
  if (width < 0 || height < 0)
    throw std::invalid_argument(std::string(function) + ": image width and height must not be negative (got " +
                                sizeText(width, height) + ")");
}

/** Checks the size a file states against the one asked for (0 = any). */
void
checkRequestedSize(const std::string& path, int width, int height, const CameraIntrinsics& intrinsics)
{
  if ((width != 0 && width != intrinsics.width) || (height != 0 && height != intrinsics.height))
    throw InputError(path, 0,
                     "the file is for " + sizeText(intrinsics.width, intrinsics.height) + " images, but " +
                         sizeText(width, height) + " was asked for");
}

/** For formats whose files may lack a size: takes the one asked for, or checks it against the file's. */
void
applySize(const std::string& path, int width, int height, CameraIntrinsics& intrinsics)
{
  if (intrinsics.width == 0 && intrinsics.height == 0) {
    if (width <= 0 || height <= 0)
      throw InputError(path, 0,
                       "the file carries no image size; the image width and height must be given (got " +
                           sizeText(width, height) + ")");
    intrinsics.width = width;
    intrinsics.height = height;
    return;
  }
  checkRequestedSize(path, width, height, intrinsics);
}

/** K = [fx 0 cx; 0 fy cy; 0 0 1], row-major. Our model has no skew and K's last row is fixed; anything else would be
 * silently misread. */
bool
isPinholeRowMajor(const std::vector<double>& k)
{
  return k.size() == 9 && k[1] == 0.0 && k[3] == 0.0 && k[6] == 0.0 && k[7] == 0.0 && k[8] == 1.0;
}

/** Distortion coefficients in OpenCV's order k1, k2, p1, p2[, k3[, k4, k5, k6[, s1..s4[, tau_x, tau_y]]]] (ROS uses
 * the same order). Only the Brown-Conrady terms are representable; the longer layouts are accepted when every
 * further coefficient is zero, since the model then is Brown-Conrady exactly. */
BrownConradyDistortion
brownConradyFromOpenCvOrder(const std::string& path, int line, const std::string& what, const std::vector<double>& d)
{
  static const std::array<const char*, 14> names = {"k1", "k2", "p1", "p2", "k3", "k4",    "k5",
                                                    "k6", "s1", "s2", "s3", "s4", "tau_x", "tau_y"};
  const std::size_t count = d.size();
  if (count != 0 && count != 4 && count != 5 && count != 8 && count != 12 && count != 14)
    throw InputError(path, line,
                     what + " has " + std::to_string(count) +
                         " coefficients; OpenCV's layouts have 4, 5, 8, 12 or 14 (k1, k2, p1, p2[, k3[, k4, k5, "
                         "k6[, s1..s4[, tau_x, tau_y]]]])");
  for (std::size_t i = 5; i < count; ++i)
    if (d[i] != 0.0) {
      const char* model = i < 8    ? "OpenCV's rational model (k4, k5, k6)"
                          : i < 12 ? "OpenCV's thin prism model (s1, s2, s3, s4)"
                                   : "OpenCV's tilted sensor model (tau_x, tau_y)";
      throw InputError(path, line,
                       what + " has " + names[i] + " = " + formatDouble(d[i]) + ", a coefficient of " + model +
                           ", which is not supported; only Brown-Conrady (k1, k2, p1, p2, k3) is");
    }
  BrownConradyDistortion distortion;
  if (count >= 4) {
    distortion.k1 = d[0];
    distortion.k2 = d[1];
    distortion.p1 = d[2];
    distortion.p2 = d[3];
  }
  if (count >= 5)
    distortion.k3 = d[4];
  return distortion;
}

// ---------------------------------------------------------------------------------------------------------------
// YAML and JSON through yaml-cpp.

int
yamlLine(const YAML::Mark& mark)
{
  return mark.is_null() || mark.line < 0 ? 0 : mark.line + 1;
}

int
yamlLine(const YAML::Node& node)
{
  return node.IsDefined() ? yamlLine(node.Mark()) : 0;
}

/** A quoted scalar ('525', "525") is a string however it reads; yaml-cpp tags it "!", plain scalars "?". */
bool
isQuoted(const YAML::Node& node)
{
  return node.Tag() == "!";
}

/** What a node is, in words, for messages. */
std::string
describe(const YAML::Node& node)
{
  switch (node.Type()) {
  case YAML::NodeType::Null:
    return "nothing (null)";
  case YAML::NodeType::Scalar:
    return isQuoted(node) ? "the string \"" + excerpt(node.Scalar()) + "\"" : "'" + excerpt(node.Scalar()) + "'";
  case YAML::NodeType::Sequence:
    return "a sequence";
  case YAML::NodeType::Map:
    return "a mapping";
  case YAML::NodeType::Undefined:
    break;
  }
  return "nothing";
}

/** Records where each document starts; builds nothing (the documents are counted before any is loaded). */
class DocumentStarts : public YAML::EventHandler
{
public:
  std::vector<YAML::Mark> starts;

  void OnDocumentStart(const YAML::Mark& mark) override
  {
    starts.push_back(mark);
  }
  void OnDocumentEnd() override {}
  void OnNull(const YAML::Mark&, YAML::anchor_t) override {}
  void OnAlias(const YAML::Mark&, YAML::anchor_t) override {}
  void OnScalar(const YAML::Mark&, const std::string&, YAML::anchor_t, const std::string&) override {}
  void OnSequenceStart(const YAML::Mark&, const std::string&, YAML::anchor_t, YAML::EmitterStyle::value) override {}
  void OnSequenceEnd() override {}
  void OnMapStart(const YAML::Mark&, const std::string&, YAML::anchor_t, YAML::EmitterStyle::value) override {}
  void OnMapEnd() override {}
};

/** Parses `content` as one YAML document (JSON included); a null node when it holds none.
 *
 * Not YAML::LoadAll: Debian 12's yaml-cpp 0.7 parser can stop in the middle of a malformed flow collection and then
 * report a new document at the same place on every further call, and LoadAll loops on that for ever, a node per turn
 * (a 260-byte JSON file found by fuzzing: > 35 s and > 2.3 GB; the loop is yaml-cpp's, fixed upstream after 0.7).
 * So the documents are counted first, at most two parser calls, and only the first is built. */
YAML::Node
parseYamlDocument(const std::string& path, const std::string& content, const std::string& format)
{
  try {
    std::istringstream stream(content);
    YAML::Parser parser(stream);
    DocumentStarts documents;
    if (!parser.HandleNextDocument(documents))
      return YAML::Node();
    if (parser.HandleNextDocument(documents)) {
      const YAML::Mark& second = documents.starts.back();
      const bool marked = second.pos >= 0 && static_cast<std::size_t>(second.pos) < content.size() &&
                          content.compare(static_cast<std::size_t>(second.pos), 3, "---") == 0;
      if (marked)
        throw InputError(path, yamlLine(second),
                         "a second YAML document is not supported (a calibration file holds one)");
      // No "---": the parser lost its way in the first document and took what follows for another.
      throw InputError(path, yamlLine(second),
                       "malformed " + format + ": the document cannot be parsed past this line (an unclosed quote, "
                       "bracket or brace before it?)");
    }
    return YAML::Load(content);
  } catch (const YAML::DeepRecursion& error) {
    throw InputError(path, yamlLine(error.mark), "malformed " + format + ": nested too deeply");
  } catch (const YAML::Exception& error) {
    throw InputError(path, yamlLine(error.mark), "malformed " + format + ": " + error.msg);
  }
}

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
// ROS camera_info YAML.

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

CameraIntrinsics
fromRosYaml(const std::string& path, const std::string& content)
{
  const YAML::Node document = parseYamlDocument(path, content, "YAML");
  const YamlReader yaml(path);
  const CameraIntrinsics intrinsics = readYamlSafely(path, [&] { return RosCalibrationReader(yaml, document).read(); });
  validateOrThrow(path, intrinsics);
  return intrinsics;
}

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

// ---------------------------------------------------------------------------------------------------------------
// OpenCV FileStorage: the keys of the calibration samples, read from YAML / JSON or XML into one structure.

struct OpenCvKeys
{
  const char* camera_matrix;
  const char* distortion;
};

/** The names OpenCV's samples give K and its distortion, across versions (see loadOpenCvCameraFile()). */
constexpr std::array<OpenCvKeys, 4> opencv_key_pairs = {{{"camera_matrix", "distortion_coefficients"},
                                                         {"cameraMatrix", "distCoeffs"},
                                                         {"Camera_Matrix", "Distortion_Coefficients"},
                                                         {"M1", "D1"}}};

constexpr std::array<std::pair<const char*, const char*>, 2> opencv_size_keys = {
    {{"image_width", "image_height"}, {"image_Width", "image_Height"}}};

struct OpenCvMatrix
{
  std::string key;
  int rows = 0;
  int cols = 0;
  std::vector<double> values;
  int line = 0;
};

struct OpenCvCalibration
{
  OpenCvMatrix camera_matrix;
  OpenCvMatrix distortion;
  int width = 0; ///< 0 when the file has no size
  int height = 0;
  bool fisheye = false;
  int fisheye_line = 0;
};

template <typename Has>
const OpenCvKeys&
chooseOpenCvKeys(const std::string& path, Has has)
{
  const OpenCvKeys* chosen = nullptr;
  std::string found;
  int count = 0;
  for (const OpenCvKeys& keys : opencv_key_pairs)
    if (has(keys.camera_matrix)) {
      found += (found.empty() ? "'" : ", '") + std::string(keys.camera_matrix) + "'";
      ++count;
      if (chosen == nullptr)
        chosen = &keys;
    }
  if (chosen == nullptr)
    throw InputError(path, 0,
                     "no camera matrix: expected one of 'camera_matrix', 'cameraMatrix', 'Camera_Matrix' or 'M1' "
                     "(with 'distortion_coefficients', 'distCoeffs', 'Distortion_Coefficients' or 'D1')");
  if (count > 1)
    throw InputError(path, 0, "several camera matrices (" + found + "); the file must describe one camera");
  return *chosen;
}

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

bool
looksLikeOpenCvYaml(const std::string& content)
{
  const std::size_t start = content.compare(0, 3, "\xEF\xBB\xBF") == 0 ? 3 : 0;
  return content.compare(start, 6, "%YAML:") == 0 || content.find("!!opencv-matrix") != std::string::npos;
}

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

CameraIntrinsics
fromOpenCvYamlDocument(const std::string& path, const YAML::Node& root, int width, int height)
{
  const YamlReader yaml(path);
  const OpenCvCalibration calibration = readYamlSafely(path, [&] { return OpenCvYamlReader(yaml, root).read(); });
  return intrinsicsFromOpenCv(path, calibration, width, height);
}

// ---------------------------------------------------------------------------------------------------------------
// XML through boost::property_tree.

/** boost::property_tree's XML parser (rapidxml) recurses once per element level without a limit: measured on Debian
 * 12, 50,000 nested elements (350 kB) crash it. Calibration files nest a few levels, so anything deeper than
 * max_calibration_xml_depth is refused before parsing. The scan follows tags, comments, CDATA sections and quoted
 * attribute values well enough to count element depth; the parser itself judges the XML. */
void
rejectDeepXml(const std::string& path, const std::string& content)
{
  const auto skipPast = [&content](std::size_t from, const char* terminator) {
    const std::size_t at = content.find(terminator, from);
    return at == std::string::npos ? content.size() : at + std::char_traits<char>::length(terminator);
  };
  int depth = 0;
  std::size_t i = 0;
  while (i < content.size()) {
    if (content[i] != '<') {
      ++i;
      continue;
    }
    if (content.compare(i, 4, "<!--") == 0) {
      i = skipPast(i + 4, "-->");
    } else if (content.compare(i, 9, "<![CDATA[") == 0) {
      i = skipPast(i + 9, "]]>");
    } else if (content.compare(i, 2, "<?") == 0) {
      i = skipPast(i + 2, "?>");
    } else if (content.compare(i, 2, "<!") == 0) {
      i = skipPast(i + 2, ">");
    } else if (content.compare(i, 2, "</") == 0) {
      depth = std::max(0, depth - 1);
      i = skipPast(i + 2, ">");
    } else {
      // An opening tag: find its '>' outside quoted attribute values; "/>" closes it at once.
      char quote = 0;
      std::size_t j = i + 1;
      for (; j < content.size(); ++j) {
        const char c = content[j];
        if (quote != 0) {
          if (c == quote)
            quote = 0;
        } else if (c == '"' || c == '\'') {
          quote = c;
        } else if (c == '>') {
          break;
        }
      }
      const bool self_closing = j < content.size() && content[j - 1] == '/';
      if (!self_closing && ++depth > max_calibration_xml_depth) {
        const int line =
            1 + static_cast<int>(std::count(content.begin(), content.begin() + static_cast<std::ptrdiff_t>(i), '\n'));
        throw InputError(path, line,
                         "XML nested deeper than " + std::to_string(max_calibration_xml_depth) +
                             " elements (max_calibration_xml_depth)");
      }
      i = j + 1;
    }
  }
}

ptree
parseXml(const std::string& path, const std::string& content)
{
  rejectDeepXml(path, content);
  ptree tree;
  try {
    std::istringstream stream(content);
    boost::property_tree::read_xml(stream, tree, boost::property_tree::xml_parser::no_comments);
  } catch (const boost::property_tree::xml_parser_error& error) {
    throw InputError(path, static_cast<int>(error.line()), "malformed XML: " + error.message());
  }
  return tree;
}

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

CameraIntrinsics
fromOpenCvXml(const std::string& path, const ptree& tree, int width, int height)
{
  const auto storage = tree.get_child_optional("opencv_storage");
  if (!storage)
    throw InputError(path, 0, "not an OpenCV FileStorage XML file (no <opencv_storage> root element)");
  return intrinsicsFromOpenCv(path, OpenCvXmlReader(path, *storage).read(), width, height);
}

CameraIntrinsics
fromOpenCvFile(const std::string& path, const std::string& content, int width, int height)
{
  if (firstContentCharacter(content) == '<')
    return fromOpenCvXml(path, parseXml(path, content), width, height);
  const YAML::Node root = parseYamlDocument(path, withoutOpenCvYamlHeader(content), "YAML");
  return fromOpenCvYamlDocument(path, root, width, height);
}

// ---------------------------------------------------------------------------------------------------------------
// RealSense: distortion models shared by the text and JSON layouts.

/** rs2_distortion, in librealsense's order (include/librealsense2/h/rs_types.h). */
enum class RealSenseModel {
  none,
  modified_brown_conrady,
  inverse_brown_conrady,
  ftheta,
  brown_conrady,
  kannala_brandt4
};

/** rs2_distortion_to_string()'s names. */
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

/** Accepts rs2_distortion_to_string()'s names ("Inverse Brown Conrady"), pyrealsense2's enum names
 * ("distortion.inverse_brown_conrady") and realdds' ("inverse-brown"). */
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

// ---------------------------------------------------------------------------------------------------------------
// RealSense: the text rs-enumerate-devices -c prints.

struct RealSenseTextField
{
  std::string key;
  std::string value;
  int line = 0;
};

struct RealSenseTextBlock
{
  std::string stream;
  int width = 0;
  int height = 0;
  int line = 0; ///< of the "Intrinsic of" header
  bool available = true;
  std::vector<RealSenseTextField> fields;

  const RealSenseTextField* find(const std::string& key) const
  {
    for (const RealSenseTextField& field : fields)
      if (field.key == key)
        return &field;
    return nullptr;
  }

  bool sameValues(const RealSenseTextBlock& other) const
  {
    if (available != other.available || fields.size() != other.fields.size())
      return false;
    for (std::size_t i = 0; i < fields.size(); ++i)
      if (fields[i].key != other.fields[i].key || fields[i].value != other.fields[i].value)
        return false;
    return true;
  }
};

const std::string realsense_header = "Intrinsic of \"";

/** Header ` Intrinsic of "Depth" / 640x480 / {Z16}` (formats joined by '/'). */
RealSenseTextBlock
parseRealSenseHeader(const std::string& path, const std::string& text, int line)
{
  RealSenseTextBlock block;
  block.line = line;
  const std::size_t close = text.find('"', realsense_header.size());
  if (close == std::string::npos)
    throw InputError(path, line, "unterminated stream name in '" + excerpt(text) + "'");
  block.stream = text.substr(realsense_header.size(), close - realsense_header.size());
  std::string rest = detail::trimmed(text.substr(close + 1));
  if (rest.empty() || rest[0] != '/')
    throw InputError(path, line, "expected ' / WIDTHxHEIGHT / {FORMATS}' after the stream name");
  rest = detail::trimmed(rest.substr(1));
  const std::string size = detail::trimmed(rest.substr(0, rest.find('/')));
  const std::size_t x = size.find('x');
  if (x == std::string::npos || !detail::parseInt(size.substr(0, x), block.width) ||
      !detail::parseInt(size.substr(x + 1), block.height))
    throw InputError(path, line, "expected the stream size as WIDTHxHEIGHT, got '" + excerpt(size) + "'");
  return block;
}

std::vector<RealSenseTextBlock>
parseRealSenseText(const std::string& path, const std::string& content)
{
  std::vector<RealSenseTextBlock> blocks;
  std::istringstream stream(content);
  std::string raw;
  int line = 0;
  bool in_block = false;
  while (std::getline(stream, raw)) {
    ++line;
    const std::string text = detail::trimmed(raw);
    if (text.empty()) {
      in_block = false; // print() ends every block with a blank line
      continue;
    }
    if (text.compare(0, realsense_header.size(), realsense_header) == 0) {
      blocks.push_back(parseRealSenseHeader(path, text, line));
      in_block = true;
      continue;
    }
    if (!in_block)
      continue;
    if (text == "Intrinsic NOT available!") {
      blocks.back().available = false;
      in_block = false;
      continue;
    }
    const std::size_t colon = text.find(':');
    if (colon == std::string::npos) {
      in_block = false;
      continue;
    }
    RealSenseTextField field{detail::trimmed(text.substr(0, colon)), detail::trimmed(text.substr(colon + 1)), line};
    if (blocks.back().find(field.key) != nullptr)
      throw InputError(path, line,
                       "duplicate '" + excerpt(field.key) + ":' in the block of line " +
                           std::to_string(blocks.back().line));
    blocks.back().fields.push_back(std::move(field));
  }
  return blocks;
}

std::string
listRealSenseSizes(const std::vector<const RealSenseTextBlock*>& blocks)
{
  std::string sizes;
  for (const RealSenseTextBlock* block : blocks)
    sizes += (sizes.empty() ? "" : ", ") + sizeText(block->width, block->height) + " (line " +
             std::to_string(block->line) + ")";
  return sizes;
}

class RealSenseTextReader
{
public:
  RealSenseTextReader(std::string path, const RealSenseTextBlock& block)
      : path_(std::move(path))
      , block_(block)
  {}

  CameraIntrinsics read() const
  {
    if (!block_.available)
      throw InputError(path_, block_.line,
                       "rs-enumerate-devices printed 'Intrinsic NOT available!' for \"" + block_.stream + "\" " +
                           sizeText(block_.width, block_.height));
    CameraIntrinsics intrinsics;
    intrinsics.width = integer("Width");
    intrinsics.height = integer("Height");
    if (intrinsics.width != block_.width || intrinsics.height != block_.height)
      throw InputError(path_, field("Width").line,
                       "Width and Height " + sizeText(intrinsics.width, intrinsics.height) +
                           " contradict the block's header " + sizeText(block_.width, block_.height));
    intrinsics.cx = number("PPX", field("PPX").value);
    intrinsics.cy = number("PPY", field("PPY").value);
    intrinsics.fx = number("Fx", field("Fx").value);
    intrinsics.fy = number("Fy", field("Fy").value);

    const RealSenseTextField& model_field = field("Distortion");
    const std::optional<RealSenseModel> model = realSenseModelFromName(model_field.value);
    if (!model)
      throw InputError(path_, model_field.line, "unknown distortion model '" + excerpt(model_field.value) + "'");
    const RealSenseTextField& coeffs_field = field("Coeffs");
    std::istringstream stream(coeffs_field.value);
    std::vector<double> coeffs;
    std::string token;
    while (stream >> token)
      coeffs.push_back(number("Coeffs", token));
    if (coeffs.size() != 5)
      throw InputError(path_, coeffs_field.line,
                       "'Coeffs:' must hold 5 numbers (rs2_intrinsics::coeffs), got " + std::to_string(coeffs.size()));
    intrinsics.distortion = realSenseDistortion(path_, model_field.line, *model, coeffs);
    return intrinsics;
  }

private:
  const RealSenseTextField& field(const std::string& key) const
  {
    if (const RealSenseTextField* found = block_.find(key))
      return *found;
    throw InputError(path_, block_.line,
                     "missing '" + key + ":' in the block 'Intrinsic of \"" + block_.stream + "\" / " +
                         std::to_string(block_.width) + "x" + std::to_string(block_.height) + "'");
  }

  int integer(const std::string& key) const
  {
    const RealSenseTextField& found = field(key);
    int value = 0;
    if (!detail::parseInt(found.value, value))
      throw InputError(path_, found.line, "'" + key + ":' must be an integer, got '" + excerpt(found.value) + "'");
    return value;
  }

  double number(const std::string& key, const std::string& text) const
  {
    double value = 0.0;
    if (!detail::parseFiniteDouble(text, value))
      throw InputError(path_, field(key).line, "'" + key + ":' must be a finite number, got '" + excerpt(text) + "'");
    return value;
  }

  std::string path_;
  const RealSenseTextBlock& block_;
};

CameraIntrinsics
fromRealSenseText(const std::string& path, const std::string& content, int width, int height,
                  const std::string& stream_name)
{
  const std::vector<RealSenseTextBlock> blocks = parseRealSenseText(path, content);
  if (blocks.empty())
    throw InputError(path, 0, "no 'Intrinsic of \"...\"' block: expected the text that rs-enumerate-devices -c prints");
  std::vector<const RealSenseTextBlock*> of_stream;
  std::string streams;
  for (const RealSenseTextBlock& block : blocks) {
    if (block.stream == stream_name)
      of_stream.push_back(&block);
    else if (streams.find("\"" + block.stream + "\"") == std::string::npos)
      streams += (streams.empty() ? "\"" : ", \"") + block.stream + "\"";
  }
  if (of_stream.empty())
    throw InputError(path, 0, "no intrinsics of stream \"" + stream_name + "\" (the file has " + streams + ")");

  std::vector<const RealSenseTextBlock*> matching;
  for (const RealSenseTextBlock* block : of_stream)
    if ((width == 0 || block->width == width) && (height == 0 || block->height == height))
      matching.push_back(block);
  if (matching.empty())
    throw InputError(path, 0,
                     "no \"" + stream_name + "\" intrinsics for " + sizeText(width, height) + " (the file has " +
                         listRealSenseSizes(of_stream) + ")");
  // rs-enumerate-devices prints one block per distinct intrinsics; identical repeats (several devices of one model)
  // are harmless, anything else is a choice this reader will not make.
  for (const RealSenseTextBlock* block : matching)
    if (!block->sameValues(*matching.front()))
      throw InputError(path, 0,
                       "several different \"" + stream_name + "\" intrinsics fit: " + listRealSenseSizes(matching) +
                           (width == 0 || height == 0 ? "; pass the image width and height to pick one"
                                                      : "; the file must describe one camera"));
  const CameraIntrinsics intrinsics = RealSenseTextReader(path, *matching.front()).read();
  validateOrThrow(path, intrinsics);
  return intrinsics;
}

// ---------------------------------------------------------------------------------------------------------------
// RealSense: JSON.

struct RealSenseJsonCandidate
{
  std::string where;       ///< key path, e.g. "depth" or "intrinsics"; "" at the top level
  std::string stream_name; ///< realdds' "stream-name" beside the intrinsics, if any
  YAML::Node node;
};

bool
isRealSenseIntrinsicsObject(const YamlReader& yaml, const YAML::Node& node)
{
  return node.IsMap() && (yaml.find(node, "fx") || yaml.find(node, "focal-length"));
}

void
collectRealSenseCandidates(const YamlReader& yaml, const YAML::Node& node, const std::string& where,
                           const std::string& stream_name, int depth, std::set<int>& visited,
                           std::vector<RealSenseJsonCandidate>& found)
{
  constexpr int max_depth = 4;
  // YAML aliases (accepted in .json files, as yaml-cpp parses them) make the document a graph: an alias repeats its
  // anchor's node, so a 20 kB file of mappings aliasing mappings would take years to walk as a tree. Each mapping
  // is visited once, recognised by its position in the file.
  if (node.IsMap() && node.Mark().pos >= 0 && !visited.insert(node.Mark().pos).second)
    return;
  if (isRealSenseIntrinsicsObject(yaml, node)) {
    found.push_back({where, stream_name, node});
    return;
  }
  if (!node.IsMap() || depth >= max_depth)
    return;
  std::string inner_stream_name = stream_name;
  if (const std::optional<YamlEntry> name = yaml.find(node, "stream-name"))
    if (name->value.IsScalar())
      inner_stream_name = name->value.Scalar();
  for (auto it = node.begin(); it != node.end(); ++it) {
    if (!it->first.IsScalar())
      continue;
    const std::string key = it->first.Scalar();
    const std::string child_where = where.empty() ? key : where + "." + key;
    if (key == "intrinsics" && it->second.IsSequence())
      found.push_back({child_where, inner_stream_name, it->second}); // realdds' legacy array
    else
      collectRealSenseCandidates(yaml, it->second, child_where, inner_stream_name, depth + 1, visited, found);
  }
}

/** Lower case without blanks, '_' and '-', so that "Infrared 1" matches "infrared_1". */
std::string
streamKey(const std::string& text)
{
  std::string key;
  for (const char c : detail::lowerCase(text))
    if (c != ' ' && c != '_' && c != '-')
      key += c;
  return key;
}

class RealSenseJsonReader
{
public:
  explicit RealSenseJsonReader(const YamlReader& yaml)
      : yaml_(yaml)
  {}

  CameraIntrinsics read(const RealSenseJsonCandidate& candidate) const
  {
    const std::string prefix = candidate.where.empty() ? "" : candidate.where + ".";
    if (candidate.node.IsSequence())
      return readLegacyArray(candidate.node, prefix.empty() ? "the top-level array" : "'" + candidate.where + "'");
    yaml_.rejectDuplicateKeys(candidate.node);
    return yaml_.find(candidate.node, "focal-length") ? readRealdds(candidate.node, prefix)
                                                      : readRs2Intrinsics(candidate.node, prefix);
  }

  /** The size a candidate states, for choosing among several (0 x 0 when it cannot be read: read() will say why). */
  std::pair<int, int> size(const RealSenseJsonCandidate& candidate) const
  {
    int width = 0;
    int height = 0;
    if (candidate.node.IsSequence()) {
      if (candidate.node.size() >= 2 && candidate.node[0].IsScalar() && candidate.node[1].IsScalar()) {
        detail::parseInt(candidate.node[0].Scalar(), width);
        detail::parseInt(candidate.node[1].Scalar(), height);
      }
    } else {
      if (const std::optional<YamlEntry> w = yaml_.find(candidate.node, "width"))
        if (w->value.IsScalar())
          detail::parseInt(w->value.Scalar(), width);
      if (const std::optional<YamlEntry> h = yaml_.find(candidate.node, "height"))
        if (h->value.IsScalar())
          detail::parseInt(h->value.Scalar(), height);
    }
    return {width, height};
  }

private:
  /** {"width", "height", "ppx", "ppy", "fx", "fy", "model", "coeffs"}: rs2_intrinsics' fields. */
  CameraIntrinsics readRs2Intrinsics(const YAML::Node& node, const std::string& prefix) const
  {
    const int line = yamlLine(node);
    const std::string where = prefix.empty() ? "" : " in '" + prefix.substr(0, prefix.size() - 1) + "'";
    CameraIntrinsics intrinsics;
    intrinsics.width = yaml_.integer(yaml_.require(node, "width", where, line), prefix + "width");
    intrinsics.height = yaml_.integer(yaml_.require(node, "height", where, line), prefix + "height");
    intrinsics.cx = yaml_.number(yaml_.require(node, "ppx", where, line), prefix + "ppx");
    intrinsics.cy = yaml_.number(yaml_.require(node, "ppy", where, line), prefix + "ppy");
    intrinsics.fx = yaml_.number(yaml_.require(node, "fx", where, line), prefix + "fx");
    intrinsics.fy = yaml_.number(yaml_.require(node, "fy", where, line), prefix + "fy");
    std::vector<double> coeffs(5, 0.0);
    int coeffs_line = line;
    if (const std::optional<YamlEntry> entry = yaml_.find(node, "coeffs")) {
      coeffs = fiveCoefficients(*entry, prefix + "coeffs");
      coeffs_line = yamlLine(entry->key);
    }
    const std::optional<YamlEntry> model_entry = yaml_.find(node, "model");
    if (!model_entry) {
      if (std::any_of(coeffs.begin(), coeffs.end(), [](double c) { return c != 0.0; }))
        throw InputError(yaml_.path(), coeffs_line,
                         "'" + prefix + "coeffs' are non-zero but there is no '" + prefix +
                             "model' to say which distortion model they belong to");
      return intrinsics;
    }
    intrinsics.distortion =
        realSenseDistortion(yaml_.path(), yamlLine(model_entry->key), model(*model_entry, prefix + "model"), coeffs);
    return intrinsics;
  }

  /** realdds' {"width", "height", "principal-point", "focal-length", "model", "coefficients"}. */
  CameraIntrinsics readRealdds(const YAML::Node& node, const std::string& prefix) const
  {
    const int line = yamlLine(node);
    const std::string where = prefix.empty() ? "" : " in '" + prefix.substr(0, prefix.size() - 1) + "'";
    CameraIntrinsics intrinsics;
    intrinsics.width = yaml_.integer(yaml_.require(node, "width", where, line), prefix + "width");
    intrinsics.height = yaml_.integer(yaml_.require(node, "height", where, line), prefix + "height");
    const std::vector<double> principal =
        pair(yaml_.require(node, "principal-point", where, line), prefix + "principal-point");
    const std::vector<double> focal = pair(yaml_.require(node, "focal-length", where, line), prefix + "focal-length");
    intrinsics.cx = principal[0];
    intrinsics.cy = principal[1];
    intrinsics.fx = focal[0];
    intrinsics.fy = focal[1];
    // The ICD: the model defaults to brown, and missing coefficients are zero.
    RealSenseModel distortion_model = RealSenseModel::brown_conrady;
    int model_line = line;
    if (const std::optional<YamlEntry> entry = yaml_.find(node, "model")) {
      distortion_model = model(*entry, prefix + "model");
      model_line = yamlLine(entry->key);
    }
    std::vector<double> coeffs(5, 0.0);
    if (const std::optional<YamlEntry> entry = yaml_.find(node, "coefficients"))
      coeffs = fiveCoefficients(*entry, prefix + "coefficients");
    intrinsics.distortion = realSenseDistortion(yaml_.path(), model_line, distortion_model, coeffs);
    return intrinsics;
  }

  /** realdds' legacy [width, height, ppx, ppy, fx, fy, model, c0, c1, c2, c3, c4]. */
  CameraIntrinsics readLegacyArray(const YAML::Node& node, const std::string& what) const
  {
    const int line = yamlLine(node);
    if (node.size() != 12)
      throw InputError(yaml_.path(), line,
                       what + " must hold 12 values [width, height, ppx, ppy, fx, fy, model, c0..c4], got " +
                           std::to_string(node.size()));
    const auto integerAt = [&](std::size_t index, const char* name) {
      const YAML::Node item = node[index];
      int value = 0;
      if (!item.IsScalar() || isQuoted(item) || !detail::parseInt(item.Scalar(), value))
        throw InputError(yaml_.path(), line,
                         what + " value " + std::to_string(index + 1) + " (" + name + ") must be an integer, got " +
                             describe(item));
      return value;
    };
    const auto numberAt = [&](std::size_t index, const char* name) {
      return yaml_.number(node[index], what + " value " + std::to_string(index + 1) + " (" + name + ")", line);
    };
    CameraIntrinsics intrinsics;
    intrinsics.width = integerAt(0, "width");
    intrinsics.height = integerAt(1, "height");
    intrinsics.cx = numberAt(2, "ppx");
    intrinsics.cy = numberAt(3, "ppy");
    intrinsics.fx = numberAt(4, "fx");
    intrinsics.fy = numberAt(5, "fy");
    const int model_value = integerAt(6, "model");
    const std::optional<RealSenseModel> distortion_model = realSenseModelFromInteger(model_value);
    if (!distortion_model)
      throw InputError(yaml_.path(), line,
                       what + " value 7 (model) must be an rs2_distortion value 0..5, got " +
                           std::to_string(model_value));
    std::vector<double> coeffs;
    for (std::size_t i = 7; i < 12; ++i)
      coeffs.push_back(numberAt(i, "coefficient"));
    intrinsics.distortion = realSenseDistortion(yaml_.path(), line, *distortion_model, coeffs);
    return intrinsics;
  }

  RealSenseModel model(const YamlEntry& entry, const std::string& name) const
  {
    if (entry.value.IsScalar() && !isQuoted(entry.value)) {
      int value = 0;
      if (detail::parseInt(entry.value.Scalar(), value)) {
        if (const std::optional<RealSenseModel> found = realSenseModelFromInteger(value))
          return *found;
        yaml_.fail(entry.key, "'" + name + "' must be an rs2_distortion value 0..5, got " + std::to_string(value));
      }
    }
    const std::optional<RealSenseModel> found = realSenseModelFromName(yaml_.text(entry, name));
    if (!found)
      yaml_.fail(entry.key, "unknown distortion model " + describe(entry.value) + " in '" + name + "'");
    return *found;
  }

  std::vector<double> fiveCoefficients(const YamlEntry& entry, const std::string& name) const
  {
    std::vector<double> coeffs = yaml_.numbers(entry, name);
    if (coeffs.size() != 5)
      yaml_.fail(entry.key,
                 "'" + name + "' must hold 5 coefficients (k1, k2, p1, p2, k3), got " + std::to_string(coeffs.size()));
    return coeffs;
  }

  std::vector<double> pair(const YamlEntry& entry, const std::string& name) const
  {
    std::vector<double> values = yaml_.numbers(entry, name);
    if (values.size() != 2)
      yaml_.fail(entry.key, "'" + name + "' must be [x, y], got " + std::to_string(values.size()) + " values");
    return values;
  }

  const YamlReader& yaml_;
};

CameraIntrinsics
fromRealSenseJson(const std::string& path, const YAML::Node& root, int width, int height,
                  const std::string& stream_name)
{
  const YamlReader yaml(path);
  const CameraIntrinsics intrinsics = readYamlSafely(path, [&] {
    std::vector<RealSenseJsonCandidate> candidates;
    std::set<int> visited;
    if (root.IsSequence())
      candidates.push_back({"", "", root});
    else
      collectRealSenseCandidates(yaml, root, "", "", 0, visited, candidates);
    if (candidates.empty())
      throw InputError(path, 0,
                       "no RealSense intrinsics: expected an object with fx, fy, ppx, ppy, width, height (or "
                       "realdds' focal-length, principal-point), at the top level or nested");
    const RealSenseJsonReader reader(yaml);
    const auto name = [](const RealSenseJsonCandidate& candidate) {
      return candidate.where.empty() ? std::string("the top level") : "'" + candidate.where + "'";
    };
    std::vector<RealSenseJsonCandidate> kept;
    std::string sizes;
    for (const RealSenseJsonCandidate& candidate : candidates) {
      const auto [candidate_width, candidate_height] = reader.size(candidate);
      sizes += (sizes.empty() ? "" : ", ") + name(candidate) + " " + sizeText(candidate_width, candidate_height);
      if ((width == 0 || candidate_width == width) && (height == 0 || candidate_height == height))
        kept.push_back(candidate);
    }
    if (kept.empty())
      throw InputError(path, 0, "no intrinsics for " + sizeText(width, height) + " (the file has " + sizes + ")");
    if (kept.size() > 1) {
      std::vector<RealSenseJsonCandidate> named;
      const std::string wanted = streamKey(stream_name);
      for (const RealSenseJsonCandidate& candidate : kept)
        if (streamKey(candidate.where).find(wanted) != std::string::npos || streamKey(candidate.stream_name) == wanted)
          named.push_back(candidate);
      if (named.size() != 1) {
        std::string listed;
        for (const RealSenseJsonCandidate& candidate : named.empty() ? kept : named)
          listed += (listed.empty() ? "" : ", ") + name(candidate);
        throw InputError(path, 0,
                         "several intrinsics fit (" + listed + ") and not exactly one of them is named \"" +
                             stream_name + "\"");
      }
      kept = named;
    }
    return reader.read(kept.front());
  });
  checkRequestedSize(path, width, height, intrinsics);
  validateOrThrow(path, intrinsics);
  return intrinsics;
}

CameraIntrinsics
fromRealSenseFile(const std::string& path, const std::string& content, int width, int height,
                  const std::string& stream_name)
{
  const char first = firstContentCharacter(content);
  if (first == '{' || first == '[')
    return fromRealSenseJson(path, parseYamlDocument(path, content, "JSON"), width, height, stream_name);
  return fromRealSenseText(path, content, width, height, stream_name);
}

// ---------------------------------------------------------------------------------------------------------------
// Open3D PinholeCameraIntrinsic JSON.

/** The object holding `intrinsic_matrix`: the top level (PinholeCameraIntrinsic) or `intrinsic`
 * (PinholeCameraParameters); a null node when neither has one. */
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

// ---------------------------------------------------------------------------------------------------------------
// ViSP XML.

class VispXmlReader
{
public:
  explicit VispXmlReader(std::string path)
      : path_(std::move(path))
  {}

  double number(const ptree& parent, const std::string& name, const std::string& where) const
  {
    const auto child = parent.get_child_optional(name);
    if (!child)
      throw InputError(path_, 0, "missing element <" + name + "> in " + where);
    const std::string text = detail::trimmed(child->data());
    double value = 0.0;
    if (!detail::parseFiniteDouble(text, value))
      throw InputError(path_, 0,
                       "<" + name + "> in " + where + " must be a finite number, got '" + excerpt(text) + "'");
    return value;
  }

  int integer(const ptree& parent, const std::string& name, const std::string& where) const
  {
    const std::string text = detail::trimmed(parent.get<std::string>(name, ""));
    int value = 0;
    if (!detail::parseInt(text, value))
      throw InputError(path_, 0, "<" + name + "> in " + where + " must be an integer, got '" + excerpt(text) + "'");
    return value;
  }

  /** Layout (a): <root><camera>... */
  CameraIntrinsics readParserCameraFile(const ptree& root, int width, int height, VispCameraModel preferred) const
  {
    std::vector<const ptree*> cameras;
    std::string sizes_found;
    for (const auto& child : root)
      if (child.first == "camera") {
        const ptree& camera = child.second;
        const int camera_width = camera.count("image_width") != 0 ? integer(camera, "image_width", "<camera>") : 0;
        const int camera_height = camera.count("image_height") != 0 ? integer(camera, "image_height", "<camera>") : 0;
        sizes_found += (sizes_found.empty() ? "" : ", ") + sizeText(camera_width, camera_height);
        const bool width_fits = width == 0 || camera_width == 0 || camera_width == width;
        const bool height_fits = height == 0 || camera_height == 0 || camera_height == height;
        if (width_fits && height_fits)
          cameras.push_back(&camera);
      }
    if (sizes_found.empty())
      throw InputError(path_, 0, "no <camera> element under <root>");
    if (cameras.empty())
      throw InputError(path_, 0,
                       "no <camera> for the requested image size " + sizeText(width, height) + " (the file has " +
                           sizes_found + ")");
    if (cameras.size() > 1)
      throw InputError(path_, 0,
                       std::to_string(cameras.size()) + " <camera> elements fit (sizes " + sizes_found +
                           "); pass the image width and height to pick one");
    const ptree& camera = *cameras.front();

    const ptree* without_distortion = nullptr;
    const ptree* with_distortion = nullptr;
    std::string types_found;
    for (const auto& child : camera)
      if (child.first == "model") {
        const std::string type = detail::trimmed(child.second.get<std::string>("type", ""));
        types_found += (types_found.empty() ? "'" : ", '") + excerpt(type) + "'";
        if (type == "perspectiveProjWithoutDistortion" && without_distortion == nullptr)
          without_distortion = &child.second;
        else if (type == "perspectiveProjWithDistortion" && with_distortion == nullptr)
          with_distortion = &child.second;
      }
    if (without_distortion == nullptr && with_distortion == nullptr)
      throw InputError(path_, 0,
                       types_found.empty()
                           ? std::string("<camera> has no <model>")
                           : "no supported <model> (found types " + types_found +
                                 "; supported: perspectiveProjWithoutDistortion, perspectiveProjWithDistortion)");
    const bool use_distortion =
        with_distortion != nullptr && (preferred == VispCameraModel::with_distortion || without_distortion == nullptr);

    CameraIntrinsics intrinsics;
    const ptree& model = use_distortion ? *with_distortion : *without_distortion;
    const std::string where =
        use_distortion ? "<model> perspectiveProjWithDistortion" : "<model> perspectiveProjWithoutDistortion";
    readPinhole(model, where, intrinsics);
    if (use_distortion) {
      // x_d = x (1 + kud r^2) is Brown-Conrady's k1 term exactly; kdu is ViSP's own approximate inverse.
      intrinsics.distortion.k1 = number(model, "kud", where);
      number(model, "kdu", where);
    }
    intrinsics.width = camera.count("image_width") != 0 ? integer(camera, "image_width", "<camera>") : 0;
    intrinsics.height = camera.count("image_height") != 0 ? integer(camera, "image_height", "<camera>") : 0;
    applySize(path_, width, height, intrinsics);
    return intrinsics;
  }

  /** Layout (b): <conf>...<camera><px/>...</camera></conf> */
  CameraIntrinsics readTrackerConfig(const ptree& conf, int width, int height) const
  {
    const auto camera = conf.get_child_optional("camera");
    if (!camera)
      throw InputError(path_, 0, "no <camera> element under <conf>");
    CameraIntrinsics intrinsics;
    readPinhole(*camera, "<conf><camera>", intrinsics);
    applySize(path_, width, height, intrinsics);
    return intrinsics;
  }

private:
  void readPinhole(const ptree& model, const std::string& where, CameraIntrinsics& intrinsics) const
  {
    // Same pixel-centre convention as ours (integer centres): no half-pixel shift.
    intrinsics.fx = number(model, "px", where);
    intrinsics.fy = number(model, "py", where);
    intrinsics.cx = number(model, "u0", where);
    intrinsics.cy = number(model, "v0", where);
  }

  std::string path_;
};

CameraIntrinsics
fromVispXml(const std::string& path, const ptree& tree, int width, int height, VispCameraModel preferred)
{
  VispXmlReader reader(path);
  CameraIntrinsics intrinsics;
  if (const auto root = tree.get_child_optional("root"))
    intrinsics = reader.readParserCameraFile(*root, width, height, preferred);
  else if (const auto conf = tree.get_child_optional("conf"))
    intrinsics = reader.readTrackerConfig(*conf, width, height);
  else
    throw InputError(path, 0,
                     "neither a vpXmlParserCamera file (<root><camera>) nor a model-based-tracker configuration "
                     "(<conf><camera>)");
  validateOrThrow(path, intrinsics);
  return intrinsics;
}

} // namespace

CameraIntrinsics
loadRosCameraInfoYaml(const std::string& path)
{
  return fromRosYaml(path, readWholeFile(path));
}

void
saveRosCameraInfoYaml(const std::string& path, const CameraIntrinsics& intrinsics, const std::string& camera_name)
{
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

CameraIntrinsics
loadOpenCvCameraFile(const std::string& path, int width, int height)
{
  requireNonNegativeSize("loadOpenCvCameraFile", width, height);
  return fromOpenCvFile(path, readWholeFile(path), width, height);
}

CameraIntrinsics
loadRealSenseIntrinsics(const std::string& path, int width, int height, const std::string& stream_name)
{
  requireNonNegativeSize("loadRealSenseIntrinsics", width, height);
  return fromRealSenseFile(path, readWholeFile(path), width, height, stream_name);
}

CameraIntrinsics
loadOpen3dIntrinsicJson(const std::string& path, int width, int height)
{
  requireNonNegativeSize("loadOpen3dIntrinsicJson", width, height);
  return fromOpen3dJson(path, parseYamlDocument(path, readWholeFile(path), "JSON"), width, height);
}

CameraIntrinsics
loadVispCameraXml(const std::string& path, int width, int height, VispCameraModel preferred)
{
  requireNonNegativeSize("loadVispCameraXml", width, height);
  return fromVispXml(path, parseXml(path, readWholeFile(path)), width, height, preferred);
}

CameraIntrinsics
loadCameraIntrinsics(const std::string& path, int width, int height)
{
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
  if (extension == ".txt" || content.find(realsense_header) != std::string::npos)
    return fromRealSenseText(path, content, width, height, "Depth");
  throw InputError(path, 0,
                   "unknown calibration file extension '" + excerpt(extension) +
                       "'; accepted: .yaml / .yml (ROS camera_info or OpenCV FileStorage), .xml (OpenCV FileStorage "
                       "or ViSP), .json (Open3D PinholeCameraIntrinsic, RealSense intrinsics or OpenCV "
                       "FileStorage), .txt (rs-enumerate-devices -c output)");
}

} // namespace cad_tracking
} // namespace pcl
