#pragma once

// Loading an optional component of the library on demand. The core library keeps its dependencies to PCL and Eigen;
// what needs VTK (the OpenGL renderer, VTK's model readers) or OpenNI2 (ONI files, live cameras) lives in component
// libraries that register themselves when loaded. A program that links such a component has it loaded at start; one
// that links only the core or io component (as a PCL pipeline might) and then asks for, say, the VTK renderer gets the
// component loaded here, from the folder the core library itself was loaded from, where the build tree and every
// install put all components. Private to the library.

#include <string>

namespace pcl {
namespace cad_tracking {
namespace detail {

/** Loads libpcl_cad_tracking_<component>.so.<major.minor> from the core library's folder (dlopen), unless it is
 * loaded already; its static initializers then register what it provides.
 * \return empty on success, else why not (the file that was tried and dlerror()'s words) */
std::string loadComponent(const std::string& component);

} // namespace detail
} // namespace cad_tracking
} // namespace pcl
