#include "fuzz_common.h"

#include <pcl/cad_tracking/common/input_error.h>

#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <string>
#include <vector>

namespace pcl_cad_tracking_fuzz {

namespace {

std::string
makeScratchDir()
{
  const char* tmp = std::getenv("TMPDIR");
  std::string pattern = std::string(tmp != nullptr && *tmp != '\0' ? tmp : "/tmp") + "/pcl_cad_tracking_fuzz.XXXXXX";
  std::vector<char> buffer(pattern.begin(), pattern.end());
  buffer.push_back('\0');
  if (mkdtemp(buffer.data()) == nullptr) {
    std::perror(("fuzz: mkdtemp " + pattern).c_str());
    std::abort();
  }
  return std::string(buffer.data());
}

void
removeScratchDir()
{
  std::error_code ignored;
  std::filesystem::remove_all(scratchDir(), ignored);
}

} // namespace

const std::string&
scratchDir()
{
  static const std::string dir = [] {
    std::string made = makeScratchDir();
    return made;
  }();
  static const bool registered = (std::atexit(removeScratchDir) == 0);
  (void)registered;
  return dir;
}

std::string
writeScratchFile(const std::string& name, const std::uint8_t* data, std::size_t size)
{
  const std::string path = scratchDir() + "/" + name;
  std::FILE* file = std::fopen(path.c_str(), "wb");
  if (file == nullptr || (size > 0 && std::fwrite(data, 1, size, file) != size) || std::fclose(file) != 0) {
    std::perror(("fuzz: cannot write " + path).c_str());
    std::abort();
  }
  return path;
}

void
copyFolderIntoScratch(const std::string& from, const std::string& name)
{
  std::error_code error;
  if (!std::filesystem::is_directory(from, error))
    return;
  std::filesystem::copy(from, scratchDir() + "/" + name, std::filesystem::copy_options::recursive, error);
}

namespace {

/** Inputs on which another project's parser, run in a child process (src/common/isolated_reader.h), crashed, hung
 * or ended without a result: no finding for libFuzzer (the library turned them into InputErrors), but counted, and
 * written at exit to the file $FUZZ_CONTAINED_FILE names (scripts/fuzz.sh reports the count). */
unsigned long contained_failures = 0;

void
writeContainedCount()
{
  const char* file_name = std::getenv("FUZZ_CONTAINED_FILE");
  if (file_name == nullptr || *file_name == '\0')
    return;
  if (std::FILE* file = std::fopen(file_name, "a")) {
    std::fprintf(file, "%lu\n", contained_failures);
    std::fclose(file);
  }
}

bool
endsWith(const std::string& text, const std::string& end)
{
  return text.size() >= end.size() && text.compare(text.size() - end.size(), end.size(), end) == 0;
}

/** Counts the InputErrors readIsolated() makes of a child's crash or hang. Judged by the whole problem text, from its
 * start: messages quote parts of the input, and the fuzzer, which sees these comparisons, soon learns to write
 * "... crashed on it ..." into its inputs (a first version that searched the message anywhere counted hundreds of
 * such quotes in ten minutes). No quote can start a problem text with a reader's name. */
void
countIfContained(const std::exception& error)
{
  static const bool registered = (std::atexit(writeContainedCount) == 0);
  (void)registered;
  const auto* input_error = dynamic_cast<const pcl::cad_tracking::InputError*>(&error);
  if (input_error == nullptr)
    return;
  const std::string& problem = input_error->problem();
  const bool by_a_reader = problem.rfind("VTK's ", 0) == 0 || problem.rfind("PCL's ", 0) == 0;
  const bool died = (problem.find(" crashed on it (signal ") != std::string::npos ||
                     problem.find(" ended without a result (exit status ") != std::string::npos) &&
                    endsWith(problem, "; the file is malformed");
  const bool hung = problem.find(" did not finish reading it within ") != std::string::npos &&
                    endsWith(problem, " s (stopped): a malformed file, or one far too large");
  if (by_a_reader && (died || hung))
    ++contained_failures;
}

} // namespace

void
expectInputErrors(const std::function<void()>& call)
{
  try {
    call();
  }
  catch (const std::exception& error) {
    // The reader rejected the input, which is what it must do with bad input.
    countIfContained(error);
  }
}

} // namespace pcl_cad_tracking_fuzz
