#include <pcl/cad_tracking/common/parallel.h>

#ifdef _OPENMP
#include <omp.h>
#endif

namespace pcl {
namespace cad_tracking {

int
parallelThreads()
{
#ifdef _OPENMP
  return omp_get_max_threads();
#else
  return 1;
#endif
}

bool
builtWithOpenMP()
{
#ifdef _OPENMP
  return true;
#else
  return false;
#endif
}

} // namespace cad_tracking
} // namespace pcl
