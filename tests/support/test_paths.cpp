// Test paths from the environment CTest sets, and per-test scratch folders.
#include "support/test_paths.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <unistd.h>

namespace grain::test {

std::optional<std::filesystem::path> shared_data_dir() {
  const char* dir = std::getenv("GRAIN_SHARED_DATA");
  if (dir == nullptr) dir = GRAIN_SHARED_DATA_PATH;
  if (!std::filesystem::is_directory(dir)) return std::nullopt;
  return std::filesystem::path(dir);
}

std::optional<std::filesystem::path> shared_data_file(const std::string& relative) {
  const auto dir = shared_data_dir();
  if (!dir) return std::nullopt;
  std::filesystem::path file = *dir / relative;
  if (!std::filesystem::is_regular_file(file)) return std::nullopt;
  return file;
}

ScratchDir::ScratchDir() {
  static std::atomic<int> counter{0};
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::string name = info != nullptr ? std::string(info->test_suite_name()) + "." + info->name() : "grain";
  for (char& c : name) {
    if (c == '/') c = '_';
  }
  path_ = std::filesystem::temp_directory_path() /
          ("grain-test-" + name + "-" + std::to_string(::getpid()) + "-" + std::to_string(counter++));
  std::filesystem::remove_all(path_);
  std::filesystem::create_directories(path_);
}

ScratchDir::~ScratchDir() {
  std::error_code ignored;
  std::filesystem::remove_all(path_, ignored);
}

}  // namespace grain::test
