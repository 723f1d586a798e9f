#include "stl_reader.h"

#include "../common/text_parsing.h"
#include "cao_reader.h"
#include <pcl/cad_tracking/common/input_error.h>
#include <pcl/cad_tracking/model/cad_model_io.h>

#include <array>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <iterator>
#include <unordered_map>

namespace pcl {
namespace cad_tracking {
namespace detail {
namespace {

constexpr std::size_t kBinaryHeaderBytes = 84;
constexpr std::size_t kBinaryTriangleBytes = 50;

/** Merges identical vertices (bit-identical floats after scaling) and collects the triangles. */
class MeshBuilder
{
public:
  MeshBuilder(const std::string& path, double unit_scale_m_per_unit)
      : path_(path)
      , scale_(unit_scale_m_per_unit)
  {}

  /** `where` names the triangle in an error message ("line 12", "triangle 7"). */
  void addTriangle(const std::array<std::array<double, 3>, 3>& corners, const std::string& where)
  {
    if (triangles_seen_ >= max_cad_model_cells)
      throw InputError(path_, 0,
                       "holds more than " + std::to_string(max_cad_model_cells) + " triangles (max_cad_model_cells)");
    ++triangles_seen_;
    std::array<int, 3> ids{};
    for (int k = 0; k < 3; ++k) {
      Eigen::Vector3f point_m;
      for (int axis = 0; axis < 3; ++axis) {
        const double value_m = scale_ * corners[k][axis];
        point_m[axis] = static_cast<float>(value_m);
        if (!std::isfinite(point_m[axis]))
          throw InputError(path_, 0, where + ": a vertex coordinate is not a finite number in metres");
      }
      ids[k] = vertexId(point_m);
    }
    if (ids[0] != ids[1] && ids[1] != ids[2] && ids[0] != ids[2])
      mesh_.triangles.emplace_back(ids[0], ids[1], ids[2]);
  }

  TriangleMesh finish()
  {
    if (mesh_.triangles.empty())
      throw InputError(path_, 0,
                       triangles_seen_ == 0 ? "contains no triangles"
                                            : "contains no triangles with three distinct vertices (" +
                                                  std::to_string(triangles_seen_) + " degenerate)");
    return std::move(mesh_);
  }

private:
  struct Key
  {
    std::array<std::uint32_t, 3> bits;
    bool operator==(const Key& other) const
    {
      return bits == other.bits;
    }
  };
  struct KeyHash
  {
    std::size_t operator()(const Key& key) const
    {
      return (static_cast<std::size_t>(key.bits[0]) * 73856093u) ^ (static_cast<std::size_t>(key.bits[1]) * 19349663u) ^
             (static_cast<std::size_t>(key.bits[2]) * 83492791u);
    }
  };

  int vertexId(const Eigen::Vector3f& point_m)
  {
    Key key;
    for (int axis = 0; axis < 3; ++axis) {
      const float value = point_m[axis] == 0.0f ? 0.0f : point_m[axis]; // -0 and +0 are one vertex
      std::memcpy(&key.bits[axis], &value, sizeof(float));
    }
    const auto [found, inserted] = ids_.emplace(key, static_cast<int>(mesh_.vertices_model_m.size()));
    if (inserted)
      mesh_.vertices_model_m.push_back(point_m);
    return found->second;
  }

  const std::string& path_;
  double scale_;
  TriangleMesh mesh_;
  std::unordered_map<Key, int, KeyHash> ids_;
  std::uintmax_t triangles_seen_ = 0;
};

TriangleMesh
readBinary(const std::string& path, const std::string& bytes, std::uint32_t count, double unit_scale_m_per_unit)
{
  MeshBuilder builder(path, unit_scale_m_per_unit);
  for (std::uint32_t t = 0; t < count; ++t) {
    // Normal (3 floats), three vertices (9 floats), a 2-byte attribute; little-endian by the format, as on every
    // supported host.
    const char* record = bytes.data() + kBinaryHeaderBytes + kBinaryTriangleBytes * t;
    std::array<std::array<double, 3>, 3> corners{};
    for (int k = 0; k < 3; ++k)
      for (int axis = 0; axis < 3; ++axis) {
        float value = 0.0f;
        std::memcpy(&value, record + 12 + 12 * k + 4 * axis, sizeof(float));
        corners[k][axis] = value;
      }
    builder.addTriangle(corners, "binary triangle " + std::to_string(t));
  }
  return builder.finish();
}

/** Words of an ASCII STL with their line numbers. */
class Words
{
public:
  Words(const std::string& path, const std::string& text)
      : path_(path)
      , text_(text)
  {}

  bool atEnd()
  {
    skipSpace();
    return position_ >= text_.size();
  }

  /** The next word (empty at the end of the file). */
  std::string next()
  {
    skipSpace();
    const std::size_t start = position_;
    while (position_ < text_.size() && !std::isspace(static_cast<unsigned char>(text_[position_])))
      ++position_;
    return text_.substr(start, position_ - start);
  }

  void expect(const char* wanted)
  {
    const std::string word = next();
    if (word != wanted)
      fail("expected '" + std::string(wanted) + "', got " +
           (word.empty() ? std::string("the end of the file") : quoteForMessage(word)));
  }

  double number(const char* what)
  {
    const std::string word = next();
    double value = 0.0;
    if (word.empty())
      fail(std::string(what) + " expected, got the end of the file (truncated?)");
    if (!parseFiniteDouble(word, value))
      fail(std::string(what) + " " + quoteForMessage(word) + " is not a finite number");
    return value;
  }

  /** The rest of the current line (a solid's name). */
  void skipLine()
  {
    while (position_ < text_.size() && text_[position_] != '\n')
      ++position_;
  }

  int line() const
  {
    return line_;
  }

  [[noreturn]] void fail(const std::string& problem) const
  {
    throw InputError(path_, line_, "ASCII STL: " + problem);
  }

private:
  void skipSpace()
  {
    while (position_ < text_.size() && std::isspace(static_cast<unsigned char>(text_[position_]))) {
      if (text_[position_] == '\n')
        ++line_;
      ++position_;
    }
  }

  const std::string& path_;
  const std::string& text_;
  std::size_t position_ = 0;
  int line_ = 1;
};

TriangleMesh
readAscii(const std::string& path, const std::string& text, double unit_scale_m_per_unit)
{
  MeshBuilder builder(path, unit_scale_m_per_unit);
  Words words(path, text);
  while (!words.atEnd()) {
    words.expect("solid");
    words.skipLine();
    for (;;) {
      const std::string word = words.next();
      if (word == "endsolid") {
        words.skipLine();
        break;
      }
      if (word != "facet")
        words.fail("expected 'facet' or 'endsolid', got " +
                   (word.empty() ? std::string("the end of the file (truncated?)") : quoteForMessage(word)));
      const int facet_line = words.line();
      words.expect("normal");
      for (int axis = 0; axis < 3; ++axis)
        words.number("normal component");
      words.expect("outer");
      words.expect("loop");
      std::array<std::array<double, 3>, 3> corners{};
      for (int k = 0; k < 3; ++k) {
        words.expect("vertex");
        for (int axis = 0; axis < 3; ++axis)
          corners[k][axis] = words.number("vertex coordinate");
      }
      const std::string after = words.next();
      if (after == "vertex")
        words.fail("a facet with more than three vertices (STL facets are triangles)");
      if (after != "endloop")
        words.fail("expected 'endloop', got " +
                   (after.empty() ? std::string("the end of the file") : quoteForMessage(after)));
      words.expect("endfacet");
      builder.addTriangle(corners, "line " + std::to_string(facet_line));
    }
  }
  return builder.finish();
}

} // namespace

TriangleMesh
readStl(const std::string& path, double unit_scale_m_per_unit)
{
  std::ifstream stream(path, std::ios::binary);
  if (!stream)
    throw InputError(path, 0, "cannot be opened for reading");
  // requireReadableFile() has capped the size (max_cad_model_file_bytes).
  const std::string bytes((std::istreambuf_iterator<char>(stream)), std::istreambuf_iterator<char>());
  if (bytes.size() >= kBinaryHeaderBytes) {
    std::uint32_t count = 0;
    std::memcpy(&count, bytes.data() + 80, sizeof(count));
    if (bytes.size() == kBinaryHeaderBytes + kBinaryTriangleBytes * static_cast<std::uintmax_t>(count))
      return readBinary(path, bytes, count, unit_scale_m_per_unit);
  }
  std::size_t first = 0;
  while (first < bytes.size() && std::isspace(static_cast<unsigned char>(bytes[first])))
    ++first;
  if (bytes.compare(first, 5, "solid") == 0)
    return readAscii(path, bytes, unit_scale_m_per_unit);
  if (bytes.size() < kBinaryHeaderBytes)
    throw InputError(path, 0,
                     "neither an ASCII STL (starting with 'solid') nor a binary STL (" + std::to_string(bytes.size()) +
                         " bytes, shorter than the 84-byte header)");
  std::uint32_t count = 0;
  std::memcpy(&count, bytes.data() + 80, sizeof(count));
  throw InputError(path, 0,
                   "neither an ASCII STL (starting with 'solid') nor a complete binary STL: the header announces " +
                       std::to_string(count) + " triangles, which take 84 + 50 * " + std::to_string(count) + " = " +
                       std::to_string(kBinaryHeaderBytes + kBinaryTriangleBytes * static_cast<std::uintmax_t>(count)) +
                       " bytes, but the file has " + std::to_string(bytes.size()) + " (truncated?)");
}

} // namespace detail
} // namespace cad_tracking
} // namespace pcl
