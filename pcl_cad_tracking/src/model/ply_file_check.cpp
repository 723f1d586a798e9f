// PLY: the header and the whole body verified against it before VTK's PLY reader sees the file.

#include "cao_reader.h"
#include "model_file_checks.h"

#include "../common/text_parsing.h"

#include <pcl/cad_tracking/common/input_error.h>
#include <pcl/cad_tracking/model/cad_model_io.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <system_error>
#include <vector>

namespace pcl {
namespace cad_tracking {
namespace detail {

namespace {

/** Reads a file in large blocks while tracking the byte offset, for the structural checks below. */
class ByteReader
{
public:
  ByteReader(std::ifstream& stream, std::uintmax_t offset, std::uintmax_t size)
      : stream_(stream)
      , offset_(offset)
      , size_(size)
  {}

  std::uintmax_t remaining() const
  {
    return size_ - offset_;
  }

  std::uintmax_t offset() const
  {
    return offset_;
  }

  bool skip(std::uintmax_t bytes)
  {
    if (bytes > remaining())
      return false;
    offset_ += bytes;
    buffer_begin_ = buffer_end_ = 0; // the next read refills
    stream_.seekg(static_cast<std::streamoff>(offset_));
    return true;
  }

  bool read(unsigned char* bytes, std::size_t count)
  {
    if (count > remaining())
      return false;
    for (std::size_t i = 0; i < count; ++i) {
      if (buffer_begin_ == buffer_end_) {
        stream_.read(reinterpret_cast<char*>(buffer_.data()), static_cast<std::streamsize>(buffer_.size()));
        buffer_begin_ = 0;
        buffer_end_ = static_cast<std::size_t>(stream_.gcount());
        stream_.clear();
        if (buffer_end_ == 0)
          return false;
      }
      bytes[i] = buffer_[buffer_begin_++];
    }
    offset_ += count;
    return true;
  }

private:
  std::ifstream& stream_;
  std::uintmax_t offset_;
  std::uintmax_t size_;
  std::array<unsigned char, 1 << 16> buffer_{};
  std::size_t buffer_begin_ = 0;
  std::size_t buffer_end_ = 0;
};

struct PlyProperty
{
  std::string name;
  bool is_list = false;
  int count_bytes = 0; // size of a list's length field
  bool count_is_signed = false;
  int value_bytes = 0; // size of a scalar, or of one list item
  bool value_is_integer = false;
  bool value_is_signed = false;
  bool is_point_ids = false; // the face element's vertex_indices: checked against the vertex count
};

struct PlyElement
{
  std::string name;
  std::uintmax_t count = 0;
  std::vector<PlyProperty> properties;
};

/** Bytes of a PLY scalar type, 0 for an unknown name; `is_integer` tells whether it may be a list length. */
int
plyTypeBytes(const std::string& type, bool& is_integer, bool& is_signed)
{
  is_integer = true;
  is_signed =
      type == "char" || type == "int8" || type == "short" || type == "int16" || type == "int" || type == "int32";
  if (type == "char" || type == "uchar" || type == "int8" || type == "uint8")
    return 1;
  if (type == "short" || type == "ushort" || type == "int16" || type == "uint16")
    return 2;
  if (type == "int" || type == "uint" || type == "int32" || type == "uint32")
    return 4;
  is_integer = false;
  is_signed = true;
  if (type == "float" || type == "float32")
    return 4;
  if (type == "double" || type == "float64")
    return 8;
  return 0;
}

/** Decodes an integer of `bytes` bytes (1, 2 or 4) in file byte order. */
std::int64_t
decodePlyInteger(std::array<unsigned char, 8> raw, int bytes, bool is_signed, bool swap)
{
  if (swap)
    std::reverse(raw.begin(), raw.begin() + bytes);
  if (bytes == 1)
    return is_signed ? static_cast<std::int8_t>(raw[0]) : raw[0];
  if (bytes == 2) {
    std::uint16_t value = 0;
    std::memcpy(&value, raw.data(), 2);
    return is_signed ? static_cast<std::int16_t>(value) : value;
  }
  std::uint32_t value = 0;
  std::memcpy(&value, raw.data(), 4);
  return is_signed ? static_cast<std::int64_t>(static_cast<std::int32_t>(value)) : value;
}

} // namespace

CadModelFileCheck
checkPlyFile(const std::string& path)
{
  std::ifstream stream(path, std::ios::binary);
  std::string line;
  int line_number = 0;
  const auto read_line = [&] {
    if (!std::getline(stream, line))
      return false;
    ++line_number;
    if (!line.empty() && line.back() == '\r')
      line.pop_back();
    if (line.size() > max_ply_ascii_line_bytes)
      throw InputError(path, line_number,
                       "line of " + std::to_string(line.size()) + " bytes, longer than the " +
                           std::to_string(max_ply_ascii_line_bytes) +
                           " (max_ply_ascii_line_bytes) that VTK's PLY reader can read as one line");
    return true;
  };
  const auto next_line = [&] {
    if (!read_line())
      throw InputError(path, line_number, "the PLY header has no 'end_header' line (truncated?)");
    return detail::splitWords(line);
  };
  if (next_line() != std::vector<std::string>{"ply"})
    throw InputError(path, 1, "not a PLY file: the first line must be 'ply'");

  enum class Format { unknown, ascii, little_endian, big_endian } format = Format::unknown;
  std::vector<PlyElement> elements;
  for (;;) {
    const std::vector<std::string> words = next_line();
    if (words.empty() || words[0] == "comment" || words[0] == "obj_info")
      continue;
    if (words[0] == "end_header")
      break;
    if (words[0] == "format" && words.size() == 3) {
      format = words[1] == "ascii"                  ? Format::ascii
               : words[1] == "binary_little_endian" ? Format::little_endian
               : words[1] == "binary_big_endian"    ? Format::big_endian
                                                    : Format::unknown;
      if (format == Format::unknown)
        throw InputError(path, line_number, "unknown PLY format '" + words[1] + "'");
    } else if (words[0] == "element" && words.size() == 3) {
      double count = 0.0;
      if (!detail::parseFiniteDouble(words[2], count) || count < 0.0 || count != std::floor(count))
        throw InputError(path, line_number,
                         "the count of PLY element '" + words[1] + "' is not a non-negative integer");
      const double cap = static_cast<double>(words[1] == "vertex" ? max_cad_model_points : max_cad_model_cells);
      if (count > cap)
        throw InputError(path, line_number,
                         "PLY element '" + words[1] + "' announces " + words[2] + " entries, more than " +
                             std::to_string(static_cast<std::uint64_t>(cap)) +
                             (words[1] == "vertex" ? " (max_cad_model_points)" : " (max_cad_model_cells)"));
      elements.push_back({words[1], static_cast<std::uintmax_t>(count), {}});
    } else if (words[0] == "property" && !elements.empty() &&
               (words.size() == 3 || (words.size() == 5 && words[1] == "list"))) {
      // "property list uchar" has the three words of a scalar property: a list needs five.
      if (words[1] == "list" && words.size() != 5)
        throw InputError(path, line_number,
                         "PLY list property needs 'property list COUNT_TYPE VALUE_TYPE NAME', got " +
                             detail::quoteForMessage(line));
      PlyProperty property;
      if (words[1] == "list") {
        bool is_integer = false;
        property.is_list = true;
        property.name = words[4];
        property.count_bytes = plyTypeBytes(words[2], is_integer, property.count_is_signed);
        if (property.count_bytes == 0 || !is_integer)
          throw InputError(path, line_number, "PLY list length type '" + words[2] + "' is not an integer type");
        property.value_bytes = plyTypeBytes(words[3], property.value_is_integer, property.value_is_signed);
      } else {
        property.name = words[2];
        property.value_bytes = plyTypeBytes(words[1], property.value_is_integer, property.value_is_signed);
      }
      if (property.value_bytes == 0)
        throw InputError(path, line_number, "unknown PLY property type in " + detail::quoteForMessage(line));
      property.is_point_ids = elements.back().name == "face" && property.name == "vertex_indices";
      if (property.is_point_ids && (!property.is_list || !property.value_is_integer))
        throw InputError(path, line_number, "the 'vertex_indices' of PLY faces must be a list of integers");
      elements.back().properties.push_back(property);
    } else
      throw InputError(path, line_number, "unexpected PLY header line " + detail::quoteForMessage(line));
  }
  if (format == Format::unknown)
    throw InputError(path, 0, "the PLY header has no 'format' line");
  // VTK's PLY reader looks the 'vertex' element up without checking that it exists.
  const auto vertex_element = std::find_if(elements.begin(), elements.end(),
                                           [](const PlyElement& element) { return element.name == "vertex"; });
  if (vertex_element == elements.end())
    throw InputError(path, 0, "the PLY header has no 'vertex' element, which VTK's PLY reader needs");
  const auto face_element =
      std::find_if(elements.begin(), elements.end(), [](const PlyElement& element) { return element.name == "face"; });
  if (vertex_element->count == 0 && face_element != elements.end() && face_element->count > 0)
    throw InputError(path, 0,
                     "the PLY header announces " + std::to_string(face_element->count) +
                         " faces but no vertices (element vertex 0)");
  std::uintmax_t num_points = 0;
  for (const PlyElement& element : elements) {
    const auto has = [&element](const std::string& name) {
      return std::any_of(element.properties.begin(), element.properties.end(),
                         [&name](const PlyProperty& property) { return property.name == name; });
    };
    if (element.name == "vertex") {
      num_points = element.count;
      if (element.count > 0 && !(has("x") && has("y") && has("z")))
        throw InputError(path, 0, "the PLY 'vertex' element lacks an 'x', 'y' or 'z' property");
    }
    if (element.name == "face" && element.count > 0 && !has("vertex_indices"))
      throw InputError(path, 0,
                       "the PLY 'face' element has no 'vertex_indices' list, which VTK's PLY reader needs (a "
                       "corrupt header?)");
  }
  const auto bad_point_id = [&](const PlyElement& element, std::uintmax_t entry, std::int64_t id, int at_line,
                                const std::string& where) {
    return InputError(path, at_line,
                      "'" + element.name + "' element " + std::to_string(entry + 1) + " uses vertex " +
                          std::to_string(id) + where + ", but the file has " + std::to_string(num_points) +
                          " vertices (indices 0 to " + std::to_string(static_cast<std::int64_t>(num_points) - 1) + ")");
  };

  const auto truncated = [&](const PlyElement& element, std::uintmax_t entry) {
    return InputError(path, 0,
                      "truncated: the header announces " + std::to_string(element.count) + " '" + element.name +
                          "' elements but the data ends within element " + std::to_string(entry + 1));
  };
  if (format == Format::ascii) {
    // One element per line, as VTK's reader takes them: a line with fewer values than the element needs would make
    // it read past the values it has.
    for (const PlyElement& element : elements)
      for (std::uintmax_t entry = 0; entry < element.count; ++entry) {
        if (!read_line())
          throw truncated(element, entry);
        const std::vector<std::string> words = detail::splitWords(line);
        std::size_t next = 0;
        const auto missing = [&] {
          return InputError(path, line_number,
                            "'" + element.name + "' element " + std::to_string(entry + 1) + " has " +
                                std::to_string(words.size()) +
                                " values on its line, fewer than the header's properties need (PLY ASCII holds "
                                "one element per line)");
        };
        for (const PlyProperty& property : element.properties) {
          std::uintmax_t values = 1;
          if (property.is_list) {
            if (next >= words.size())
              throw missing();
            const std::string& token = words[next++];
            double length = 0.0;
            if (!detail::parseFiniteDouble(token, length) || length < 0.0 || length != std::floor(length))
              throw InputError(path, line_number,
                               "PLY list length " + detail::quoteForMessage(token) + " in '" + element.name +
                                   "' element " + std::to_string(entry + 1) + " is not a non-negative integer");
            values = static_cast<std::uintmax_t>(length);
          }
          for (std::uintmax_t value = 0; value < values; ++value) {
            if (next >= words.size())
              throw missing();
            const std::string& token = words[next++];
            double number = 0.0;
            if (!detail::parseFiniteDouble(token, number))
              throw InputError(path, line_number,
                               detail::quoteForMessage(token) + " in '" + element.name + "' element " +
                                   std::to_string(entry + 1) + " is not a number");
            if (property.is_point_ids &&
                (number < 0.0 || number >= static_cast<double>(num_points) || number != std::floor(number)))
              throw bad_point_id(element, entry, static_cast<std::int64_t>(number), line_number, "");
          }
        }
      }
    // VTK's ASCII reader crashes on a last line without its line end; loadCadModel() then adds it.
    CadModelFileCheck check;
    std::error_code error;
    const std::uintmax_t size_bytes = std::filesystem::file_size(path, error);
    std::ifstream tail(path, std::ios::binary);
    char last = '\n';
    if (!error && size_bytes > 0 && tail.seekg(static_cast<std::streamoff>(size_bytes - 1)) && tail.get(last))
      check.ascii_without_final_line_end = last != '\n';
    return check;
  }

  std::error_code error;
  const std::uintmax_t size_bytes = std::filesystem::file_size(path, error);
  const std::streamoff data_begin = stream.tellg();
  if (error || data_begin < 0)
    throw InputError(path, 0, "the PLY data cannot be located");
  ByteReader data(stream, static_cast<std::uintmax_t>(data_begin), size_bytes);
  const bool swap = format == Format::big_endian;
  for (const PlyElement& element : elements) {
    const bool has_lists = std::any_of(element.properties.begin(), element.properties.end(),
                                       [](const PlyProperty& property) { return property.is_list; });
    if (!has_lists) {
      std::uintmax_t entry_bytes = 0;
      for (const PlyProperty& property : element.properties)
        entry_bytes += static_cast<std::uintmax_t>(property.value_bytes);
      if (entry_bytes > 0 && element.count > data.remaining() / entry_bytes)
        throw truncated(element, data.remaining() / entry_bytes);
      data.skip(entry_bytes * element.count);
      continue;
    }
    for (std::uintmax_t entry = 0; entry < element.count; ++entry)
      for (const PlyProperty& property : element.properties) {
        if (!property.is_list) {
          if (!data.skip(static_cast<std::uintmax_t>(property.value_bytes)))
            throw truncated(element, entry);
          continue;
        }
        std::array<unsigned char, 8> raw{};
        if (!data.read(raw.data(), static_cast<std::size_t>(property.count_bytes)))
          throw truncated(element, entry);
        const std::int64_t length = decodePlyInteger(raw, property.count_bytes, property.count_is_signed, swap);
        if (length < 0)
          throw InputError(path, 0,
                           "negative list length in '" + element.name + "' element " + std::to_string(entry + 1));
        if (!property.is_point_ids) {
          if (!data.skip(static_cast<std::uintmax_t>(length) * static_cast<std::uintmax_t>(property.value_bytes)))
            throw truncated(element, entry);
          continue;
        }
        for (std::int64_t k = 0; k < length; ++k) {
          const std::uintmax_t offset = data.offset();
          if (!data.read(raw.data(), static_cast<std::size_t>(property.value_bytes)))
            throw truncated(element, entry);
          const std::int64_t id = decodePlyInteger(raw, property.value_bytes, property.value_is_signed, swap);
          if (id < 0 || static_cast<std::uintmax_t>(id) >= num_points)
            throw bad_point_id(element, entry, id, 0, " at byte offset " + std::to_string(offset));
        }
      }
  }
  return {};
}

} // namespace detail
} // namespace cad_tracking
} // namespace pcl
