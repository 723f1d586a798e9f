#pragma once

// Private to the model loaders: the checks that every reader (ours and VTK's) shares, kept in one
// place so that all formats report a missing, empty or unreadable file in the same words.

#include <string>
#include <string_view>

namespace pcl {
namespace cad_tracking {
namespace detail {

/** \brief Throws InputError naming `path` when it does not exist, is not a regular file, is empty, is larger than
 * max_cad_model_file_bytes or cannot be opened for reading. */
void requireReadableFile(const std::string& path);

/** \brief Throws InputError naming `path` when `unit_scale_m_per_unit` is not positive and finite. */
void requireValidUnitScale(const std::string& path, double unit_scale_m_per_unit);

/** \brief `text` made safe to quote in an error message: at most 60 characters, control bytes as '?'. */
std::string quoteForMessage(std::string_view text);

} // namespace detail
} // namespace cad_tracking
} // namespace pcl
