#pragma once

// Shared by the test files: a scratch directory per test and the check that bad input raises an InputError naming
// the file.

#include <pcl/cad_tracking/common/input_error.h>

#include <gtest/gtest.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <vector>

#include <unistd.h>

namespace pcl {
namespace cad_tracking {
namespace test {

/** A fixture with an empty scratch directory per test (named after the process and the test), removed afterwards. */
class ScratchDirectoryTest : public ::testing::Test
{
protected:
  void SetUp() override
  {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = std::filesystem::temp_directory_path() /
           ("pcl_cad_tracking_" + std::to_string(::getpid()) + "_" + info->test_suite_name() + "_" + info->name());
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }

  void TearDown() override
  {
    std::filesystem::remove_all(dir_);
  }

  std::string path(const std::string& name) const
  {
    return (dir_ / name).string();
  }

  std::string write(const std::string& name, const std::vector<std::uint8_t>& bytes) const
  {
    std::ofstream(path(name), std::ios::binary)
        .write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
    return path(name);
  }

  std::string write(const std::string& name, const std::string& text) const
  {
    return write(name, std::vector<std::uint8_t>(text.begin(), text.end()));
  }

  std::filesystem::path dir_;
};

/** Runs `function`, expecting an InputError whose path is `path` and whose message names the file; returns it for
 * further checks. */
inline InputError
expectInputError(const std::function<void()>& function, const std::string& path)
{
  try {
    function();
  } catch (const InputError& error) {
    const std::string file_name = std::filesystem::path(path).filename().string();
    EXPECT_NE(std::string(error.what()).find(file_name), std::string::npos) << error.what();
    EXPECT_EQ(error.path(), path);
    return error;
  } catch (const std::exception& error) {
    ADD_FAILURE() << "expected InputError, got " << error.what();
    return InputError(path, 0, "wrong exception");
  }
  ADD_FAILURE() << "expected InputError for " << path;
  return InputError(path, 0, "no exception");
}

inline bool
contains(const InputError& error, const std::string& text)
{
  return std::string(error.what()).find(text) != std::string::npos;
}

/** The comma-separated fields of one line of pcl_cad_track's frames.csv (which quotes nothing: commas in a failure
 * message are written as ';'); an empty last field is dropped, as std::getline does. */
inline std::vector<std::string>
csvFields(const std::string& line)
{
  std::vector<std::string> fields;
  std::istringstream stream(line);
  for (std::string field; std::getline(stream, field, ',');)
    fields.push_back(field);
  return fields;
}

} // namespace test
} // namespace cad_tracking
} // namespace pcl
