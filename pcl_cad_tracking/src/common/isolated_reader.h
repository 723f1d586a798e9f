#pragma once

// Private to the readers: runs another project's parser of an untrusted file (VTK's PLY, OBJ, legacy VTK, VTP and
// VRML readers, PCL's PCD reader) in a child process, so that a file it crashes on, hangs on or allocates without end
// on becomes an InputError naming the file, not the end of the caller's process.
//
// Why: our own checks run before these parsers (model/model_file_checks.h, depth_frame_io.cpp) and catch every class of
// bad input found so far, but fuzzing keeps finding inputs that crash the parsers further in, in code of theirs that we
// cannot fix or check from outside (docs/RELIABILITY.md: vtkPLY::ply_close freeing a bad pointer, vtkVRMLImporter's
// parser dereferencing null, PCL's PCDReader overwriting its own heap). A child process is the boundary that holds
// whatever they do. Costs: one fork() per file read (measured in docs/RELIABILITY.md), the result copied back through
// a pipe.

#include <cstdint>
#include <cstring>
#include <functional>
#include <string>
#include <vector>

namespace pcl {
namespace cad_tracking {
namespace detail {

/** \brief Limits of an isolated read. */
struct IsolatedReadLimits
{
  double timeout_s = 60.0;                          ///< the child is killed after this long
  std::uint64_t address_space_bytes = 4ull << 30;   ///< added to the caller's current size as the child's RLIMIT_AS
};

/** \brief Runs `read` in a forked child and returns the bytes it returned. An InputError the child throws is thrown
 * here again (same path, line and problem); any other std::exception becomes an InputError with its message. A child
 * that dies by a signal, exits without a result, runs past `limits.timeout_s` or (outside AddressSanitizer builds,
 * whose shadow memory a limit would break) past its address-space limit gives an InputError naming `path` and
 * `reader_name` ("VTK's PLY reader") and what happened.
 * The child runs only `read`, on the calling thread, and ends with _exit(): no destructor, atexit handler or stream
 * flush of the parent's state runs in it. As after any fork() of a threaded process, a lock another thread held at
 * that moment stays held in the child: a reader needing it would wait there until the timeout (an InputError, not a
 * hang of the caller); glibc's malloc is made safe across fork() by glibc itself. */
std::vector<unsigned char> readIsolated(const std::string& path, const std::string& reader_name,
                                        const std::function<std::vector<unsigned char>()>& read,
                                        const IsolatedReadLimits& limits = {});

/** \brief Appends the raw bytes of trivially copyable values (for the results readIsolated() carries). */
template <typename T>
void
appendBytes(std::vector<unsigned char>& bytes, const T* values, std::size_t count)
{
  const std::size_t size = count * sizeof(T);
  if (size == 0)
    return;
  const std::size_t old_size = bytes.size();
  bytes.resize(old_size + size);
  std::memcpy(bytes.data() + old_size, values, size);
}

/** \brief Reads `count` values back from `bytes` at `offset` (advanced); false when too few bytes remain. */
template <typename T>
bool
takeBytes(const std::vector<unsigned char>& bytes, std::size_t& offset, T* values, std::size_t count)
{
  if (offset > bytes.size() || count > (bytes.size() - offset) / sizeof(T))
    return false;
  const std::size_t size = count * sizeof(T);
  if (size > 0)
    std::memcpy(values, bytes.data() + offset, size);
  offset += size;
  return true;
}

} // namespace detail
} // namespace cad_tracking
} // namespace pcl
