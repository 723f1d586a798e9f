// Loading of CAD models through VTK's readers, composite models and the command-line part syntax.

#include "cao_reader.h"
#include "stl_reader.h"

#include "../common/isolated_reader.h"
#include "../common/text_parsing.h"

#include <pcl/cad_tracking/common/input_error.h>
#include <pcl/cad_tracking/io/pose_io.h>
#include <pcl/cad_tracking/model/cad_model_io.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <Eigen/SVD>

#include <vtkActor.h>
#include <vtkActorCollection.h>
#include <vtkAlgorithm.h>
#include <vtkCellArray.h>
#include <vtkCellArrayIterator.h>
#include <vtkCommand.h>
#include <vtkDataObject.h>
#include <vtkDataObjectTypes.h>
#include <vtkErrorCode.h>
#include <vtkExecutive.h>
#include <vtkGenericDataObjectReader.h>
#include <vtkMapper.h>
#include <vtkMatrix4x4.h>
#include <vtkNew.h>
#include <vtkOBJReader.h>
#include <vtkPLYReader.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkPolyDataReader.h>
#include <vtkRenderWindow.h>
#include <vtkRenderer.h>
#include <vtkSmartPointer.h>
#include <vtkTriangleFilter.h>
#include <vtkVRMLImporter.h>
#include <vtkXMLPolyDataReader.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <mutex>
#include <string>
#include <system_error>
#include <utility>
#include <vector>

namespace pcl {
namespace cad_tracking {
namespace {

/** Collects VTK's error and warning messages of the objects it observes. Observing also keeps VTK from printing
 * them: an object with an observer for an event hands its message to the observer instead of the output window. */
class VtkMessageCollector : public vtkCommand
{
public:
  static VtkMessageCollector* New()
  {
    return new VtkMessageCollector;
  }

  void observe(vtkObject* object)
  {
    if (object == nullptr)
      return;
    object->AddObserver(vtkCommand::ErrorEvent, this);
    object->AddObserver(vtkCommand::WarningEvent, this);
  }

  void Execute(vtkObject*, unsigned long event_id, void* call_data) override
  {
    const std::string message = tidy(call_data != nullptr ? static_cast<const char*>(call_data) : "");
    (event_id == vtkCommand::ErrorEvent ? errors_ : warnings_).push_back(message);
  }

  bool hasErrors() const
  {
    return !errors_.empty();
  }

  /** The first error, else the first warning, for the message of an InputError; empty when VTK said nothing. */
  std::string firstMessage() const
  {
    if (!errors_.empty())
      return errors_.front();
    return warnings_.empty() ? std::string() : warnings_.front();
  }

private:
  /** VTK's text reads "ERROR: In <source file>, line N\nvtkSTLReader (0x55d0...): <message>\n\n"; the user needs
   * only the message. */
  static std::string tidy(std::string text)
  {
    if (text.compare(0, 7, "ERROR: ") == 0 || text.compare(0, 9, "Warning: ") == 0) {
      const std::size_t line_end = text.find('\n');
      text = line_end == std::string::npos ? std::string() : text.substr(line_end + 1);
    }
    const std::size_t pointer_end = text.find("): ");
    if (pointer_end != std::string::npos && text.find(" (0x") < pointer_end)
      text = text.substr(pointer_end + 3);
    while (!text.empty() && std::isspace(static_cast<unsigned char>(text.back())))
      text.pop_back();
    // VTK quotes the offending content, which may be binary garbage; keep it short and printable.
    constexpr std::size_t max_length = 200;
    std::string printable;
    for (const char c : text.substr(0, max_length))
      printable.push_back(c == '\n'                                                                         ? ' '
                          : (static_cast<unsigned char>(c) < 0x20 || static_cast<unsigned char>(c) >= 0x7f) ? '?'
                                                                                                            : c);
    if (text.size() > max_length)
      printable += "...";
    return printable;
  }

  std::vector<std::string> errors_;
  std::vector<std::string> warnings_;
};

[[noreturn]] void
throwReadError(const std::string& path, const VtkMessageCollector& messages, const std::string& fallback)
{
  const std::string vtk_message = messages.firstMessage();
  throw InputError(path, 0, "cannot be read: " + (vtk_message.empty() ? fallback : vtk_message));
}

// Checks before VTK sees a file. VTK's readers accept some broken files silently (a truncated binary STL loses its
// tail), flood the log with one warning per missing value (a truncated PLY) or even crash (VTK 9.1's PLY reader on a
// truncated binary file). The layouts of PLY and STL are simple enough to verify exactly, so they are checked first.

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

/** What loadCadModel() must do besides handing the file to vtkPLYReader. */
struct PlyCheck
{
  bool ascii_without_final_line_end = false;
};

/** Verifies the PLY header and the whole body against it, the way VTK's reader will read it, since that reader
 * trusts both: it crashes on a face element without vertex_indices, indexes the vertex array with unchecked ids,
 * reads ASCII elements one line each into a 4096-byte buffer (a short line or a long one misaligns or overruns it)
 * and crashes on an ASCII file whose last line lacks its line end. */
PlyCheck
validatePly(const std::string& path)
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
  const auto face_element = std::find_if(elements.begin(), elements.end(),
                                         [](const PlyElement& element) { return element.name == "face"; });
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
                          " vertices (indices 0 to " + std::to_string(static_cast<std::int64_t>(num_points) - 1) +
                          ")");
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
    PlyCheck check;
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

/** Whether `text` is a decimal number as C++ streams and VTK's lexers read one whole: [+-] digits, an optional
 * fraction, an optional exponent (".5" and "5." included); no hex, inf or nan. */
bool
isDecimalNumber(const std::string& text)
{
  std::size_t i = 0;
  const auto digits = [&] {
    const std::size_t begin = i;
    while (i < text.size() && std::isdigit(static_cast<unsigned char>(text[i])))
      ++i;
    return i - begin;
  };
  if (i < text.size() && (text[i] == '+' || text[i] == '-'))
    ++i;
  std::size_t mantissa = digits();
  if (i < text.size() && text[i] == '.') {
    ++i;
    mantissa += digits();
  }
  if (mantissa == 0)
    return false;
  if (i < text.size() && (text[i] == 'e' || text[i] == 'E')) {
    ++i;
    if (i < text.size() && (text[i] == '+' || text[i] == '-'))
      ++i;
    if (digits() == 0)
      return false;
  }
  return i == text.size();
}

/** VTK's VRML parser (VTK 9.1) prints syntax errors to stderr instead of reporting them, and its importer ignores
 * the rotation of Transform nodes, which would silently misplace geometry. This scan catches what it can before
 * parsing: a missing VRML 2.0 header, binary content, unbalanced brackets (the usual sign of truncation), and any
 * rotation or scaleOrientation with a non-zero angle. */
void
validateVrml(const std::string& path)
{
  std::ifstream stream(path, std::ios::binary);
  std::string line;
  std::getline(stream, line);
  if (line.compare(0, 10, "#VRML V2.0") != 0)
    throw InputError(path, 1, "not a VRML 2.0 file: the first line must start with '#VRML V2.0'");
  struct OpenBracket
  {
    char bracket;
    int line;
    bool scaled;   // a non-unit scale field seen in this node
    bool centered; // a non-zero center field seen in this node
    int numbers;   // for the list of a point or index field: 1 floats, 2 integers; else 0
    std::string field;
    std::string node;        // for '{': the node type before it (Coordinate, TextureCoordinate, ...)
    int dimension = 0;       // for a float list: numbers per entry (3, or 2 for texture coordinates)
    std::uint64_t values = 0; // numbers seen in the list
  };
  std::vector<OpenBracket> open_brackets;
  // The last five words with their lines: a field name and up to four numbers, across line breaks.
  std::vector<std::pair<std::string, int>> window;
  int line_number = 1;
  bool in_string = false;
  std::string word;
  const auto numbers_after = [&](std::size_t first, std::size_t count, std::array<double, 4>& values) {
    if (first + count > window.size())
      return false;
    for (std::size_t j = 0; j < count; ++j)
      if (!detail::parseFiniteDouble(window[first + j].first, values[j]))
        return false;
    return true;
  };
  const auto end_word = [&] {
    if (word.empty())
      return;
    // VTK's VRML lexer crashes (in strtod) on malformed numbers in these lists, such as "0.0000.0".
    if (!open_brackets.empty() && open_brackets.back().numbers != 0) {
      const bool integers = open_brackets.back().numbers == 2;
      const bool hex = integers && word.size() > 2 && word[0] == '0' && (word[1] == 'x' || word[1] == 'X') &&
                       std::all_of(word.begin() + 2, word.end(), [](char c) { return std::isxdigit(
                                                                                  static_cast<unsigned char>(c)); });
      const bool integer = hex || (isDecimalNumber(word) && word.find_first_of(".eE") == std::string::npos);
      if (integers ? !integer : !isDecimalNumber(word))
        throw InputError(path, line_number,
                         detail::quoteForMessage(word) + " in the list of '" + open_brackets.back().field +
                             "' is not " + (integers ? "an integer" : "a number"));
      ++open_brackets.back().values;
    }
    window.emplace_back(word, line_number);
    word.clear();
    if (window.size() > 5)
      window.erase(window.begin());
    std::array<double, 4> values{};
    // An SFRotation: the field name and 4 numbers.
    if (window.size() == 5 && (window[0].first == "rotation" || window[0].first == "scaleOrientation") &&
        numbers_after(1, 4, values) && values[3] != 0.0)
      throw InputError(path, window[0].second,
                       window[0].first + " with a non-zero angle: VTK's VRML importer ignores the rotation of "
                                         "Transform nodes and would misplace this geometry; convert the file (e.g. to "
                                         ".ply) with its transforms applied");
    // An SFVec3f: the field name and 3 numbers.
    if (window.size() < 4 || open_brackets.empty())
      return;
    const std::size_t field = window.size() - 4;
    if (!numbers_after(field + 1, 3, values))
      return;
    const std::string& name = window[field].first;
    OpenBracket& node = open_brackets.back();
    const bool identity_scale = values[0] == 1.0 && values[1] == 1.0 && values[2] == 1.0;
    const bool zero = values[0] == 0.0 && values[1] == 0.0 && values[2] == 0.0;
    if (name == "scale" && !identity_scale)
      node.scaled = true;
    else if (name == "center" && !zero)
      node.centered = true;
    else if (name == "translation" && !zero && node.scaled)
      throw InputError(path, window[field].second,
                       "translation after a non-unit scale in the same Transform: VTK's VRML importer applies the "
                       "fields in the order written and would scale the translation too; write translation first");
    if (node.scaled && node.centered)
      throw InputError(path, window[field].second,
                       "a non-zero center with a non-unit scale: VTK's VRML importer ignores center and would "
                       "misplace this geometry");
  };
  while (std::getline(stream, line)) {
    ++line_number;
    for (std::size_t i = 0; i < line.size(); ++i) {
      const char c = line[i];
      if (c == '\0' || (static_cast<unsigned char>(c) < 0x20 && !std::isspace(static_cast<unsigned char>(c))))
        throw InputError(path, line_number, "holds binary data; VRML is a text format");
      if (!in_string && c != '#' && static_cast<unsigned char>(c) >= 0x80)
        throw InputError(path, line_number,
                         "holds a non-ASCII byte outside a string or comment, which VTK's VRML parser cannot read");
      if (in_string) {
        if (c == '\\' && i + 1 < line.size())
          ++i;
        else if (c == '"')
          in_string = false;
        continue;
      }
      if (c == '#')
        break;
      if (c == '"') {
        end_word();
        in_string = true;
      } else if (c == '{' || c == '[') {
        end_word();
        std::string field = c == '[' && !window.empty() ? window.back().first : std::string();
        const int numbers = field == "point" || field == "vector"                                       ? 1
                            : field == "coordIndex" || field == "normalIndex" || field == "colorIndex" ||
                                    field == "texCoordIndex"                                           ? 2
                                                                                                      : 0;
        OpenBracket opened{c, line_number, false, false, numbers, field, std::string(), 0, 0};
        if (c == '{' && !window.empty())
          opened.node = window.back().first;
        if (numbers == 1)
          opened.dimension = !open_brackets.empty() && open_brackets.back().node == "TextureCoordinate" ? 2 : 3;
        open_brackets.push_back(opened);
      } else if (c == '}' || c == ']') {
        end_word();
        const char expected = c == '}' ? '{' : '[';
        if (open_brackets.empty() || open_brackets.back().bracket != expected)
          throw InputError(path, line_number, std::string("unmatched '") + c + "'");
        // VTK's VRML parser reads these lists in whole entries and crashes (strtod on a null pointer) on a list
        // whose count is not a whole number of them (found by fuzzing: "0.0 -0.070 0.000," four numbers on a line).
        const OpenBracket& closing = open_brackets.back();
        if (closing.dimension > 0 && closing.values % static_cast<std::uint64_t>(closing.dimension) != 0)
          throw InputError(path, closing.line,
                           "the list of '" + closing.field + "' holds " + std::to_string(closing.values) +
                               " numbers, not a whole number of " + std::to_string(closing.dimension) +
                               "D entries; a coordinate is missing or one too many");
        open_brackets.pop_back();
      } else if (std::isspace(static_cast<unsigned char>(c)) || c == ',')
        end_word();
      else
        word.push_back(c);
    }
    end_word();
  }
  if (in_string)
    throw InputError(path, line_number, "the file ends inside a string (truncated?)");
  if (!open_brackets.empty())
    throw InputError(path, open_brackets.back().line,
                     std::string("this '") + open_brackets.back().bracket + "' is never closed (truncated?)");
}

/** OBJ indices are 1-based, or negative: relative to the vertices defined so far (-1 the last). vtkOBJReader uses
 * them unchecked, so an index beyond the vertices (v), texture coordinates (vt) or normals (vn) is read out of
 * bounds. Checked per face, line and point statement with its line number. */
void
validateObj(const std::string& path)
{
  std::ifstream stream(path, std::ios::binary);
  std::string line;
  int line_number = 0;
  // Counts so far, for negative indices, and in the whole file, for positive ones (which may point ahead).
  std::array<std::uint64_t, 3> defined_so_far{}; // v, vt, vn
  std::array<std::uint64_t, 3> defined_total{};
  const std::array<const char*, 3> names = {"vertex", "texture coordinate", "normal"};
  const std::array<const char*, 3> plural_names = {"vertices", "texture coordinates", "normals"};
  const auto kind_of = [](const std::string& keyword) {
    return keyword == "v" ? 0 : keyword == "vt" ? 1 : keyword == "vn" ? 2 : -1;
  };
  while (std::getline(stream, line)) {
    const std::vector<std::string> words = detail::splitWords(line);
    if (!words.empty() && kind_of(words[0]) >= 0)
      ++defined_total[static_cast<std::size_t>(kind_of(words[0]))];
  }
  const std::uint64_t total_points = defined_total[0];
  if (total_points > max_cad_model_points)
    throw InputError(path, 0,
                     "defines " + std::to_string(total_points) + " vertices, more than " +
                         std::to_string(max_cad_model_points) + " (max_cad_model_points)");
  stream.clear();
  stream.seekg(0);
  std::uint64_t cells = 0;
  while (std::getline(stream, line)) {
    ++line_number;
    const std::vector<std::string> words = detail::splitWords(line);
    if (words.empty())
      continue;
    if (kind_of(words[0]) >= 0) {
      ++defined_so_far[static_cast<std::size_t>(kind_of(words[0]))];
      continue;
    }
    if (words[0] != "f" && words[0] != "l" && words[0] != "p")
      continue;
    if (++cells > max_cad_model_cells)
      throw InputError(path, line_number,
                       "more than " + std::to_string(max_cad_model_cells) +
                           " faces, lines and points (max_cad_model_cells)");
    for (std::size_t w = 1; w < words.size(); ++w) {
      // "v", "v/vt", "v//vn" or "v/vt/vn"
      // vtkOBJReader dereferences a null pointer on a slash with no index after it ("2/", "2//", "2/3/"), and
      // reads a fourth index after a third slash.
      if (words[w].back() == '/' || std::count(words[w].begin(), words[w].end(), '/') > 2)
        throw InputError(path, line_number,
                         detail::quoteForMessage(words[w]) + " in this '" + words[0] +
                             "' statement has an empty index after its last '/' or too many slashes (expected v, "
                             "v/vt, v//vn or v/vt/vn)");
      std::size_t begin = 0;
      for (std::size_t kind = 0; kind < 3 && begin <= words[w].size(); ++kind) {
        const std::size_t slash = words[w].find('/', begin);
        const std::size_t length = slash == std::string::npos ? std::string::npos : slash - begin;
        const std::string token = words[w].substr(begin, length);
        begin = slash == std::string::npos ? words[w].size() + 1 : slash + 1;
        if (token.empty() && kind > 0)
          continue;
        std::int64_t index = 0;
        const char* const end = token.data() + token.size();
        const std::from_chars_result result = std::from_chars(token.data(), end, index);
        if (token.empty() || result.ec != std::errc() || result.ptr != end)
          throw InputError(path, line_number,
                           detail::quoteForMessage(words[w]) + " in this '" + words[0] +
                               "' statement is not an index (expected v, v/vt, v//vn or v/vt/vn)");
        const std::int64_t resolved =
            index < 0 ? static_cast<std::int64_t>(defined_so_far[kind]) + index + 1 : index; // 1-based
        const std::uint64_t available = index < 0 ? defined_so_far[kind] : defined_total[kind];
        if (index == 0 || resolved < 1 || static_cast<std::uint64_t>(resolved) > available)
          throw InputError(path, line_number,
                           std::string(names[kind]) + " index " + token + " is out of range: " +
                               (index < 0 ? "only " + std::to_string(available) + " " + plural_names[kind] +
                                                " are defined before this line"
                                          : "the file defines " + std::to_string(available) + " " +
                                                plural_names[kind] + " (indices 1 to " + std::to_string(available) +
                                                ", or -1 for the last one defined)"));
      }
    }
  }
}

/** The legacy VTK format (`.vtk`) puts counts before data, and vtkPolyDataReader allocates from them before it reads
 * (POLYGONS 1000000000 1000000000 over 8 bytes of data: 3.8 GB) and trusts the point ids; the triangle filter then
 * reads out of bounds. This parses the geometry: the header, POINTS, the four cell sections (legacy "n size" layout
 * or VTK 5's OFFSETS / CONNECTIVITY), FIELD data and METADATA, and checks POINT_DATA and CELL_DATA counts; the
 * attribute arrays after those are sized by the point and cell counts, which are then known to be right. */
class LegacyVtkValidator
{
public:
  explicit LegacyVtkValidator(std::string path)
      : path_(std::move(path))
  {}

  void validate()
  {
    std::ifstream stream(path_, std::ios::binary);
    content_.assign(std::istreambuf_iterator<char>(stream), std::istreambuf_iterator<char>());
    const std::string first_line = nextLine();
    if (first_line.compare(0, 22, "# vtk DataFile Version") != 0)
      throw InputError(path_, 1, "not a legacy VTK file: the first line must start with '# vtk DataFile Version'");
    // VTK reads the cell sections in VTK 5's OFFSETS / CONNECTIVITY layout from version 5 on, else in the legacy one.
    const std::string version = detail::trimmed(first_line.substr(22));
    major_version_ = 0;
    std::size_t i = 0;
    for (; i < version.size() && std::isdigit(static_cast<unsigned char>(version[i])) && major_version_ < 1000; ++i)
      major_version_ = major_version_ * 10 + (version[i] - '0');
    // VTK reads the version as "%d.%d" and takes 0.0 when that does not match (only a warning): "5.d" is a legacy
    // file to it (found by fuzzing: OFFSETS sections in a "Version 5.d" file, read in the legacy layout, crashed it).
    const bool has_minor = i > 0 && i + 1 < version.size() && version[i] == '.' &&
                           (std::isdigit(static_cast<unsigned char>(version[i + 1])) || version[i + 1] == '-' ||
                            version[i + 1] == '+');
    if (!has_minor)
      major_version_ = 0;
    version_text_ = version.substr(0, 20);
    nextLine(); // the title
    const std::string encoding = detail::lowerCase(detail::trimmed(nextLine()));
    if (encoding != "ascii" && encoding != "binary")
      throw InputError(path_, 3, "the third line of a legacy VTK file must be ASCII or BINARY");
    binary_ = encoding == "binary";
    if (detail::lowerCase(token()) != "dataset")
      fail("expected 'DATASET POLYDATA' after the header");
    // The type is the rest of the DATASET line, one word: VTK compares only its first characters, so "POLYDATA"
    // glued to binary bytes would pass as polydata and its reader would then run off the data.
    const int dataset_line = line_;
    const std::vector<std::string> type_words = detail::splitWords(nextLine());
    const std::string type = type_words.size() == 1 ? detail::lowerCase(type_words[0]) : std::string();
    if (type != "polydata" && type != "structured_points" && type != "structured_grid" &&
        type != "rectilinear_grid" && type != "unstructured_grid")
      throw InputError(path_, dataset_line,
                       "malformed DATASET line: expected 'DATASET POLYDATA' (or another dataset type: "
                       "STRUCTURED_POINTS, STRUCTURED_GRID, RECTILINEAR_GRID, UNSTRUCTURED_GRID) alone on its line");
    if (type != "polydata")
      return; // another dataset type: loadCadModel() names it through VTK's generic reader
    std::string keyword;
    while (!(keyword = detail::lowerCase(token())).empty()) {
      if (keyword == "points") {
        num_points_ = count("POINTS", max_cad_model_points, "max_cad_model_points");
        have_points_ = true;
        skipValues(num_points_ * 3, typeBytes(token()), "POINTS");
      } else if (keyword == "vertices" || keyword == "lines" || keyword == "polygons" ||
                 keyword == "triangle_strips") {
        readCells(keyword);
      } else if (keyword == "field") {
        readField();
      } else if (keyword == "metadata") {
        skipMetadata();
      } else if (keyword == "point_data" || keyword == "cell_data") {
        const int at_line = line_;
        const std::uint64_t n = count(keyword == "point_data" ? "POINT_DATA" : "CELL_DATA",
                                      keyword == "point_data" ? max_cad_model_points : max_cad_model_cells,
                                      keyword == "point_data" ? "max_cad_model_points" : "max_cad_model_cells");
        const std::uint64_t expected = keyword == "point_data" ? num_points_ : num_cells_;
        if (n != expected)
          throw InputError(path_, at_line,
                           (keyword == "point_data" ? std::string("POINT_DATA ") : std::string("CELL_DATA ")) +
                               std::to_string(n) + " does not match the " + std::to_string(expected) +
                               (keyword == "point_data" ? " points" : " cells") + " of the file");
        break; // the attribute arrays are sized by these counts, now checked
      } else {
        fail("unexpected " + detail::quoteForMessage(keyword) + " in the polydata (expected POINTS, VERTICES, "
             "LINES, POLYGONS, TRIANGLE_STRIPS, FIELD, POINT_DATA or CELL_DATA)");
      }
    }
    if (max_id_ >= 0 && static_cast<std::uint64_t>(max_id_) >= num_points_)
      throw InputError(path_, max_id_line_,
                       max_id_section_ + " uses point id " + std::to_string(max_id_) + ", but the file has " +
                           std::to_string(num_points_) + " points (ids 0 to " +
                           std::to_string(static_cast<std::int64_t>(num_points_) - 1) + ")");
    (void)have_points_;
  }

private:
  [[noreturn]] void fail(const std::string& problem) const
  {
    throw InputError(path_, line_, problem);
  }

  bool atEnd() const
  {
    return at_ >= content_.size();
  }

  std::string nextLine()
  {
    const std::size_t end = std::min(content_.find('\n', at_), content_.size());
    std::string text = content_.substr(at_, end - at_);
    at_ = end + 1;
    ++line_;
    if (!text.empty() && text.back() == '\r')
      text.pop_back();
    return text;
  }

  /** The next whitespace-separated token; "" at the end of the file. */
  std::string token()
  {
    while (at_ < content_.size() && std::isspace(static_cast<unsigned char>(content_[at_]))) {
      if (content_[at_] == '\n')
        ++line_;
      ++at_;
    }
    const std::size_t begin = at_;
    while (at_ < content_.size() && !std::isspace(static_cast<unsigned char>(content_[at_])))
      ++at_;
    return content_.substr(begin, at_ - begin);
  }

  std::uint64_t count(const std::string& what, std::uint64_t cap, const char* cap_name)
  {
    const std::string text = token();
    std::uint64_t value = 0;
    const char* const end = text.data() + text.size();
    const std::from_chars_result result = std::from_chars(text.data(), end, value);
    if (text.empty() || result.ec != std::errc() || result.ptr != end)
      fail("the count of " + what + " " + detail::quoteForMessage(text) + " is not a non-negative integer");
    if (value > cap)
      fail(what + " announces " + text + ", more than " + std::to_string(cap) + " (" + cap_name + ")");
    return value;
  }

  /** Bytes of a legacy data type in BINARY files (VTK writes them big-endian, 4 bytes for int and vtkIdType). */
  int typeBytes(const std::string& type) const
  {
    const std::string t = detail::lowerCase(type);
    if (t == "bit")
      fail("bit arrays are not supported in model files");
    if (t == "char" || t == "unsigned_char")
      return 1;
    if (t == "short" || t == "unsigned_short")
      return 2;
    if (t == "int" || t == "unsigned_int" || t == "float" || t == "vtkidtype" || t == "vtktypeint32" ||
        t == "vtktypeuint32")
      return 4;
    if (t == "long" || t == "unsigned_long" || t == "double" || t == "vtktypeint64" || t == "vtktypeuint64")
      return 8;
    fail("unknown data type " + detail::quoteForMessage(type));
  }

  /** Moves past the line end that ends a keyword line in BINARY files, where the raw data starts. */
  void startBinaryData()
  {
    const std::size_t end = content_.find('\n', at_);
    if (end == std::string::npos)
      fail("the file ends before the binary data");
    at_ = end + 1;
    ++line_;
  }

  void skipValues(std::uint64_t values, int bytes, const std::string& what)
  {
    if (binary_) {
      startBinaryData();
      const std::uint64_t needed = values * static_cast<std::uint64_t>(bytes);
      if (needed > content_.size() - std::min(at_, content_.size()))
        fail(what + " announces " + std::to_string(values) + " values, " + std::to_string(needed) +
             " bytes, but the file holds " + std::to_string(content_.size() - std::min(at_, content_.size())) +
             " after this line (truncated?)");
      at_ += needed;
      return;
    }
    // Each ASCII value takes a character and a separator: more values than that are a lie of the count.
    if (values > (content_.size() - std::min(at_, content_.size()) + 1) / 2)
      fail(what + " announces " + std::to_string(values) + " values, more than the " +
           std::to_string(content_.size() - std::min(at_, content_.size())) +
           " bytes after this line can hold (truncated?)");
    for (std::uint64_t i = 0; i < values; ++i) {
      const std::string text = token();
      if (text.empty())
        fail(what + " announces " + std::to_string(values) + " values but the file ends after " +
             std::to_string(i) + " (truncated?)");
      // VTK reads each value as a number and splits a malformed token ("0-0") into several, which shifts
      // everything after it: the next section's keyword would be read as data.
      if (!isDecimalNumber(text))
        fail(detail::quoteForMessage(text) + " (value " + std::to_string(i + 1) + " of " + what +
             ") is not a number");
    }
  }

  /** One value of a cell section: ASCII token or BINARY big-endian integer of `bytes` bytes. */
  std::int64_t integer(int bytes, const std::string& what)
  {
    if (binary_) {
      if (content_.size() - std::min(at_, content_.size()) < static_cast<std::size_t>(bytes))
        fail(what + ": the binary data ends early (truncated?)");
      std::int64_t value = 0;
      std::uint64_t raw = 0;
      for (int i = 0; i < bytes; ++i)
        raw = raw << 8 | static_cast<unsigned char>(content_[at_++]);
      if (bytes == 4)
        value = static_cast<std::int32_t>(static_cast<std::uint32_t>(raw));
      else if (bytes == 2)
        value = static_cast<std::int16_t>(static_cast<std::uint16_t>(raw));
      else if (bytes == 1)
        value = static_cast<std::int8_t>(static_cast<std::uint8_t>(raw));
      else
        value = static_cast<std::int64_t>(raw);
      return value;
    }
    const std::string text = token();
    std::int64_t value = 0;
    const char* const end = text.data() + text.size();
    const std::from_chars_result result = std::from_chars(text.data(), end, value);
    if (text.empty())
      fail(what + ": the file ends early (truncated?)");
    if (result.ec != std::errc() || result.ptr != end)
      fail(detail::quoteForMessage(text) + " in " + what + " is not an integer");
    return value;
  }

  void notePointId(std::int64_t id, const std::string& section)
  {
    if (id < 0)
      fail(section + " uses the negative point id " + std::to_string(id));
    if (id > max_id_) {
      max_id_ = id;
      max_id_line_ = line_;
      max_id_section_ = section;
    }
  }

  void readCells(const std::string& keyword)
  {
    std::string section = keyword;
    std::transform(section.begin(), section.end(), section.begin(),
                   [](unsigned char c) { return static_cast<char>(std::toupper(c)); });
    // The first count is the cells, or in VTK 5's layout the offsets (cells + 1): checked once the layout is known.
    const std::uint64_t first = count(section, std::numeric_limits<std::uint64_t>::max(), "");
    const std::uint64_t size = count(section, std::numeric_limits<std::uint64_t>::max(), "");
    const auto require_cells_within_cap = [&](std::uint64_t cells) {
      if (cells > max_cad_model_cells)
        fail(section + " announces " + std::to_string(cells) + " cells, more than " +
             std::to_string(max_cad_model_cells) + " (max_cad_model_cells)");
    };
    // VTK 5's layout: "POLYGONS offsets connectivity" then OFFSETS and CONNECTIVITY arrays.
    const std::size_t saved_at = at_;
    const int saved_line = line_;
    const bool offsets_layout = detail::lowerCase(token()) == "offsets";
    if (offsets_layout && major_version_ < 5) {
      at_ = saved_at;
      line_ = saved_line;
      fail(section + " in the OFFSETS / CONNECTIVITY layout in a file of version " +
           detail::quoteForMessage(version_text_) +
           ": VTK reads that layout only from version 5.0 on, and this one in the legacy layout");
    }
    if (offsets_layout) {
      if (first == 0)
        fail(section + " with OFFSETS needs at least one offset");
      require_cells_within_cap(first - 1);
      const int offset_bytes = typeBytes(token());
      if (binary_)
        startBinaryData();
      else if (first > (content_.size() - std::min(at_, content_.size()) + 1) / 2)
        fail(section + " announces " + std::to_string(first) + " offsets, more than the file can hold");
      std::int64_t previous = 0;
      for (std::uint64_t i = 0; i < first; ++i) {
        const std::int64_t offset = integer(offset_bytes, section + " OFFSETS");
        if ((i == 0 && offset != 0) || offset < previous || static_cast<std::uint64_t>(offset) > size)
          fail(section + " OFFSETS value " + std::to_string(offset) + " (number " + std::to_string(i + 1) +
               ") is not in order from 0 to the connectivity size " + std::to_string(size));
        previous = offset;
      }
      if (static_cast<std::uint64_t>(previous) != size)
        fail(section + " OFFSETS end at " + std::to_string(previous) + ", not at the connectivity size " +
             std::to_string(size));
      if (detail::lowerCase(token()) != "connectivity")
        fail("expected CONNECTIVITY after the OFFSETS of " + section);
      const int id_bytes = typeBytes(token());
      if (binary_)
        startBinaryData();
      else if (size > (content_.size() - std::min(at_, content_.size()) + 1) / 2)
        fail(section + " announces " + std::to_string(size) + " point ids, more than the file can hold");
      for (std::uint64_t i = 0; i < size; ++i)
        notePointId(integer(id_bytes, section + " CONNECTIVITY"), section);
      num_cells_ += first - 1;
      return;
    }
    at_ = saved_at;
    line_ = saved_line;
    require_cells_within_cap(first);
    if (binary_)
      startBinaryData();
    // An ASCII value takes at least a character and a separator, a binary one 4 bytes.
    const std::uint64_t left_bytes = content_.size() - std::min(at_, content_.size());
    if (binary_ ? size * 4 > left_bytes : size > (left_bytes + 1) / 2)
      fail(section + " announces " + std::to_string(first) + " cells in " + std::to_string(size) +
           " values, more than the " + std::to_string(left_bytes) + " bytes after this line can hold (truncated?)");
    std::uint64_t used = 0;
    for (std::uint64_t cell = 0; cell < first; ++cell) {
      const std::int64_t n = integer(4, section);
      if (n < 0 || used + 1 + static_cast<std::uint64_t>(n) > size)
        fail(section + " cell " + std::to_string(cell + 1) + " has " + std::to_string(n) +
             " points, which overruns the section's size " + std::to_string(size));
      used += 1 + static_cast<std::uint64_t>(n);
      for (std::int64_t k = 0; k < n; ++k)
        notePointId(integer(4, section), section + " cell " + std::to_string(cell + 1));
    }
    if (used != size)
      fail(section + " announces " + std::to_string(size) + " values but its " + std::to_string(first) +
           " cells hold " + std::to_string(used));
    num_cells_ += first;
  }

  void readField()
  {
    token(); // its name
    const std::uint64_t arrays = count("FIELD", 1024, "1024 arrays");
    for (std::uint64_t a = 0; a < arrays; ++a) {
      const std::string name = token();
      if (detail::lowerCase(name) == "null_array")
        continue;
      const std::uint64_t components = count("FIELD array components", 1024, "1024");
      const std::uint64_t tuples = count("FIELD array tuples", max_cad_model_cells * 4, "4 x max_cad_model_cells");
      skipValues(components * tuples, typeBytes(token()), "FIELD array " + detail::quoteForMessage(name));
      skipOptionalMetadata();
    }
  }

  /** METADATA blocks end at an empty line. */
  void skipMetadata()
  {
    nextLine(); // the rest of the METADATA line
    while (!atEnd() && !detail::trimmed(nextLine()).empty()) {
    }
  }

  void skipOptionalMetadata()
  {
    const std::size_t saved_at = at_;
    const int saved_line = line_;
    if (detail::lowerCase(token()) == "metadata") {
      skipMetadata();
      return;
    }
    at_ = saved_at;
    line_ = saved_line;
  }

  std::string path_;
  std::string content_;
  int major_version_ = 0;
  std::string version_text_;
  std::size_t at_ = 0;
  int line_ = 1; // the line at_ is on
  bool binary_ = false;
  bool have_points_ = false;
  std::uint64_t num_points_ = 0;
  std::uint64_t num_cells_ = 0;
  std::int64_t max_id_ = -1;
  int max_id_line_ = 0;
  std::string max_id_section_;
};

/** vtkXMLPolyDataReader allocates from each Piece's NumberOfPoints and NumberOf{Verts,Lines,Strips,Polys} before
 * it reads the arrays; those counts are checked against the caps here. Ids are checked after reading
 * (requirePointIdsInRange), since the arrays may be base64 or compressed. */
void
validateVtp(const std::string& path)
{
  std::ifstream stream(path, std::ios::binary);
  const std::string content((std::istreambuf_iterator<char>(stream)), std::istreambuf_iterator<char>());
  // Appended raw data may hold anything, "<Piece" included.
  const std::size_t text_end = std::min(content.find("<AppendedData"), content.size());
  for (std::size_t at = content.find("<Piece"); at < text_end; at = content.find("<Piece", at + 1)) {
    const std::size_t tag_end = std::min(content.find('>', at), text_end);
    const std::string tag = content.substr(at, tag_end - at);
    const int line =
        1 + static_cast<int>(std::count(content.begin(), content.begin() + static_cast<std::ptrdiff_t>(at), '\n'));
    for (const char* attribute :
         {"NumberOfPoints", "NumberOfVerts", "NumberOfLines", "NumberOfStrips", "NumberOfPolys"}) {
      const std::string key = std::string(attribute) + "=\"";
      const std::size_t key_at = tag.find(key);
      if (key_at == std::string::npos)
        continue;
      const std::size_t value_begin = key_at + key.size();
      const std::string value = tag.substr(value_begin, tag.find('"', value_begin) - value_begin);
      std::uint64_t number = 0;
      const char* const end = value.data() + value.size();
      const std::from_chars_result result = std::from_chars(value.data(), end, number);
      if (value.empty() || result.ec != std::errc() || result.ptr != end)
        throw InputError(path, line,
                         std::string(attribute) + "=" + detail::quoteForMessage(value) +
                             " of a Piece is not a non-negative integer");
      const bool points = std::strcmp(attribute, "NumberOfPoints") == 0;
      const std::uint64_t cap = points ? max_cad_model_points : max_cad_model_cells;
      if (number > cap)
        throw InputError(path, line,
                         std::string(attribute) + "=\"" + value + "\" of a Piece is more than " +
                             std::to_string(cap) + (points ? " (max_cad_model_points)" : " (max_cad_model_cells)"));
    }
  }
}

/** VTK's triangle filter, and our vertex map below, index the points by the ids in the cells without a check: an id
 * beyond the points (a corrupt file) is read out of bounds. Checked on what any reader produced. */
void
requirePointIdsInRange(vtkPolyData* polydata, const std::string& path, const std::string& where)
{
  const vtkIdType num_points = polydata->GetNumberOfPoints();
  if (static_cast<std::uint64_t>(num_points) > max_cad_model_points)
    throw InputError(path, 0,
                     where + "has " + std::to_string(num_points) + " points, more than " +
                         std::to_string(max_cad_model_points) + " (max_cad_model_points)");
  const std::array<std::pair<vtkCellArray*, const char*>, 4> sections = {{{polydata->GetVerts(), "vertex"},
                                                                          {polydata->GetLines(), "line"},
                                                                          {polydata->GetPolys(), "polygon"},
                                                                          {polydata->GetStrips(), "triangle strip"}}};
  for (const auto& [cells, name] : sections) {
    if (cells == nullptr)
      continue;
    if (static_cast<std::uint64_t>(cells->GetNumberOfCells()) > max_cad_model_cells)
      throw InputError(path, 0,
                       where + "has " + std::to_string(cells->GetNumberOfCells()) + " " + name +
                           " cells, more than " + std::to_string(max_cad_model_cells) + " (max_cad_model_cells)");
    vtkSmartPointer<vtkCellArrayIterator> cell = vtk::TakeSmartPointer(cells->NewIterator());
    vtkIdType index = 0;
    for (cell->GoToFirstCell(); !cell->IsDoneWithTraversal(); cell->GoToNextCell(), ++index) {
      vtkIdType size = 0;
      const vtkIdType* ids = nullptr;
      cell->GetCurrentCell(size, ids);
      for (vtkIdType k = 0; k < size; ++k)
        if (ids[k] < 0 || ids[k] >= num_points)
          throw InputError(path, 0,
                           where + std::string(name) + " " + std::to_string(index + 1) + " uses point id " +
                               std::to_string(ids[k]) + ", but there are " + std::to_string(num_points) +
                               " points (ids 0 to " + std::to_string(num_points - 1) + ")");
    }
  }
}

/** Runs a reader and returns its polydata; VTK's complaints become InputError. */
vtkSmartPointer<vtkPolyData>
readPolyData(vtkAlgorithm* reader, VtkMessageCollector& messages, const std::string& path)
{
  messages.observe(reader);
  messages.observe(reader->GetExecutive());
  reader->Update();
  if (messages.hasErrors())
    throwReadError(path, messages, "");
  if (reader->GetErrorCode() != vtkErrorCode::NoError)
    throw InputError(path, 0,
                     std::string("cannot be read: ") + vtkErrorCode::GetStringFromErrorCode(reader->GetErrorCode()));
  vtkPolyData* polydata = vtkPolyData::SafeDownCast(reader->GetOutputDataObject(0));
  if (polydata == nullptr) {
    const vtkDataObject* data = reader->GetOutputDataObject(0);
    throw InputError(path, 0,
                     std::string("holds a ") + (data != nullptr ? data->GetClassName() : "nothing") +
                         " where polygonal data (vtkPolyData) is needed");
  }
  return polydata;
}

/** Appends the triangles of `polydata` to `mesh`, each point mapped by `file_from_data` (file units, may be null)
 * and then scaled to metres. Only points that a triangle uses are kept. */
void
appendTriangles(vtkPolyData* polydata, const vtkMatrix4x4* file_from_data, double unit_scale_m_per_unit,
                VtkMessageCollector& messages, const std::string& path, const std::string& where, TriangleMesh& mesh)
{
  requirePointIdsInRange(polydata, path, where);
  vtkNew<vtkTriangleFilter> triangulate;
  messages.observe(triangulate);
  triangulate->SetInputData(polydata);
  triangulate->PassVertsOff();
  triangulate->PassLinesOff();
  triangulate->Update();
  if (messages.hasErrors())
    throwReadError(path, messages, "");
  vtkPolyData* triangles = triangulate->GetOutput();
  vtkPoints* points = triangles->GetPoints();
  vtkCellArray* polys = triangles->GetPolys();
  if (points == nullptr || polys == nullptr)
    return;

  Eigen::Matrix4d file_from_data_matrix = Eigen::Matrix4d::Identity();
  if (file_from_data != nullptr)
    for (int row = 0; row < 4; ++row)
      for (int col = 0; col < 4; ++col)
        file_from_data_matrix(row, col) = file_from_data->GetElement(row, col);

  std::vector<int> vertex_of_point(static_cast<std::size_t>(points->GetNumberOfPoints()), -1);
  const auto vertex = [&](vtkIdType point_id) {
    int& index = vertex_of_point[static_cast<std::size_t>(point_id)];
    if (index < 0) {
      double xyz[3];
      points->GetPoint(point_id, xyz);
      const Eigen::Vector4d point_file = file_from_data_matrix * Eigen::Vector4d(xyz[0], xyz[1], xyz[2], 1.0);
      const Eigen::Vector3d point_m = unit_scale_m_per_unit * point_file.head<3>() / point_file.w();
      if (!point_m.allFinite())
        throw InputError(path, 0, "point " + std::to_string(point_id) + " has a coordinate that is not finite");
      index = static_cast<int>(mesh.vertices_model_m.size());
      mesh.vertices_model_m.push_back(point_m.cast<float>());
    }
    return index;
  };
  vtkSmartPointer<vtkCellArrayIterator> cell = vtk::TakeSmartPointer(polys->NewIterator());
  for (cell->GoToFirstCell(); !cell->IsDoneWithTraversal(); cell->GoToNextCell()) {
    vtkIdType size = 0;
    const vtkIdType* ids = nullptr;
    cell->GetCurrentCell(size, ids);
    if (size != 3)
      continue; // the triangle filter leaves only triangles; anything else would be a degenerate remnant
    const int a = vertex(ids[0]), b = vertex(ids[1]), c = vertex(ids[2]);
    mesh.triangles.emplace_back(a, b, c);
  }
}

TriangleMesh
loadWithReader(vtkAlgorithm* reader, const std::string& path, double unit_scale_m_per_unit)
{
  vtkNew<VtkMessageCollector> messages;
  const vtkSmartPointer<vtkPolyData> polydata = readPolyData(reader, *messages, path);
  TriangleMesh mesh;
  appendTriangles(polydata, nullptr, unit_scale_m_per_unit, *messages, path, "", mesh);
  if (mesh.empty()) {
    // Some readers report unreadable content only as a warning, or only on the console (the legacy VTK reader's
    // "mismatch of datasize"), and return nothing.
    const std::string vtk_message = messages->firstMessage();
    throw InputError(path, 0,
                     "contains no triangles" +
                         (vtk_message.empty() ? std::string(" (a truncated or malformed file also reads as empty)")
                                              : " (VTK: " + vtk_message + ")"));
  }
  return mesh;
}

/** VTK's VRML parser keeps its state in globals, so two imports at once would corrupt each other. */
std::mutex&
vrmlImportMutex()
{
  static std::mutex mutex;
  return mutex;
}

TriangleMesh
loadVrml(const std::string& path, double unit_scale_m_per_unit)
{
  const std::lock_guard<std::mutex> lock(vrmlImportMutex());
  vtkNew<VtkMessageCollector> messages;
  // The importer files its actors into a renderer of a render window and would create a window itself. Creating
  // one opens no display connection; only rendering would, and this window is never rendered.
  vtkNew<vtkRenderWindow> window;
  vtkNew<vtkRenderer> renderer;
  window->AddRenderer(renderer);
  vtkNew<vtkVRMLImporter> importer;
  messages->observe(importer);
  importer->SetRenderWindow(window);
  importer->SetFileName(path.c_str());
  importer->Read();
  if (messages->hasErrors())
    throwReadError(path, *messages, "");

  TriangleMesh mesh;
  int shape = 0;
  vtkActorCollection* actors = renderer->GetActors();
  actors->InitTraversal();
  while (vtkActor* actor = actors->GetNextActor()) {
    vtkMapper* mapper = actor->GetMapper();
    if (mapper == nullptr)
      continue;
    if (vtkAlgorithm* source = mapper->GetInputAlgorithm()) {
      // Primitive nodes (Box, Sphere, ...) come from sources that have not run yet.
      messages->observe(source);
      messages->observe(source->GetExecutive());
      source->Update();
      if (messages->hasErrors())
        throwReadError(path, *messages, "");
    }
    vtkPolyData* polydata = vtkPolyData::SafeDownCast(mapper->GetInputDataObject(0, 0));
    if (polydata == nullptr)
      continue;
    // The actor's matrix holds the VRML Transform nodes around the shape, in file units.
    vtkNew<vtkMatrix4x4> file_from_shape;
    actor->GetMatrix(file_from_shape);
    ++shape;
    appendTriangles(polydata, file_from_shape, unit_scale_m_per_unit, *messages, path,
                    "shape " + std::to_string(shape) + ": ", mesh);
  }
  if (mesh.empty()) {
    const std::string vtk_message = messages->firstMessage();
    throw InputError(path, 0,
                     "contains no triangles (no shapes with faces)" +
                         (vtk_message.empty() ? "" : " (VTK: " + vtk_message + ")"));
  }
  return mesh;
}

[[noreturn]] void
failPart(const std::string& spec, const std::string& problem)
{
  throw InputError(spec, 0, problem);
}

/** The VTK half of loadCadModel() for `extension` (.wrl/.vrml, .ply, .obj, .vtk, .vtp), after its checks. */
TriangleMesh
readWithVtk(const std::string& path, const std::string& extension, double unit_scale_m_per_unit,
            const PlyCheck& ply_check)
{
  if (extension == ".wrl" || extension == ".vrml")
    return loadVrml(path, unit_scale_m_per_unit);
  if (extension == ".ply") {
    vtkNew<vtkPLYReader> reader;
    reader->SetFileName(path.c_str());
    if (ply_check.ascii_without_final_line_end) {
      std::ifstream stream(path, std::ios::binary);
      std::string text((std::istreambuf_iterator<char>(stream)), std::istreambuf_iterator<char>());
      text.push_back('\n');
      reader->SetInputString(text);
      reader->ReadFromInputStringOn();
    }
    return loadWithReader(reader, path, unit_scale_m_per_unit);
  }
  if (extension == ".obj") {
    vtkNew<vtkOBJReader> reader;
    reader->SetFileName(path.c_str());
    return loadWithReader(reader, path, unit_scale_m_per_unit);
  }
  if (extension == ".vtk") {
    vtkNew<vtkPolyDataReader> reader;
    vtkNew<VtkMessageCollector> header_messages;
    header_messages->observe(reader);
    reader->SetFileName(path.c_str());
    if (!reader->IsFilePolyData()) {
      // The generic reader names what the file holds instead, so that an unstructured grid gets a clear message.
      vtkNew<vtkGenericDataObjectReader> generic;
      header_messages->observe(generic);
      generic->SetFileName(path.c_str());
      const int type = generic->ReadOutputType();
      if (type < 0)
        throwReadError(path, *header_messages, "not a legacy VTK file");
      throw InputError(path, 0,
                       std::string("holds a ") + vtkDataObjectTypes::GetClassNameFromTypeId(type) +
                           " where polygonal data (DATASET POLYDATA) is needed");
    }
    return loadWithReader(reader, path, unit_scale_m_per_unit);
  }
  vtkNew<vtkXMLPolyDataReader> reader;
  vtkNew<VtkMessageCollector> xml_messages;
  // The XML reader parses through helper objects of its own; these hooks route their complaints to us too.
  reader->SetReaderErrorObserver(xml_messages);
  reader->SetParserErrorObserver(xml_messages);
  reader->SetFileName(path.c_str());
  try {
    return loadWithReader(reader, path, unit_scale_m_per_unit);
  } catch (const InputError&) {
    // The XML parser's own message says where the file breaks; prefer it to the reader's summary.
    if (!xml_messages->hasErrors())
      throw;
    throwReadError(path, *xml_messages, "");
  }
}

/** A mesh as bytes for readIsolated(): vertex count (u64), xyz floats, triangle count (u64), index triples (i32). */
std::vector<unsigned char>
meshBytes(const TriangleMesh& mesh)
{
  std::vector<unsigned char> bytes;
  const std::uint64_t vertices = mesh.vertices_model_m.size(), triangles = mesh.triangles.size();
  bytes.reserve(16 + vertices * 12 + triangles * 12);
  detail::appendBytes(bytes, &vertices, 1);
  for (const Eigen::Vector3f& vertex : mesh.vertices_model_m)
    detail::appendBytes(bytes, vertex.data(), 3);
  detail::appendBytes(bytes, &triangles, 1);
  for (const Eigen::Vector3i& triangle : mesh.triangles)
    detail::appendBytes(bytes, triangle.data(), 3);
  return bytes;
}

TriangleMesh
meshFromBytes(const std::string& path, const std::string& reader_name, const std::vector<unsigned char>& bytes)
{
  TriangleMesh mesh;
  std::size_t offset = 0;
  std::uint64_t vertices = 0, triangles = 0;
  bool whole = detail::takeBytes(bytes, offset, &vertices, 1) && vertices <= bytes.size() / 12;
  if (whole) {
    mesh.vertices_model_m.resize(static_cast<std::size_t>(vertices));
    for (Eigen::Vector3f& vertex : mesh.vertices_model_m)
      whole = whole && detail::takeBytes(bytes, offset, vertex.data(), 3);
  }
  whole = whole && detail::takeBytes(bytes, offset, &triangles, 1) && triangles <= bytes.size() / 12;
  if (whole) {
    mesh.triangles.resize(static_cast<std::size_t>(triangles));
    for (Eigen::Vector3i& triangle : mesh.triangles)
      whole = whole && detail::takeBytes(bytes, offset, triangle.data(), 3);
  }
  if (!whole || offset != bytes.size())
    throw InputError(path, 0, reader_name + " gave back a damaged mesh (internal error)");
  return mesh;
}

} // namespace

TriangleMesh
loadCadModel(const std::string& path, double unit_scale_m_per_unit)
{
  detail::requireValidUnitScale(path, unit_scale_m_per_unit);
  const std::string extension = detail::lowerCase(std::filesystem::path(path).extension().string());
  if (extension == ".cao")
    return loadCaoModel(path, unit_scale_m_per_unit);
  const bool known = extension == ".ply" || extension == ".stl" || extension == ".obj" || extension == ".vtk" ||
                     extension == ".vtp" || extension == ".wrl" || extension == ".vrml";
  if (!known)
    throw InputError(path, 0,
                     (extension.empty() ? std::string("has no file extension to tell its format")
                                        : "unsupported model file extension '" + extension + "'") +
                         " (supported: .cao, .obj, .ply, .stl, .vtk, .vtp, .wrl)");
  detail::requireReadableFile(path);

  if (extension == ".stl")
    return detail::readStl(path, unit_scale_m_per_unit); // our own reader: see stl_reader.h for why

  // The other formats go to VTK's readers: first through our checks of what those readers trust (here, in this
  // process), then the reader itself in a child process (common/isolated_reader.h), where a crash of VTK's on a file
  // our checks did not foresee ends as an InputError.
  const bool vrml = extension == ".wrl" || extension == ".vrml";
  PlyCheck ply_check;
  if (vrml)
    validateVrml(path);
  else if (extension == ".ply")
    ply_check = validatePly(path);
  else if (extension == ".obj")
    validateObj(path);
  else if (extension == ".vtk")
    LegacyVtkValidator(path).validate();
  else
    validateVtp(path);
  const std::string reader_name = vrml                  ? "VTK's VRML importer"
                                  : extension == ".ply" ? "VTK's PLY reader"
                                  : extension == ".obj" ? "VTK's OBJ reader"
                                  : extension == ".vtk" ? "VTK's legacy VTK reader"
                                                        : "VTK's VTP (XML) reader";
  detail::IsolatedReadLimits limits;
  // Generous for real models (VTK reads a 100 MB PLY in a few seconds here), short of what a hang would take.
  std::error_code size_error;
  const std::uintmax_t file_bytes = std::filesystem::file_size(path, size_error);
  limits.timeout_s = 60.0 + (size_error ? 0.0 : 2.0 * static_cast<double>(file_bytes) / 1e6);
  const std::vector<unsigned char> bytes = detail::readIsolated(
      path, reader_name,
      [&] { return meshBytes(readWithVtk(path, extension, unit_scale_m_per_unit, ply_check)); }, limits);
  return meshFromBytes(path, reader_name, bytes);
}

TriangleMesh
loadCadModel(const std::vector<CadModelPart>& parts)
{
  if (parts.empty())
    throw InputError("(composite model)", 0, "no model parts given");
  TriangleMesh model;
  for (const CadModelPart& part : parts) {
    if (!part.model_from_part.matrix().allFinite())
      throw InputError(part.path, 0, "the placement model_from_part of this part is not finite");
    model.append(loadCadModel(part.path, part.unit_scale_m_per_unit), part.model_from_part);
  }
  return model;
}

CadModelPart
parseCadModelPart(const std::string& spec)
{
  CadModelPart part;
  const std::size_t first_at = spec.find('@');
  part.path = spec.substr(0, first_at);
  if (part.path.empty())
    failPart(spec, "the model part names no file before its first '@'");
  if (first_at == std::string::npos)
    return part;

  bool have_placement = false, have_scale = false;
  std::size_t begin = first_at + 1;
  for (;;) {
    const std::size_t end = spec.find('@', begin);
    const std::string field = spec.substr(begin, end == std::string::npos ? std::string::npos : end - begin);
    if (field.empty())
      failPart(spec, "empty field after '@'; expected 16 comma-separated numbers or scale=S");
    if (field.compare(0, 6, "scale=") == 0) {
      if (have_scale)
        failPart(spec, "the unit scale is given twice");
      have_scale = true;
      if (!detail::parseFiniteDouble(field.substr(6), part.unit_scale_m_per_unit) || part.unit_scale_m_per_unit <= 0.0)
        failPart(spec, "unit scale " + detail::quoteForMessage(field.substr(6)) +
                           " is not a positive number of metres per file unit");
    } else {
      if (have_placement)
        failPart(spec, "the placement matrix is given twice");
      have_placement = true;
      std::vector<double> values;
      std::size_t value_begin = 0;
      for (;;) {
        const std::size_t value_end = field.find(',', value_begin);
        const std::string token =
            field.substr(value_begin, value_end == std::string::npos ? std::string::npos : value_end - value_begin);
        double value = 0.0;
        if (!detail::parseFiniteDouble(token, value))
          failPart(spec, detail::quoteForMessage(token) +
                             " in the placement is not a number (expected 16 "
                             "comma-separated numbers, a row-major 4x4 matrix, or scale=S)");
        values.push_back(value);
        if (value_end == std::string::npos)
          break;
        value_begin = value_end + 1;
      }
      if (values.size() != 16)
        failPart(spec, "the placement has " + std::to_string(values.size()) +
                           " numbers; a row-major 4x4 matrix model_from_part needs 16");
      const Eigen::Matrix4d matrix = Eigen::Map<const Eigen::Matrix<double, 4, 4, Eigen::RowMajor>>(values.data());
      if ((matrix.row(3) - Eigen::RowVector4d(0.0, 0.0, 0.0, 1.0)).cwiseAbs().maxCoeff() > 1e-9)
        failPart(spec, "the last row of the placement must be 0,0,0,1");
      const Eigen::Matrix3d rotation = matrix.topLeftCorner<3, 3>();
      if ((rotation.transpose() * rotation - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-4 ||
          rotation.determinant() <= 0.0)
        failPart(spec, "the upper-left 3x3 of the placement is not a rotation (orthonormal, determinant +1, to "
                       "1e-4): scaling belongs in scale=S and mirroring is not supported");
      // Hand-typed matrices are orthonormal only to their printed digits; the nearest rotation keeps the part rigid.
      const Eigen::JacobiSVD<Eigen::Matrix3d> svd(rotation, Eigen::ComputeFullU | Eigen::ComputeFullV);
      part.model_from_part.linear() = svd.matrixU() * svd.matrixV().transpose();
      part.model_from_part.translation() = matrix.topRightCorner<3, 1>();
      // The bound of every other pose the programs read (pose_io.h): a placement beyond it is a typo, and its
      // vertices would overflow the float the mesh stores them in.
      const double translation_m = part.model_from_part.translation().stableNorm();
      if (!(translation_m <= max_pose_translation_m))
        failPart(spec, "the placement's translation is " + std::to_string(translation_m) + " m long, more than 1e6 m "
                       "(max_pose_translation_m)");
    }
    if (end == std::string::npos)
      break;
    begin = end + 1;
  }
  return part;
}

} // namespace cad_tracking
} // namespace pcl
