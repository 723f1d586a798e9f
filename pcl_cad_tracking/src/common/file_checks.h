#pragma once

// Private to the readers (not installed): the one check every file the library reads passes before it is opened.
//
// Why before: opening a FIFO for reading blocks until a writer comes (pcl_cad_track waited for ever on a FIFO
// groundtruth.txt), a device such as /dev/zero never ends (line readers then allocated until memory ran out), a
// directory opens as a stream of 2^63 - 1 bytes, and a multi-gigabyte file where a few kilobytes belong (a sparse
// file, a wrong path) is read whole before anything can say it is wrong. The file's type and size are known from
// stat() without opening it, so every one of these is refused in microseconds, in words naming the file.

#include <cstdint>
#include <string>

namespace pcl {
namespace cad_tracking {
namespace detail {

/** \brief What a reader expects of the file it is given. */
struct FileExpectation
{
  /** The file's role, in messages: "is a directory, not a ground-truth file". */
  const char* role = "file";
  /** Larger files are refused before they are opened; the message states this number (UINT64_MAX: no cap, for
   * binary recordings read by seeking, never whole). */
  std::uint64_t max_bytes = UINT64_MAX;
  /** The public constant that holds max_bytes ("max_pose_file_bytes"), named beside the number so that a user can
   * find why; nullptr where there is none. */
  const char* max_bytes_name = nullptr;
  /** An empty file is a valid one of this kind (else it is refused as "the file is empty"). */
  bool may_be_empty = false;
};

/** \brief "a FIFO", "a character device", ... for the type of what `path` names (links followed); "" for a regular
 * file, a directory or nothing. */
std::string specialFileKind(const std::string& path);

/** \brief A byte count in the unit a person reads: "256 MiB", "1 GiB", "1000 bytes". */
std::string byteCountText(std::uint64_t bytes);

/** \brief Whether anything is at `path`, of any type (a FIFO or a device too; links followed, a dangling one counts).
 * Optional files found by name (a TUM folder's depth_camera.yaml, an ONI recording's sidecar) are looked for with
 * this, not with is_regular_file(), so that a FIFO in their place is refused in words by the reader rather than
 * skipped without one. */
bool somethingExistsAt(const std::string& path);

/** \brief Checks, without opening it, that `path` names an existing regular file (symbolic links followed) of at most
 * `expected.max_bytes` bytes, and not an empty one unless `expected.may_be_empty`. Returns its size in bytes.
 * \throws InputError naming `path` otherwise: "cannot open the file: it does not exist", "is a directory, not a
 * <role>", "is a FIFO, not a regular file (a <role> is read from a file on disk)", "the file has N bytes, more than
 * the 256 MiB (max_...) a <role> may have", "the file is empty". */
std::uint64_t requireRegularFile(const std::string& path, const FileExpectation& expected);

/** \brief requireRegularFile(), then the whole file read into a string; the read stops one byte past the cap, so a
 * file that grew meanwhile (or was swapped for a device) costs no more memory than the cap. The file is opened
 * with O_NONBLOCK and checked again through the open descriptor, so a FIFO put there after the check cannot block.
 * \throws InputError naming `path` as requireRegularFile() does, and on a read error. */
std::string readRegularFile(const std::string& path, const FileExpectation& expected);

/** \brief Checks that `path` names an existing directory (links followed).
 * \throws InputError naming `path`: "does not exist", "is a FIFO, not a directory (a <role> is a folder)". */
void requireDirectory(const std::string& path, const char* role);

} // namespace detail
} // namespace cad_tracking
} // namespace pcl
