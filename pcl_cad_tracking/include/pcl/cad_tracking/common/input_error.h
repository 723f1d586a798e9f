#pragma once

#include <stdexcept>
#include <string>

namespace pcl {
namespace cad_tracking {

/** \brief The one exception type for unreadable input: a missing, empty, truncated or malformed file, or values in it
 * that cannot be right. what() reads "<path>:<line>: <problem>" (or "<path>: <problem>" when no line applies), the
 * way compilers report errors, so that a user can jump to the spot. */
class InputError : public std::runtime_error
{
public:
  /** \param[in] path the file the problem is in
   *  \param[in] line 1-based line number, or 0 when the problem is not tied to a line
   *  \param[in] problem what is wrong, in words a user can act on */
  InputError(const std::string& path, int line, const std::string& problem)
      : std::runtime_error(path + (line > 0 ? ":" + std::to_string(line) : std::string()) + ": " + problem)
      , path_(path)
      , line_(line)
      , problem_(problem)
  {}

  const std::string& path() const
  {
    return path_;
  }
  int line() const
  {
    return line_;
  }
  const std::string& problem() const
  {
    return problem_;
  }

private:
  std::string path_;
  int line_;
  std::string problem_;
};

} // namespace cad_tracking
} // namespace pcl
