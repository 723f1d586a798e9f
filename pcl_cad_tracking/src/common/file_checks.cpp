#include "file_checks.h"

#include <pcl/cad_tracking/common/input_error.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <system_error>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

namespace pcl {
namespace cad_tracking {
namespace detail {

namespace {

namespace fs = std::filesystem;

std::string
kindOf(fs::file_type type)
{
  switch (type) {
  case fs::file_type::fifo:
    return "a FIFO";
  case fs::file_type::character:
    return "a character device";
  case fs::file_type::block:
    return "a block device";
  case fs::file_type::socket:
    return "a socket";
  case fs::file_type::regular:
  case fs::file_type::directory:
  case fs::file_type::not_found:
  case fs::file_type::none:
    return "";
  default:
    return "a special file of unknown type";
  }
}

std::string
kindOfMode(mode_t mode)
{
  if (S_ISFIFO(mode))
    return "a FIFO";
  if (S_ISCHR(mode))
    return "a character device";
  if (S_ISBLK(mode))
    return "a block device";
  if (S_ISSOCK(mode))
    return "a socket";
  if (S_ISDIR(mode))
    return "a directory";
  return "a special file of unknown type";
}

std::string
tooLargeProblem(std::uint64_t size_bytes, const FileExpectation& expected)
{
  return "the file has " + std::to_string(size_bytes) + " bytes, more than the " + byteCountText(expected.max_bytes) +
         (expected.max_bytes_name != nullptr ? std::string(" (") + expected.max_bytes_name + ")" : std::string()) +
         " a " + expected.role + " may have";
}

/** Closes a POSIX descriptor on every path out of readRegularFile(). */
class Descriptor
{
public:
  explicit Descriptor(int fd)
      : fd_(fd)
  {}
  ~Descriptor()
  {
    if (fd_ >= 0)
      ::close(fd_);
  }
  Descriptor(const Descriptor&) = delete;
  Descriptor& operator=(const Descriptor&) = delete;
  int get() const
  {
    return fd_;
  }

private:
  int fd_;
};

} // namespace

std::string
specialFileKind(const std::string& path)
{
  std::error_code error;
  return kindOf(fs::status(path, error).type());
}

std::string
byteCountText(std::uint64_t bytes)
{
  constexpr std::uint64_t mib = std::uint64_t{1} << 20, gib = std::uint64_t{1} << 30;
  if (bytes >= gib && bytes % gib == 0)
    return std::to_string(bytes / gib) + " GiB";
  if (bytes >= mib && bytes % mib == 0)
    return std::to_string(bytes / mib) + " MiB";
  return std::to_string(bytes) + " bytes";
}

bool
somethingExistsAt(const std::string& path)
{
  std::error_code error;
  return fs::symlink_status(path, error).type() != fs::file_type::not_found && !error;
}

std::uint64_t
requireRegularFile(const std::string& path, const FileExpectation& expected)
{
  if (path.empty())
    throw InputError(path, 0, "no file name given");
  std::error_code error;
  // status() follows links: a link to /dev/zero is a character device here, as it is to open().
  const fs::file_status status = fs::status(path, error);
  if (status.type() == fs::file_type::not_found) {
    const bool dangling_link = fs::is_symlink(fs::symlink_status(path, error));
    throw InputError(path, 0,
                     dangling_link ? "cannot open the file: it is a symbolic link to a file that does not exist"
                                   : "cannot open the file: it does not exist");
  }
  if (error)
    throw InputError(path, 0, "cannot open the file: it cannot be accessed (" + error.message() + ")");
  if (fs::is_directory(status))
    throw InputError(path, 0, std::string("is a directory, not a ") + expected.role);
  if (!fs::is_regular_file(status)) {
    const fs::path target =
        fs::is_symlink(fs::symlink_status(path, error)) ? fs::read_symlink(path, error) : fs::path();
    throw InputError(path, 0,
                     "is " + kindOf(status.type()) +
                         (target.empty() ? std::string() : " (a symbolic link to " + target.string() + ")") +
                         ", not a regular file (a " + expected.role + " is read from a file on disk)");
  }
  const std::uintmax_t size_bytes = fs::file_size(path, error);
  if (error)
    throw InputError(path, 0, "cannot determine the file's size (" + error.message() + ")");
  if (size_bytes > expected.max_bytes)
    throw InputError(path, 0, tooLargeProblem(size_bytes, expected));
  if (size_bytes == 0 && !expected.may_be_empty)
    throw InputError(path, 0, "the file is empty");
  if (::access(path.c_str(), R_OK) != 0)
    throw InputError(path, 0, "cannot open the file for reading (check its permissions)");
  return static_cast<std::uint64_t>(size_bytes);
}

std::string
readRegularFile(const std::string& path, const FileExpectation& expected)
{
  requireRegularFile(path, expected);
  // O_NONBLOCK: should a FIFO have taken the file's place since the check, open() returns at once instead of waiting
  // for a writer; fstat() below then refuses it. On a regular file the flag changes nothing.
  const Descriptor fd(::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC));
  if (fd.get() < 0)
    throw InputError(path, 0, std::string("cannot open the file for reading (") + std::strerror(errno) + ")");
  struct stat info
  {
  };
  if (::fstat(fd.get(), &info) != 0)
    throw InputError(path, 0, std::string("cannot read the file's status (") + std::strerror(errno) + ")");
  if (!S_ISREG(info.st_mode))
    throw InputError(path, 0,
                     "is " + kindOfMode(info.st_mode) + ", not a regular file (a " + expected.role +
                         " is read from a file on disk)");
  const std::uint64_t size_bytes = static_cast<std::uint64_t>(info.st_size);
  if (size_bytes > expected.max_bytes)
    throw InputError(path, 0, tooLargeProblem(size_bytes, expected));
  std::string content;
  content.resize(static_cast<std::size_t>(size_bytes));
  std::size_t have = 0;
  // Up to one byte past the cap: a file that grew beyond it since fstat() is refused, not read on.
  const std::uint64_t limit = expected.max_bytes == UINT64_MAX ? expected.max_bytes : expected.max_bytes + 1;
  for (;;) {
    if (have == content.size()) {
      if (content.size() >= limit)
        break;
      content.resize(static_cast<std::size_t>(std::min<std::uint64_t>(limit, content.size() + 4096)));
    }
    const ssize_t got = ::read(fd.get(), &content[have], content.size() - have);
    if (got < 0 && errno == EINTR)
      continue;
    if (got < 0)
      throw InputError(path, 0, std::string("read error (") + std::strerror(errno) + ")");
    if (got == 0)
      break;
    have += static_cast<std::size_t>(got);
  }
  content.resize(have);
  if (have > expected.max_bytes)
    throw InputError(path, 0, tooLargeProblem(have, expected));
  if (have == 0 && !expected.may_be_empty)
    throw InputError(path, 0, "the file is empty");
  return content;
}

void
requireDirectory(const std::string& path, const char* role)
{
  std::error_code error;
  const fs::file_status status = fs::status(path, error);
  if (status.type() == fs::file_type::not_found)
    throw InputError(path, 0, std::string("does not exist; expected a ") + role);
  if (error)
    throw InputError(path, 0, "cannot be accessed (" + error.message() + ")");
  if (fs::is_directory(status))
    return;
  const std::string kind = fs::is_regular_file(status) ? std::string("a regular file") : kindOf(status.type());
  throw InputError(path, 0, "is " + kind + ", not a directory (a " + role + " is a folder)");
}

} // namespace detail
} // namespace cad_tracking
} // namespace pcl
