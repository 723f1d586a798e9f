#include "isolated_reader.h"

#include <pcl/cad_tracking/common/input_error.h>

#include <poll.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <fstream>
#include <new>
#include <stdexcept>
#include <string>

#if defined(__SANITIZE_ADDRESS__)
#define PCL_CAD_TRACKING_ISOLATED_READER_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define PCL_CAD_TRACKING_ISOLATED_READER_ASAN 1
#endif
#endif
#ifdef PCL_CAD_TRACKING_ISOLATED_READER_ASAN
#include <sanitizer/common_interface_defs.h>
#endif

namespace pcl {
namespace cad_tracking {
namespace detail {

namespace {

// The child's answer: one tag byte, then the result ('R'), or an InputError (line as i32, then the problem), or
// another exception's message ('E').
constexpr unsigned char tag_result = 'R';
constexpr unsigned char tag_input_error = 'I';
constexpr unsigned char tag_other_error = 'E';

/** The words for a std::bad_alloc or std::length_error in the child: its parsers size their arrays from the file's
 * counts, so either means that the counts are beyond the data or beyond the child's memory limit. */
constexpr const char* too_much_data =
    "it ran out of memory: the file declares more data than it holds, or than memory allows";

bool
writeAll(int fd, const unsigned char* data, std::size_t size)
{
  while (size > 0) {
    const ssize_t written = ::write(fd, data, size);
    if (written < 0 && errno == EINTR)
      continue;
    if (written <= 0)
      return false;
    data += written;
    size -= static_cast<std::size_t>(written);
  }
  return true;
}

/** The process's current address-space size in bytes (/proc/self/statm), 0 if unknown. */
std::uint64_t
currentAddressSpaceBytes()
{
  std::ifstream statm("/proc/self/statm");
  std::uint64_t pages = 0;
  if (!(statm >> pages))
    return 0;
  return pages * static_cast<std::uint64_t>(::sysconf(_SC_PAGESIZE));
}

#ifdef PCL_CAD_TRACKING_ISOLATED_READER_ASAN
[[noreturn]] void
childSanitizerDeath()
{
  ::_exit(70);
}
#endif

[[noreturn]] void
runChild(int fd, const std::function<std::vector<unsigned char>()>& read, std::uint64_t address_space_limit)
{
  // A crash ends the child at once, as a signal the parent reads: the handlers it inherited are the parent's (a crash
  // reporter's, a fuzzer's that would record the input as the parent's crash), and they must not run for it.
  for (const int signal_number : {SIGSEGV, SIGBUS, SIGABRT, SIGFPE, SIGILL, SIGTRAP}) {
    struct sigaction action {};
    action.sa_handler = SIG_DFL;
    sigemptyset(&action.sa_mask);
    ::sigaction(signal_number, &action, nullptr);
  }
#ifdef PCL_CAD_TRACKING_ISOLATED_READER_ASAN
  // Likewise a sanitizer's report in the child: it then calls the death callback the parent registered.
  __sanitizer_set_death_callback(childSanitizerDeath);
#endif
#ifndef PCL_CAD_TRACKING_ISOLATED_READER_ASAN
  if (address_space_limit > 0) {
    const rlimit limit{static_cast<rlim_t>(address_space_limit), static_cast<rlim_t>(address_space_limit)};
    ::setrlimit(RLIMIT_AS, &limit);
  }
#else
  (void)address_space_limit;
#endif
  std::vector<unsigned char> answer;
  try {
    std::vector<unsigned char> result = read();
    answer.reserve(result.size() + 1);
    answer.push_back(tag_result);
    answer.insert(answer.end(), result.begin(), result.end());
  } catch (const InputError& error) {
    answer.assign(1, tag_input_error);
    const std::int32_t line = error.line();
    const std::uint32_t path_size = static_cast<std::uint32_t>(error.path().size());
    appendBytes(answer, &line, 1);
    appendBytes(answer, &path_size, 1);
    appendBytes(answer, error.path().data(), error.path().size());
    appendBytes(answer, error.problem().data(), error.problem().size());
  } catch (const std::bad_alloc&) {
    // What() of these is library jargon ("std::bad_alloc", "vector::_M_default_append"); a reader that throws them
    // was sizing its arrays from the file's counts.
    answer.assign(1, tag_other_error);
    appendBytes(answer, too_much_data, std::strlen(too_much_data));
  } catch (const std::length_error&) {
    answer.assign(1, tag_other_error);
    appendBytes(answer, too_much_data, std::strlen(too_much_data));
  } catch (const std::exception& error) {
    answer.assign(1, tag_other_error);
    appendBytes(answer, error.what(), std::strlen(error.what()));
  } catch (...) {
    ::_exit(3);
  }
  ::_exit(writeAll(fd, answer.data(), answer.size()) ? 0 : 4);
}

std::string
describeStatus(int status)
{
  if (WIFSIGNALED(status)) {
    const int signal_number = WTERMSIG(status);
    const char* name = ::strsignal(signal_number);
    return "crashed on it (signal " + std::to_string(signal_number) + (name != nullptr ? std::string(", ") + name : "") +
           ")";
  }
  if (WIFEXITED(status))
    return "ended without a result (exit status " + std::to_string(WEXITSTATUS(status)) +
           ": a crash report, an allocation beyond its limit, or an abort)";
  return "ended without a result";
}

} // namespace

std::vector<unsigned char>
readIsolated(const std::string& path, const std::string& reader_name,
             const std::function<std::vector<unsigned char>()>& read, const IsolatedReadLimits& limits)
{
  int fds[2];
  if (::pipe(fds) != 0)
    throw std::runtime_error("readIsolated: pipe() failed: " + std::string(std::strerror(errno)));
  const std::uint64_t address_space_limit =
      limits.address_space_bytes > 0 ? currentAddressSpaceBytes() + limits.address_space_bytes : 0;
  const pid_t child = ::fork();
  if (child < 0) {
    ::close(fds[0]);
    ::close(fds[1]);
    throw std::runtime_error("readIsolated: fork() failed: " + std::string(std::strerror(errno)));
  }
  if (child == 0) {
    ::close(fds[0]);
    runChild(fds[1], read, address_space_limit);
  }
  ::close(fds[1]);

  // Read the answer as it comes (a large mesh does not fit the pipe's buffer), until the child closes its end.
  std::vector<unsigned char> answer;
  const auto deadline =
      std::chrono::steady_clock::now() + std::chrono::milliseconds(static_cast<long long>(limits.timeout_s * 1000.0));
  bool timed_out = false;
  std::vector<unsigned char> chunk(1 << 16);
  for (;;) {
    const auto left_ms =
        std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now()).count();
    if (left_ms <= 0) {
      timed_out = true;
      break;
    }
    pollfd ready{fds[0], POLLIN, 0};
    const int polled = ::poll(&ready, 1, static_cast<int>(std::min<long long>(left_ms, 1000)));
    if (polled < 0 && errno == EINTR)
      continue;
    if (polled == 0)
      continue;
    const ssize_t got = ::read(fds[0], chunk.data(), chunk.size());
    if (got < 0 && errno == EINTR)
      continue;
    if (got <= 0)
      break; // end of the answer (or a read error: judged by what arrived and the child's status)
    answer.insert(answer.end(), chunk.begin(), chunk.begin() + got);
  }
  ::close(fds[0]);
  if (timed_out)
    ::kill(child, SIGKILL);
  int status = 0;
  while (::waitpid(child, &status, 0) < 0 && errno == EINTR) {
  }
  if (timed_out)
    throw InputError(path, 0,
                     reader_name + " did not finish reading it within " + std::to_string(limits.timeout_s) +
                         " s (stopped): a malformed file, or one far too large");
  const bool exited_cleanly = WIFEXITED(status) && WEXITSTATUS(status) == 0;
  if (!exited_cleanly || answer.empty())
    throw InputError(path, 0, reader_name + " " + describeStatus(status) + "; the file is malformed");
  std::size_t offset = 1;
  if (answer[0] == tag_result)
    return std::vector<unsigned char>(answer.begin() + 1, answer.end());
  if (answer[0] == tag_input_error) {
    std::int32_t line = 0;
    std::uint32_t path_size = 0;
    std::string error_path;
    if (!takeBytes(answer, offset, &line, 1) || !takeBytes(answer, offset, &path_size, 1) ||
        path_size > answer.size() - offset)
      throw InputError(path, 0, reader_name + " gave a truncated answer");
    error_path.assign(answer.begin() + static_cast<std::ptrdiff_t>(offset),
                      answer.begin() + static_cast<std::ptrdiff_t>(offset + path_size));
    offset += path_size;
    throw InputError(error_path, line,
                     std::string(answer.begin() + static_cast<std::ptrdiff_t>(offset), answer.end()));
  }
  if (answer[0] == tag_other_error)
    throw InputError(path, 0, reader_name + " failed: " + std::string(answer.begin() + 1, answer.end()));
  throw InputError(path, 0, reader_name + " gave an answer of unknown kind");
}

} // namespace detail
} // namespace cad_tracking
} // namespace pcl
