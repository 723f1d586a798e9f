#pragma once

// Private text helpers shared by the readers (not installed): one locale-independent number parser, so that every
// file format accepts and rejects the same spellings of a number.

#include <string>
#include <string_view>
#include <vector>

namespace pcl {
namespace cad_tracking {
namespace detail {

/** `text` without leading and trailing whitespace (space, tab, CR, LF, FF, VT). */
std::string trimmed(std::string_view text);

/** `text` in ASCII lower case. */
std::string lowerCase(std::string text);

/** The whitespace-separated words of `text`, in order. */
std::vector<std::string> splitWords(std::string_view text);

/** The extension of the file name in `path` including the dot, lower case ("" when there is none). */
std::string lowerCaseExtension(const std::string& path);

/** Parses the whole of `token` as a finite double. std::from_chars ignores the C locale (strtod would stop at the '.'
 * under a German locale); a single leading '+' is accepted because hand-written files use it. */
bool parseFiniteDouble(std::string_view token, double& value);

/** The numbers of `text`, separated by commas, semicolons or whitespace (a command-line pose or plane).
 * \throws std::invalid_argument "what: 'TOKEN' is not a finite number" for the first token that is not one */
std::vector<double> parseNumberList(const std::string& text, const std::string& what);

/** Parses the whole of `token` as an int, with the same rules as parseFiniteDouble(). */
bool parseInt(std::string_view token, int& value);

} // namespace detail
} // namespace cad_tracking
} // namespace pcl
