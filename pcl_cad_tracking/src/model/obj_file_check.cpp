// OBJ: the indices of faces, lines and points checked against what the file defines, before vtkOBJReader uses them.

#include "cao_reader.h"
#include "model_file_checks.h"

#include "../common/text_parsing.h"

#include <pcl/cad_tracking/common/input_error.h>
#include <pcl/cad_tracking/model/cad_model_io.h>

#include <array>
#include <charconv>
#include <cstdint>
#include <fstream>
#include <string>

namespace pcl {
namespace cad_tracking {
namespace detail {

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
                                          : "the file defines " + std::to_string(available) + " " + plural_names[kind] +
                                                " (indices 1 to " + std::to_string(available) +
                                                ", or -1 for the last one defined)"));
      }
    }
  }
}

} // namespace detail
} // namespace cad_tracking
} // namespace pcl
