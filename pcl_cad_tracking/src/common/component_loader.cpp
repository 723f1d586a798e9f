#include "component_loader.h"

#include <dlfcn.h>

#include <mutex>
#include <string>

#ifndef PCL_CAD_TRACKING_SOVERSION
#error "PCL_CAD_TRACKING_SOVERSION (major.minor) is defined by pcl_cad_tracking/CMakeLists.txt"
#endif

namespace pcl {
namespace cad_tracking {
namespace detail {

namespace {

/** The folder of the shared object holding this function (the core library), with a trailing slash. */
std::string
coreLibraryFolder()
{
  Dl_info info{};
  if (dladdr(reinterpret_cast<void*>(&coreLibraryFolder), &info) == 0 || info.dli_fname == nullptr)
    return std::string();
  const std::string path = info.dli_fname;
  const std::size_t slash = path.rfind('/');
  return slash == std::string::npos ? std::string() : path.substr(0, slash + 1);
}

} // namespace

std::string
loadComponent(const std::string& component)
{
  static std::mutex mutex;
  const std::lock_guard<std::mutex> lock(mutex);
  const std::string file_name =
      "libpcl_cad_tracking_" + component + ".so." + std::string(PCL_CAD_TRACKING_SOVERSION);
  // RTLD_NOLOAD: already in the process (linked by the program): its initializers have run.
  if (void* loaded = dlopen(file_name.c_str(), RTLD_NOW | RTLD_NOLOAD)) {
    dlclose(loaded);
    return std::string();
  }
  const std::string path = coreLibraryFolder() + file_name;
  // Never closed: what it registered must outlive every object made through it.
  if (dlopen(path.c_str(), RTLD_NOW | RTLD_GLOBAL) != nullptr)
    return std::string();
  const char* error = dlerror();
  return "cannot load the " + component + " component " + path + ": " + (error ? error : "unknown error");
}

} // namespace detail
} // namespace cad_tracking
} // namespace pcl
