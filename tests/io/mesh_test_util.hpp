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

/// Expects that, with drop_nonfinite, the mesh reads as exactly one triangle with one non-finite triangle dropped.
inline void expect_one_kept_one_nonfinite_dropped(std::string_view bytes, const std::string& name) {
  MeshReadOptions options;
  options.drop_nonfinite = true;
  auto reader = open_mesh_reader(test::byte_span(bytes), name, options);
  ASSERT_TRUE(reader.ok()) << reader.error().message;
  std::vector<Triangle> out(10);
  auto n = reader.value()->read(out);
  ASSERT_TRUE(n.ok()) << n.error().message;
  EXPECT_EQ(n.value(), 1u);
  EXPECT_EQ(reader.value()->stats().nonfinite_dropped, 1u);
}

}  // namespace grain::io
