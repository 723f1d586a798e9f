// What the camera intrinsics readers share: files, sizes, OpenCV's distortion order, yaml-cpp and XML parsing.

#include "camera_intrinsics_reading.h"

#include "../common/file_checks.h"
#include "../common/text_parsing.h"

#include <boost/property_tree/xml_parser.hpp>
#include <yaml-cpp/depthguard.h>
#include <yaml-cpp/eventhandler.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <charconv>
#include <cstddef>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace pcl {
namespace cad_tracking {
namespace detail {
namespace intrinsics_io {

namespace {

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

} // namespace

std::string
formatDouble(double value)
{
  std::array<char, 64> buffer{};
  const auto result = std::to_chars(buffer.data(), buffer.data() + buffer.size(), value);
  return std::string(buffer.data(), result.ptr);
}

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

std::string
readWholeFile(const std::string& path)
{
  // Devices such as /dev/zero never end, and a FIFO blocks its reader until a writer comes: only regular files of at
  // most max_calibration_file_bytes are calibration files.
  std::string text = detail::readRegularFile(
      path, {"calibration file", max_calibration_file_bytes, "max_calibration_file_bytes", true});
  if (detail::trimmed(text).empty())
    throw InputError(path, 0, "the file is empty");
  return text;
}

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

void
checkRequestedSize(const std::string& path, int width, int height, const CameraIntrinsics& intrinsics)
{
  if ((width != 0 && width != intrinsics.width) || (height != 0 && height != intrinsics.height))
    throw InputError(path, 0,
                     "the file is for " + sizeText(intrinsics.width, intrinsics.height) + " images, but " +
                         sizeText(width, height) + " was asked for");
}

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

bool
isPinholeRowMajor(const std::vector<double>& k)
{
  return k.size() == 9 && k[1] == 0.0 && k[3] == 0.0 && k[6] == 0.0 && k[7] == 0.0 && k[8] == 1.0;
}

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

bool
isQuoted(const YAML::Node& node)
{
  return node.Tag() == "!";
}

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
                       "malformed " + format +
                           ": the document cannot be parsed past this line (an unclosed quote, "
                           "bracket or brace before it?)");
    }
    return YAML::Load(content);
  } catch (const YAML::DeepRecursion& error) {
    throw InputError(path, yamlLine(error.mark), "malformed " + format + ": nested too deeply");
  } catch (const YAML::Exception& error) {
    throw InputError(path, yamlLine(error.mark), "malformed " + format + ": " + error.msg);
  }
}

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

} // namespace intrinsics_io
} // namespace detail

} // namespace cad_tracking
} // namespace pcl
