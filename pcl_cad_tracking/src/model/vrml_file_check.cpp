// VRML 2.0: the scan of what VTK's VRML importer would misread or crash on.

#include "cao_reader.h"
#include "model_file_checks.h"

#include "../common/text_parsing.h"

#include <pcl/cad_tracking/common/input_error.h>

#include <fstream>
#include <string>
#include <vector>

namespace pcl {
namespace cad_tracking {
namespace detail {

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
    std::string node;         // for '{': the node type before it (Coordinate, TextureCoordinate, ...)
    int dimension = 0;        // for a float list: numbers per entry (3, or 2 for texture coordinates)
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
                       std::all_of(word.begin() + 2, word.end(),
                                   [](char c) { return std::isxdigit(static_cast<unsigned char>(c)); });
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
        const int numbers =
            field == "point" || field == "vector"                                                                  ? 1
            : field == "coordIndex" || field == "normalIndex" || field == "colorIndex" || field == "texCoordIndex" ? 2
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

} // namespace detail
} // namespace cad_tracking
} // namespace pcl
