#pragma once

// A counting replacement of the global operator new, for the benchmarks' "allocations per frame" columns: every C++
// heap allocation in the process bumps allocation_count, so a stage's allocations are a difference of two readings.
// C allocations (Mesa's malloc) are not seen, so counts that include a VTK render are a lower bound.
// Include it in exactly one source file of a program (replacement functions must be defined once).

#include <atomic>
#include <cstdlib>
#include <new>

namespace pcl {
namespace cad_tracking {
namespace benchmark {
inline std::atomic<std::size_t> allocation_count{0};
} // namespace benchmark
} // namespace cad_tracking
} // namespace pcl

void*
operator new(std::size_t size)
{
  ++pcl::cad_tracking::benchmark::allocation_count;
  if (void* memory = std::malloc(size == 0 ? 1 : size))
    return memory;
  throw std::bad_alloc();
}

void*
operator new[](std::size_t size)
{
  ++pcl::cad_tracking::benchmark::allocation_count;
  if (void* memory = std::malloc(size == 0 ? 1 : size))
    return memory;
  throw std::bad_alloc();
}

void
operator delete(void* memory) noexcept
{
  std::free(memory);
}

void
operator delete[](void* memory) noexcept
{
  std::free(memory);
}

void
operator delete(void* memory, std::size_t) noexcept
{
  std::free(memory);
}

void
operator delete[](void* memory, std::size_t) noexcept
{
  std::free(memory);
}
