// Shared checks for the mesh reader tests: read bytes in memory and expect success or a precise failure.
#pragma once

#include <gtest/gtest.h>

#include <initializer_list>
#include <string>
#include <string_view>
#include <vector>

#include "support/mesh_files.hpp"

namespace grain::io {

/// Reads all triangles of `bytes` named `name`, failing the test with the message if reading fails.
inline std::vector<Triangle> read_ok(std::string_view bytes, const std::string& name, const MeshReadOptions& options = {}) {
  auto result = test::read_all_triangles(bytes, name, options);
  EXPECT_TRUE(result.ok()) << (result.ok() ? "" : result.error().message);
  return result.ok() ? result.value() : std::vector<Triangle>{};
}

/// Expects reading to fail with code `code` and a message containing every fragment.
inline void expect_failure(std::string_view bytes, const std::string& name, std::initializer_list<std::string_view> fragments,
                           ErrorCode code = ErrorCode::Malformed, const MeshReadOptions& options = {}) {
  auto result = test::read_all_triangles(bytes, name, options);
  ASSERT_FALSE(result.ok()) << "read " << result.value().size() << " triangles from a bad file";
  EXPECT_EQ(result.error().code, code) << result.error().message;
  for (std::string_view fragment : fragments) {
    EXPECT_NE(result.error().message.find(fragment), std::string::npos)
        << "'" << fragment << "' missing from: " << result.error().message;
  }
}

}  // namespace grain::io
