// Reader for ViSP's ".cao" CAD format (model-based tracker, format "V1"); the layout is documented at loadCaoModel().

#include "cao_reader.h"

#include "../common/file_checks.h"
#include "../common/text_parsing.h"

#include <pcl/cad_tracking/common/input_error.h>
#include <pcl/cad_tracking/model/cad_model_io.h>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <string_view>
#include <system_error>
#include <utility>
#include <vector>

namespace pcl {
namespace cad_tracking {
namespace detail {

void
requireReadableFile(const std::string& path)
{
  // The readers after this one report an unopenable file in their own, vaguer words (VTK's PLY reader only warns),
  // and VTK's would wait for ever on a FIFO: so the operating system is asked first.
  detail::requireRegularFile(path, {"model file", max_cad_model_file_bytes, "max_cad_model_file_bytes"});
}

void
requireValidUnitScale(const std::string& path, double unit_scale_m_per_unit)
{
  if (!std::isfinite(unit_scale_m_per_unit) || unit_scale_m_per_unit <= 0.0) {
    std::ostringstream message;
    message << "unit scale must be a positive, finite number of metres per file unit, got " << unit_scale_m_per_unit;
    throw InputError(path, 0, message.str());
  }
}

std::string
quoteForMessage(std::string_view text)
{
  constexpr std::size_t max_length = 60;
  std::string quoted;
  // Bytes outside printable ASCII become '?': the text may be binary garbage that would upset a terminal.
  for (const char c : text.substr(0, max_length))
    quoted.push_back(static_cast<unsigned char>(c) < 0x20 || static_cast<unsigned char>(c) >= 0x7f ? '?' : c);
  if (text.size() > max_length)
    quoted += "...";
  return "'" + quoted + "'";
}

} // namespace detail

namespace {

namespace fs = std::filesystem;

/** Quads around a cylinder and triangles in a disc: 32 keeps a 5 cm radius within 0.5 mm of the true surface,
 * well below the depth noise of consumer sensors. */
constexpr int kSegmentsPerCircle = 32;

/** What one loadCaoModel() call has spent so far, against max_cao_file_loads and max_cao_triangles. */
struct CaoBudget
{
  std::uint64_t file_loads = 1; // the top-level file
};

/** Geometry of one file and its includes in that file's units. Double precision until the final conversion, so
 * that millimetre files with large coordinates lose nothing to the include placements. */
struct CaoGeometry
{
  std::vector<Eigen::Vector3d> vertices;
  std::vector<Eigen::Vector3i> triangles;

  void append(const CaoGeometry& other, const Eigen::Isometry3d& this_from_other)
  {
    const int offset = static_cast<int>(vertices.size());
    for (const Eigen::Vector3d& vertex : other.vertices)
      vertices.push_back(this_from_other * vertex);
    for (const Eigen::Vector3i& triangle : other.triangles)
      triangles.push_back(triangle + Eigen::Vector3i::Constant(offset));
  }
};

/** A line that carries content: comment and line end removed, split at whitespace. */
struct CaoLine
{
  int number = 0;                  // 1-based, as editors count
  std::string text;                // without the comment, trimmed
  std::vector<std::string> tokens; // text split at whitespace
};

bool
isBlank(char c)
{
  return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\f' || c == '\v';
}

/** Reads every line that has content. `#` starts a comment except inside double quotes, where it may be part of a
 * load() path. Windows line ends are accepted (ViSP ships such files). */
std::vector<CaoLine>
readContentLines(const std::string& path, int& number_of_lines)
{
  std::ifstream stream(path, std::ios::binary);
  if (!stream)
    throw InputError(path, 0, "file cannot be opened for reading (check its permissions)");
  std::vector<CaoLine> lines;
  std::string raw;
  number_of_lines = 0;
  while (std::getline(stream, raw)) {
    ++number_of_lines;
    bool in_quotes = false;
    std::size_t comment_at = raw.size();
    for (std::size_t i = 0; i < raw.size(); ++i) {
      if (raw[i] == '"')
        in_quotes = !in_quotes;
      else if (raw[i] == '#' && !in_quotes) {
        comment_at = i;
        break;
      }
    }
    CaoLine line;
    line.number = number_of_lines;
    line.text = detail::trimmed(std::string_view(raw).substr(0, comment_at));
    if (line.text.empty())
      continue;
    std::size_t begin = 0;
    while (begin < line.text.size()) {
      while (begin < line.text.size() && isBlank(line.text[begin]))
        ++begin;
      std::size_t end = begin;
      while (end < line.text.size() && !isBlank(line.text[end]))
        ++end;
      if (end > begin)
        line.tokens.emplace_back(line.text.substr(begin, end - begin));
      begin = end;
    }
    lines.push_back(std::move(line));
  }
  if (stream.bad())
    throw InputError(path, 0, "reading the file failed after line " + std::to_string(number_of_lines));
  return lines;
}

/** Splits a face polygon into triangles by ear clipping in its best-fit plane (Newell normal), keeping the
 * polygon's winding. A fan would do for convex faces, but real models have concave ones (ViSP's castle floor) whose
 * fan would cover area outside the outline. Falls back to a fan when no ear exists (self-intersecting or degenerate
 * outline), so that every face still yields n - 2 triangles. Returns indices into `polygon`. */
std::vector<Eigen::Vector3i>
triangulatePolygon(const std::vector<Eigen::Vector3d>& polygon)
{
  const int n = static_cast<int>(polygon.size());
  std::vector<Eigen::Vector3i> triangles;
  if (n == 3) {
    triangles.emplace_back(0, 1, 2);
    return triangles;
  }
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();
  Eigen::AlignedBox3d box;
  for (int i = 0; i < n; ++i) {
    normal += polygon[i].cross(polygon[(i + 1) % n]);
    box.extend(polygon[i]);
  }
  std::vector<int> remaining(n);
  for (int i = 0; i < n; ++i)
    remaining[i] = i;
  if (normal.norm() > 0.0) {
    // Projected onto (u, v) with u x v along the normal, the outline runs counter-clockwise.
    const Eigen::Vector3d u = normal.unitOrthogonal();
    const Eigen::Vector3d v = normal.normalized().cross(u);
    std::vector<Eigen::Vector2d> flat(n);
    for (int i = 0; i < n; ++i)
      flat[i] = Eigen::Vector2d(polygon[i].dot(u), polygon[i].dot(v));
    const double tolerance = 1e-12 * box.diagonal().squaredNorm();
    const auto cross = [](const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c) {
      return (b - a).x() * (c - a).y() - (b - a).y() * (c - a).x();
    };
    while (remaining.size() > 3) {
      const int m = static_cast<int>(remaining.size());
      bool clipped = false;
      for (int k = 0; k < m && !clipped; ++k) {
        const int previous = remaining[(k + m - 1) % m], current = remaining[k], next = remaining[(k + 1) % m];
        const Eigen::Vector2d &a = flat[previous], &b = flat[current], &c = flat[next];
        if (cross(a, b, c) <= tolerance)
          continue; // reflex or collinear corner: its triangle would leave the outline or have no area
        bool holds_other_vertex = false;
        for (const int other : remaining) {
          if (other == previous || other == current || other == next)
            continue;
          const Eigen::Vector2d& p = flat[other];
          if ((p - a).squaredNorm() <= tolerance || (p - b).squaredNorm() <= tolerance ||
              (p - c).squaredNorm() <= tolerance)
            continue; // a repeated point cannot poke into the ear
          if (cross(a, b, p) >= -tolerance && cross(b, c, p) >= -tolerance && cross(c, a, p) >= -tolerance) {
            holds_other_vertex = true;
            break;
          }
        }
        if (holds_other_vertex)
          continue;
        triangles.emplace_back(previous, current, next);
        remaining.erase(remaining.begin() + k);
        clipped = true;
      }
      if (!clipped)
        break;
    }
  }
  for (std::size_t k = 1; k + 1 < remaining.size(); ++k)
    triangles.emplace_back(remaining[0], remaining[k], remaining[k + 1]);
  return triangles;
}

/** Parses one .cao file; includes recurse through new parsers that share the include stack. */
class CaoFileParser
{
public:
  CaoFileParser(std::string path, std::vector<std::string>& include_stack, CaoBudget& budget)
      : path_(std::move(path))
      , include_stack_(include_stack)
      , budget_(budget)
  {}

  CaoGeometry parse()
  {
    lines_ = readContentLines(path_, number_of_lines_);
    parseHeader();
    CaoGeometry geometry;
    while (cursor_ < lines_.size() && isLoadLine(lines_[cursor_]))
      parseLoad(lines_[cursor_++], geometry);
    parsePoints();
    parseSegments();
    parseFacesFromSegments();
    parseFacesFromPoints();
    parseCylinders();
    parseCircles();
    if (cursor_ < lines_.size())
      fail(lines_[cursor_], "unexpected content " + detail::quoteForMessage(lines_[cursor_].text) +
                                " after the circles section, the last section of a .cao file");
    emitOwnGeometry(geometry);
    if (geometry.triangles.size() > max_cao_triangles)
      throw InputError(path_, 0,
                       "has " + std::to_string(geometry.triangles.size()) + " triangles with its includes, more than " +
                           std::to_string(max_cao_triangles) + " (max_cao_triangles)");
    return geometry;
  }

private:
  /** A section's element count and where it was announced, for messages about missing elements. */
  struct Count
  {
    int value = 0;
    int line = 0;
  };

  [[noreturn]] void fail(const CaoLine& line, const std::string& problem) const
  {
    throw InputError(path_, line.number, problem);
  }

  void parseHeader()
  {
    if (lines_.empty())
      throw InputError(path_, 0, "holds only comments and blank lines; a .cao file starts with the header 'V1'");
    const CaoLine& header = lines_[cursor_++];
    if (header.tokens.size() != 1 || header.tokens[0] != "V1")
      fail(header, "expected the header 'V1' as the first line that is not a comment, found " +
                       detail::quoteForMessage(header.text));
  }

  static bool isLoadLine(const CaoLine& line)
  {
    if (line.text.compare(0, 4, "load") != 0)
      return false;
    const std::size_t after = line.text.find_first_not_of(" \t", 4);
    return after != std::string::npos && line.text[after] == '(';
  }

  /** `load("path"[, t=[x; y; z]][, tu=[rx; ry; rz]])` as ViSP writes it (see loadCaoModel()). */
  void parseLoad(const CaoLine& line, CaoGeometry& geometry)
  {
    const std::string& text = line.text;
    std::size_t at = text.find('(') + 1;
    const auto skip_blanks = [&] {
      while (at < text.size() && isBlank(text[at]))
        ++at;
    };
    skip_blanks();
    if (at >= text.size() || text[at] != '"')
      fail(line, "expected load(\"file.cao\") with the path in double quotes, found " + detail::quoteForMessage(text));
    const std::size_t path_end = text.find('"', at + 1);
    if (path_end == std::string::npos)
      fail(line, "the path in load(\"...\") lacks its closing double quote");
    const std::string included = text.substr(at + 1, path_end - at - 1);
    if (included.empty())
      fail(line, "load(\"\") names no file");
    at = path_end + 1;

    Eigen::Vector3d translation = Eigen::Vector3d::Zero();
    Eigen::Vector3d theta_u = Eigen::Vector3d::Zero();
    bool have_translation = false, have_rotation = false;
    for (;;) {
      skip_blanks();
      if (at < text.size() && text[at] == ')')
        break;
      if (at >= text.size() || text[at] != ',')
        fail(line, "expected ',' or ')' after the path in load(...), found " +
                       detail::quoteForMessage(text.substr(std::min(at, text.size()))));
      ++at;
      skip_blanks();
      const std::size_t key_begin = at;
      while (at < text.size() && std::isalpha(static_cast<unsigned char>(text[at])))
        ++at;
      const std::string key = text.substr(key_begin, at - key_begin);
      skip_blanks();
      if (key.empty() || at >= text.size() || text[at] != '=')
        fail(line, "expected a parameter t=[...] or tu=[...] in load(...), found " +
                       detail::quoteForMessage(text.substr(key_begin)));
      ++at;
      skip_blanks();
      const std::size_t list_end = text.find(']', at);
      if (at >= text.size() || text[at] != '[' || list_end == std::string::npos)
        fail(line, "the value of load() parameter '" + key + "' must be a bracketed list like [0; 0; 0]");
      const std::string list = text.substr(at + 1, list_end - at - 1);
      at = list_end + 1;
      if (key == "t") {
        if (have_translation)
          fail(line, "load() parameter 't' is given twice");
        translation = parseLoadVector(line, key, list, false);
        have_translation = true;
      } else if (key == "tu") {
        if (have_rotation)
          fail(line, "load() parameter 'tu' is given twice");
        theta_u = parseLoadVector(line, key, list, true);
        have_rotation = true;
      } else
        fail(line, "unknown load() parameter '" + key + "' (known: t, the translation, and tu, the theta-u rotation)");
    }
    ++at;
    skip_blanks();
    if (at < text.size())
      fail(line, "unexpected " + detail::quoteForMessage(text.substr(at)) + " after load(...)");

    Eigen::Isometry3d this_from_included = Eigen::Isometry3d::Identity();
    this_from_included.translation() = translation;
    const double angle_rad = theta_u.norm();
    if (angle_rad > 0.0)
      this_from_included.linear() = Eigen::AngleAxisd(angle_rad, theta_u / angle_rad).toRotationMatrix();

    fs::path included_path(included);
    if (included_path.is_relative())
      included_path = fs::path(path_).parent_path() / included_path;
    const std::string included_name = included_path.lexically_normal().string();
    try {
      detail::requireReadableFile(included_name);
    } catch (const InputError& error) {
      fail(line, "cannot load included file " + included_name + ": " + error.problem());
    }
    std::error_code ignored;
    const std::string included_key = fs::weakly_canonical(included_name, ignored).string();
    if (std::find(include_stack_.begin(), include_stack_.end(), included_key) != include_stack_.end()) {
      std::string chain;
      for (const std::string& file : include_stack_)
        chain += file + " -> ";
      fail(line, "include cycle: " + chain + included_key);
    }
    if (include_stack_.size() >= max_cao_include_depth)
      fail(line, "includes nest deeper than " + std::to_string(max_cao_include_depth) +
                     " files (max_cao_include_depth)");
    // Counted before parsing: a diamond of files that each load the next twice is exponential in parses, not in
    // file size, so the triangle cap alone would come too late (22 such levels take 2 minutes).
    if (++budget_.file_loads > max_cao_file_loads)
      fail(line, "load(\"" + included + "\") would be file load number " + std::to_string(budget_.file_loads) +
                     " of this model, more than " + std::to_string(max_cao_file_loads) +
                     " (max_cao_file_loads); do the includes fan out, a file loading another several times at "
                     "every level?");
    include_stack_.push_back(included_key);
    const CaoGeometry included_geometry = CaoFileParser(included_name, include_stack_, budget_).parse();
    include_stack_.pop_back();
    if (geometry.triangles.size() + included_geometry.triangles.size() > max_cao_triangles)
      fail(line, "load(\"" + included + "\") brings the model to " +
                     std::to_string(geometry.triangles.size() + included_geometry.triangles.size()) +
                     " triangles, more than " + std::to_string(max_cao_triangles) + " (max_cao_triangles)");
    geometry.append(included_geometry, this_from_included);
  }

  /** Three numbers separated by ';' or ','; with `angles`, each may be followed by "deg" or "rad" (the default). */
  Eigen::Vector3d parseLoadVector(const CaoLine& line, const std::string& key, const std::string& list,
                                  bool angles) const
  {
    std::vector<std::string> items;
    std::size_t begin = 0;
    for (;;) {
      const std::size_t end = list.find_first_of(";,", begin);
      items.push_back(detail::trimmed(std::string_view(list).substr(begin, end - begin)));
      if (end == std::string::npos)
        break;
      begin = end + 1;
    }
    if (items.size() != 3)
      fail(line,
           "load() parameter '" + key + "' needs 3 values separated by ';', found " + std::to_string(items.size()));
    Eigen::Vector3d vector;
    for (int i = 0; i < 3; ++i) {
      std::string number = items[i];
      double factor = 1.0;
      const auto strip_unit = [&](const std::string& unit) {
        if (number.size() > unit.size() && number.compare(number.size() - unit.size(), unit.size(), unit) == 0) {
          number = detail::trimmed(std::string_view(number).substr(0, number.size() - unit.size()));
          return true;
        }
        return false;
      };
      if (angles) {
        if (strip_unit("deg"))
          factor = EIGEN_PI / 180.0;
        else
          strip_unit("rad");
      }
      if (!detail::parseFiniteDouble(number, vector[i]))
        fail(line, "value " + detail::quoteForMessage(items[i]) + " of load() parameter '" + key + "' is not a number" +
                       (angles ? " (optionally followed by deg or rad)" : ""));
      vector[i] *= factor;
    }
    return vector;
  }

  Count readCount(const std::string& section, bool may_be_missing_at_end)
  {
    if (cursor_ >= lines_.size()) {
      if (may_be_missing_at_end)
        return {};
      throw InputError(path_, number_of_lines_, "file ends before the number of " + section);
    }
    const CaoLine& line = lines_[cursor_++];
    if (line.tokens.size() != 1)
      fail(line, "expected the number of " + section + " alone on a line, found " + detail::quoteForMessage(line.text) +
                     " (is the count of the section before too small?)");
    double value = 0.0;
    if (!detail::parseFiniteDouble(line.tokens[0], value) || value < 0.0 || value != std::floor(value) || value > 1e9)
      fail(line, "expected the number of " + section + " as a non-negative integer, found " +
                     detail::quoteForMessage(line.tokens[0]));
    return {static_cast<int>(value), line.number};
  }

  /** The next element of a section; `what` names it in messages ("point 3 of the 10 announced on line 6"). */
  const CaoLine& readElement(const Count& count, int index, const std::string& element, const std::string& elements,
                             std::string& what)
  {
    what = element + " " + std::to_string(index + 1) + " of the " + std::to_string(count.value) +
           " announced on line " + std::to_string(count.line);
    if (cursor_ >= lines_.size())
      throw InputError(path_, count.line,
                       "announces " + std::to_string(count.value) + " " + elements + " but the file ends after " +
                           std::to_string(index));
    return lines_[cursor_++];
  }

  double parseNumber(const CaoLine& line, std::size_t token, const std::string& what) const
  {
    double value = 0.0;
    if (!detail::parseFiniteDouble(line.tokens[token], value))
      fail(line, detail::quoteForMessage(line.tokens[token]) + " is not a number (" + what + ")");
    return value;
  }

  /** Coordinates end up as float: a value beyond float range would silently become infinite. */
  double parseCoordinate(const CaoLine& line, std::size_t token, const std::string& what) const
  {
    const double value = parseNumber(line, token, what);
    if (std::abs(value) > static_cast<double>(std::numeric_limits<float>::max()))
      fail(line, "coordinate " + detail::quoteForMessage(line.tokens[token]) + " of " + what +
                     " is beyond float range (+-3.4e38); vertices are stored as float");
    return value;
  }

  int parseIndex(const CaoLine& line, std::size_t token, std::size_t size, const std::string& indexed,
                 const std::string& what) const
  {
    double value = 0.0;
    if (!detail::parseFiniteDouble(line.tokens[token], value) || value != std::floor(value))
      fail(line,
           detail::quoteForMessage(line.tokens[token]) + " is not an integer " + indexed + " index (" + what + ")");
    if (value < 0.0 || value >= static_cast<double>(size))
      fail(line, indexed + " index " + line.tokens[token] + " is out of range: the file defines " +
                     std::to_string(size) + " " + indexed + "s" +
                     (size > 0 ? ", indices 0 to " + std::to_string(size - 1) : std::string()) + " (" + what + ")");
    return static_cast<int>(value);
  }

  /** Tokens from `first` on must be key=value attributes (name=..., useLod=...), which we ignore. Anything else
   * hints at a wrong count on the line, so it is an error rather than silently dropped. */
  void requireOnlyAttributes(const CaoLine& line, std::size_t first, const std::string& what) const
  {
    if (first >= line.tokens.size())
      return;
    const bool is_attribute = line.tokens[first].find('=') != std::string::npos ||
                              (first + 1 < line.tokens.size() && line.tokens[first + 1].front() == '=');
    if (!is_attribute)
      fail(line, "unexpected " + detail::quoteForMessage(line.tokens[first]) + " after the values of " + what +
                     "; only key=value attributes may follow");
  }

  void parsePoints()
  {
    const Count count = readCount("points", false);
    std::string what;
    for (int i = 0; i < count.value; ++i) {
      const CaoLine& line = readElement(count, i, "point", "points", what);
      if (line.tokens.size() != 3)
        fail(line, "expected the 3 coordinates 'x y z' of " + what + ", found " + detail::quoteForMessage(line.text));
      points_.emplace_back(parseCoordinate(line, 0, what), parseCoordinate(line, 1, what),
                           parseCoordinate(line, 2, what));
    }
    vertex_of_point_.assign(points_.size(), -1);
  }

  void parseSegments()
  {
    const Count count = readCount("segments", false);
    std::string what;
    for (int i = 0; i < count.value; ++i) {
      const CaoLine& line = readElement(count, i, "segment", "segments", what);
      if (line.tokens.size() < 2)
        fail(line, "expected the 2 point indices 'i j' of " + what + ", found " + detail::quoteForMessage(line.text));
      segments_.push_back(
          {parseIndex(line, 0, points_.size(), "point", what), parseIndex(line, 1, points_.size(), "point", what)});
      requireOnlyAttributes(line, 2, what);
    }
  }

  /** Reads `n i1 ... in` and the attributes after it. */
  std::vector<int> parseIndexList(const CaoLine& line, std::size_t size, const std::string& indexed,
                                  const std::string& what) const
  {
    double n = 0.0;
    if (!detail::parseFiniteDouble(line.tokens[0], n) || n != std::floor(n))
      fail(line,
           "expected the number of " + indexed + "s of " + what + ", found " + detail::quoteForMessage(line.tokens[0]));
    if (n < 3.0)
      fail(line, "a face needs at least 3 " + indexed + "s, " + what + " has " + line.tokens[0]);
    const std::size_t count = static_cast<std::size_t>(n);
    if (line.tokens.size() < count + 1)
      fail(line, what + " announces " + line.tokens[0] + " " + indexed + "s but lists " +
                     std::to_string(line.tokens.size() - 1));
    std::vector<int> indices;
    for (std::size_t k = 1; k <= count; ++k)
      indices.push_back(parseIndex(line, k, size, indexed, what));
    requireOnlyAttributes(line, count + 1, what);
    return indices;
  }

  void parseFacesFromSegments()
  {
    const Count count = readCount("faces from segments", false);
    std::string what;
    for (int i = 0; i < count.value; ++i) {
      const CaoLine& line = readElement(count, i, "face from segments", "faces from segments", what);
      const std::vector<int> segment_indices = parseIndexList(line, segments_.size(), "segment", what);
      addFace(chainSegments(line, segment_indices, what));
    }
  }

  /** Orders the face's segments into a loop of points, starting with the first segment as written. */
  std::vector<int> chainSegments(const CaoLine& line, const std::vector<int>& segment_indices,
                                 const std::string& what) const
  {
    const std::size_t n = segment_indices.size();
    std::vector<bool> used(n, false);
    const std::array<int, 2>& first = segments_[segment_indices[0]];
    std::vector<int> loop = {first[0], first[1]};
    used[0] = true;
    if (first[0] == first[1])
      fail(line, "segment " + std::to_string(segment_indices[0]) + " of " + what + " joins point " +
                     std::to_string(first[0]) + " to itself");
    for (std::size_t step = 1; step < n; ++step) {
      const int end = loop.back();
      int next_point = -1;
      for (std::size_t k = 0; k < n && next_point < 0; ++k) {
        if (used[k])
          continue;
        const std::array<int, 2>& segment = segments_[segment_indices[k]];
        if (segment[0] == end || segment[1] == end) {
          used[k] = true;
          next_point = segment[0] == end ? segment[1] : segment[0];
        }
      }
      if (next_point < 0)
        fail(line, "the segments of " + what +
                       " do not form a closed loop: none of the remaining ones continues "
                       "from point " +
                       std::to_string(end));
      const bool last = step + 1 == n;
      if (last && next_point != loop.front())
        fail(line, "the segments of " + what + " do not close: the last one ends at point " +
                       std::to_string(next_point) + ", not at the starting point " + std::to_string(loop.front()));
      if (!last) {
        if (std::find(loop.begin(), loop.end(), next_point) != loop.end())
          fail(line, "the segments of " + what + " return to point " + std::to_string(next_point) +
                         " before using them all; a face must be one simple loop");
        loop.push_back(next_point);
      }
    }
    return loop;
  }

  void parseFacesFromPoints()
  {
    const Count count = readCount("faces from points", false);
    std::string what;
    for (int i = 0; i < count.value; ++i) {
      const CaoLine& line = readElement(count, i, "face from points", "faces from points", what);
      addFace(parseIndexList(line, points_.size(), "point", what));
    }
  }

  void parseCylinders()
  {
    const Count count = readCount("cylinders", true);
    std::string what;
    for (int i = 0; i < count.value; ++i) {
      const CaoLine& line = readElement(count, i, "cylinder", "cylinders", what);
      if (line.tokens.size() < 3)
        fail(line, "expected 'p1 p2 radius' of " + what + ", found " + detail::quoteForMessage(line.text));
      const Eigen::Vector3d& start = points_[parseIndex(line, 0, points_.size(), "point", what)];
      const Eigen::Vector3d& end = points_[parseIndex(line, 1, points_.size(), "point", what)];
      const double radius = parseNumber(line, 2, what);
      requireOnlyAttributes(line, 3, what);
      if (radius <= 0.0)
        fail(line, "the radius of " + what + " must be positive, found " + line.tokens[2]);
      const Eigen::Vector3d axis = end - start;
      if (axis.norm() <= 0.0)
        fail(line, "the two axis points of " + what + " coincide");
      addCylinder(start, end, radius);
    }
  }

  void parseCircles()
  {
    const Count count = readCount("circles", true);
    std::string what;
    for (int i = 0; i < count.value; ++i) {
      const CaoLine& line = readElement(count, i, "circle", "circles", what);
      if (line.tokens.size() < 4)
        fail(line, "expected 'radius centre p1 p2' of " + what + ", found " + detail::quoteForMessage(line.text));
      const double radius = parseNumber(line, 0, what);
      const Eigen::Vector3d& centre = points_[parseIndex(line, 1, points_.size(), "point", what)];
      const Eigen::Vector3d& in_plane_1 = points_[parseIndex(line, 2, points_.size(), "point", what)];
      const Eigen::Vector3d& in_plane_2 = points_[parseIndex(line, 3, points_.size(), "point", what)];
      requireOnlyAttributes(line, 4, what);
      if (radius <= 0.0)
        fail(line, "the radius of " + what + " must be positive, found " + line.tokens[0]);
      const Eigen::Vector3d normal = (in_plane_1 - centre).cross(in_plane_2 - centre);
      if (normal.norm() <= 1e-12 * (in_plane_1 - centre).norm() * (in_plane_2 - centre).norm() || normal.norm() <= 0.0)
        fail(line, "the centre and the two plane points of " + what + " lie on one line, so they fix no plane");
      addCircle(centre, (in_plane_1 - centre).normalized(), normal.normalized(), radius);
    }
  }

  void addFace(const std::vector<int>& point_indices)
  {
    std::vector<Eigen::Vector3d> polygon;
    for (const int index : point_indices)
      polygon.push_back(points_[index]);
    for (const Eigen::Vector3i& corner : triangulatePolygon(polygon))
      own_triangles_.emplace_back(vertexOfPoint(point_indices[corner[0]]), vertexOfPoint(point_indices[corner[1]]),
                                  vertexOfPoint(point_indices[corner[2]]));
  }

  /** The side surface, facing away from the axis. */
  void addCylinder(const Eigen::Vector3d& start, const Eigen::Vector3d& end, double radius)
  {
    const Eigen::Vector3d w = (end - start).normalized();
    const Eigen::Vector3d u = w.unitOrthogonal();
    const Eigen::Vector3d v = w.cross(u);
    const int first = static_cast<int>(own_vertices_.size());
    for (int k = 0; k < kSegmentsPerCircle; ++k) {
      const double angle_rad = 2.0 * EIGEN_PI * k / kSegmentsPerCircle;
      const Eigen::Vector3d radial = radius * (std::cos(angle_rad) * u + std::sin(angle_rad) * v);
      own_vertices_.push_back(start + radial);
      own_vertices_.push_back(end + radial);
    }
    for (int k = 0; k < kSegmentsPerCircle; ++k) {
      const int bottom = first + 2 * k, top = bottom + 1;
      const int next_bottom = first + 2 * ((k + 1) % kSegmentsPerCircle), next_top = next_bottom + 1;
      own_triangles_.emplace_back(bottom, next_bottom, next_top);
      own_triangles_.emplace_back(bottom, next_top, top);
    }
  }

  /** A disc facing along `normal`; `u` is a unit vector in its plane. */
  void addCircle(const Eigen::Vector3d& centre, const Eigen::Vector3d& u, const Eigen::Vector3d& normal, double radius)
  {
    const Eigen::Vector3d v = normal.cross(u);
    const int centre_vertex = static_cast<int>(own_vertices_.size());
    own_vertices_.push_back(centre);
    for (int k = 0; k < kSegmentsPerCircle; ++k) {
      const double angle_rad = 2.0 * EIGEN_PI * k / kSegmentsPerCircle;
      own_vertices_.push_back(centre + radius * (std::cos(angle_rad) * u + std::sin(angle_rad) * v));
    }
    for (int k = 0; k < kSegmentsPerCircle; ++k)
      own_triangles_.emplace_back(centre_vertex, centre_vertex + 1 + k,
                                  centre_vertex + 1 + (k + 1) % kSegmentsPerCircle);
  }

  /** Points enter the mesh only when a face uses them, so that edge-only points do not widen the bounds. */
  int vertexOfPoint(int point_index)
  {
    if (vertex_of_point_[point_index] < 0) {
      vertex_of_point_[point_index] = static_cast<int>(own_vertices_.size());
      own_vertices_.push_back(points_[point_index]);
    }
    return vertex_of_point_[point_index];
  }

  void emitOwnGeometry(CaoGeometry& geometry) const
  {
    CaoGeometry own;
    own.vertices = own_vertices_;
    own.triangles = own_triangles_;
    geometry.append(own, Eigen::Isometry3d::Identity());
  }

  std::string path_;
  std::vector<std::string>& include_stack_;
  CaoBudget& budget_;
  std::vector<CaoLine> lines_;
  int number_of_lines_ = 0;
  std::size_t cursor_ = 0;
  std::vector<Eigen::Vector3d> points_;
  std::vector<std::array<int, 2>> segments_;
  std::vector<int> vertex_of_point_;
  std::vector<Eigen::Vector3d> own_vertices_;
  std::vector<Eigen::Vector3i> own_triangles_;
};

} // namespace

TriangleMesh
loadCaoModel(const std::string& path, double unit_scale_m_per_unit)
{
  detail::requireValidUnitScale(path, unit_scale_m_per_unit);
  detail::requireReadableFile(path);
  std::error_code ignored;
  std::vector<std::string> include_stack = {fs::weakly_canonical(path, ignored).string()};
  CaoBudget budget;
  const CaoGeometry geometry = CaoFileParser(path, include_stack, budget).parse();
  if (geometry.triangles.empty())
    throw InputError(path, 0,
                     "contains no triangles: no faces, cylinders or circles, in the file or the files it loads");
  TriangleMesh mesh;
  mesh.vertices_model_m.reserve(geometry.vertices.size());
  for (const Eigen::Vector3d& vertex : geometry.vertices) {
    const Eigen::Vector3f vertex_m = (unit_scale_m_per_unit * vertex).cast<float>();
    // Each coordinate is within float range as read, but the unit scale and the load() placements may push it out.
    if (!vertex_m.allFinite())
      throw InputError(path, 0,
                       "vertex " + std::to_string(mesh.vertices_model_m.size()) +
                           " lies beyond float range (+-3.4e38 m) after the unit scale and the load() placements");
    mesh.vertices_model_m.push_back(vertex_m);
  }
  mesh.triangles = geometry.triangles;
  return mesh;
}

} // namespace cad_tracking
} // namespace pcl
