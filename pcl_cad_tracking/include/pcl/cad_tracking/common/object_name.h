#pragma once

#include <algorithm>
#include <string>

namespace pcl {
namespace cad_tracking {

/** \brief An object's name in a scene of several: one or more of [A-Za-z0-9_.-]. Names become parts of file names
 * (trajectory_NAME_tum.txt) and columns of a CSV file, so nothing else is allowed: no separator, space or comma. */
inline bool
isObjectName(const std::string& name)
{
  return !name.empty() && std::all_of(name.begin(), name.end(), [](char c) {
           return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' ||
                  c == '.' || c == '-';
         });
}

} // namespace cad_tracking
} // namespace pcl
