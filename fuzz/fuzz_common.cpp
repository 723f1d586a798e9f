#include "fuzz_common.h"

#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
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

void
expectInputErrors(const std::function<void()>& call)
{
  try {
    call();
  }
  catch (const std::exception&) {
    // The reader rejected the input, which is what it must do with bad input.
  }
}

} // namespace pcl_cad_tracking_fuzz
