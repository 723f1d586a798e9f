// Legacy VTK (.vtk): the geometry parsed and its counts and ids checked before vtkPolyDataReader allocates from them.

#include "cao_reader.h"
#include "model_file_checks.h"

#include "../common/text_parsing.h"

#include <pcl/cad_tracking/common/input_error.h>
#include <pcl/cad_tracking/model/cad_model_io.h>

#include <algorithm>
#include <charconv>
#include <cstdint>
#include <fstream>
#include <iterator>
#include <string>
#include <utility>

namespace pcl {
namespace cad_tracking {
namespace detail {

namespace {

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
    const bool has_minor =
        i > 0 && i + 1 < version.size() && version[i] == '.' &&
        (std::isdigit(static_cast<unsigned char>(version[i + 1])) || version[i + 1] == '-' || version[i + 1] == '+');
    if (!has_minor)
      major_version_ = 0;
    version_text_ = version.substr(0, 20);
    requireLine("the title line");
    nextLine();
    requireLine("the line ASCII or BINARY");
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
    if (type != "polydata" && type != "structured_points" && type != "structured_grid" && type != "rectilinear_grid" &&
        type != "unstructured_grid")
      throw InputError(path_, dataset_line,
                       "malformed DATASET line: expected 'DATASET POLYDATA' (or another dataset type: "
                       "STRUCTURED_POINTS, STRUCTURED_GRID, RECTILINEAR_GRID, UNSTRUCTURED_GRID) alone on its line");
    if (type != "polydata")
      return; // another dataset type: loadCadModel() names it through VTK's generic reader
    if (atEnd())
      throw InputError(path_, dataset_line,
                       "the file ends on its DATASET line: a legacy VTK model holds POINTS and cells after it "
                       "(truncated?)");
    std::string keyword;
    while (!(keyword = detail::lowerCase(token())).empty()) {
      if (keyword == "points") {
        num_points_ = count("POINTS", max_cad_model_points, "max_cad_model_points");
        have_points_ = true;
        skipValues(num_points_ * 3, typeBytes(token()), "POINTS");
      } else if (keyword == "vertices" || keyword == "lines" || keyword == "polygons" || keyword == "triangle_strips") {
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
        fail("unexpected " + detail::quoteForMessage(keyword) +
             " in the polydata (expected POINTS, VERTICES, "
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

  /** Throws when the header ends before `what`: the file's last line had no line end, or there is no further line. */
  void requireLine(const char* what) const
  {
    if (atEnd())
      throw InputError(path_, line_ - 1,
                       std::string("the file ends after line ") + std::to_string(line_ - 1) + ", before " + what +
                           " of the legacy VTK header (lines: '# vtk DataFile Version N.M', a title, ASCII or "
                           "BINARY, DATASET POLYDATA)");
  }

  /** The next line, without its line end; "" at the end of the file, where at_ stays (not past the end: every
   * substr() after it must start within the content). */
  std::string nextLine()
  {
    const std::size_t end = std::min(content_.find('\n', at_), content_.size());
    std::string text = content_.substr(at_, end - at_);
    at_ = std::min(end + 1, content_.size());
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
        fail(what + " announces " + std::to_string(values) + " values but the file ends after " + std::to_string(i) +
             " (truncated?)");
      // VTK reads each value as a number and splits a malformed token ("0-0") into several, which shifts
      // everything after it: the next section's keyword would be read as data.
      if (!isDecimalNumber(text))
        fail(detail::quoteForMessage(text) + " (value " + std::to_string(i + 1) + " of " + what + ") is not a number");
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

} // namespace

void
validateLegacyVtk(const std::string& path)
{
  LegacyVtkValidator(path).validate();
}

} // namespace detail
} // namespace cad_tracking
} // namespace pcl
