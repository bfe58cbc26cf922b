// Where tests find the shared real-world data, and a fresh scratch folder.
#pragma once

#include <filesystem>
#include <optional>
#include <string>

namespace grain::test {

/// ../shared/data (from GRAIN_SHARED_DATA), or nullopt when it is absent: tests that need it GTEST_SKIP().
std::optional<std::filesystem::path> shared_data_dir();

/// The path of a file under shared data, or nullopt when shared data or the file is absent.
std::optional<std::filesystem::path> shared_data_file(const std::string& relative);

/// A new empty folder for this test, removed when the object goes out of scope.
class ScratchDir {
 public:
  ScratchDir();
  ~ScratchDir();
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;
  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

 private:
  std::filesystem::path path_;
};

}  // namespace grain::test
