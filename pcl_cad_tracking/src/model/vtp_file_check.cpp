// VTK XML polydata (.vtp): the counts of each Piece checked against the caps before vtkXMLPolyDataReader allocates.

#include "cao_reader.h"
#include "model_file_checks.h"

#include "../common/text_parsing.h"

#include <pcl/cad_tracking/common/input_error.h>
#include <pcl/cad_tracking/model/cad_model_io.h>

#include <algorithm>
#include <charconv>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <iterator>
#include <string>
#include <system_error>

namespace pcl {
namespace cad_tracking {
namespace detail {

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
                         std::string(attribute) + "=\"" + value + "\" of a Piece is more than " + std::to_string(cap) +
                             (points ? " (max_cad_model_points)" : " (max_cad_model_cells)"));
    }
  }
}

} // namespace detail
} // namespace cad_tracking
} // namespace pcl
