#pragma once

namespace pcl {
namespace cad_tracking {

/** \brief Threads the library's parallel loops use from the calling thread (OpenMP's current maximum: OMP_NUM_THREADS,
 * else one per core); 1 when the library was built without OpenMP. For benchmark and log reports. */
int parallelThreads();

/** \brief Whether the library was built with OpenMP. */
bool builtWithOpenMP();

} // namespace cad_tracking
} // namespace pcl
