// The stages' small checked binary files (checked_file.hpp).
#include "grain/streaming/checked_file.hpp"

#include <cstring>

#include "grain/io/atomic_file.hpp"
#include "grain/streaming/manifest.hpp"
#include "grain/streaming/whole_file.hpp"

namespace grain::streaming::detail {

Status write_checked_file(const std::filesystem::path& path, std::vector<std::byte> bytes) {
  const std::uint64_t hash = hash_bytes(bytes);
  const auto* h = reinterpret_cast<const std::byte*>(&hash);
  bytes.insert(bytes.end(), h, h + sizeof hash);
  auto file = io::AtomicFile::create(path);
  GRAIN_TRY(file);
  GRAIN_TRY(file.value().write(bytes));
  return file.value().commit();
}

Result<std::vector<std::byte>> read_checked_file(const std::filesystem::path& path, const char (&magic)[8],
                                                 std::uint32_t version, const std::string& kind) {
  auto bytes = read_whole_file(path);
  GRAIN_TRY(bytes);
  std::vector<std::byte>& b = bytes.value();
  if (b.size() < 8 + 4 + 8 || std::memcmp(b.data(), magic, 8) != 0) {
    return error_in(ErrorCode::Malformed, path.string(), "at offset 0: is not " + kind);
  }
  std::uint64_t stored = 0;
  std::memcpy(&stored, b.data() + b.size() - 8, 8);
  if (hash_bytes(std::span(b).first(b.size() - 8)) != stored) {
    return error_in(ErrorCode::Malformed, path.string(),
                    "at offset " + std::to_string(b.size() - 8) + ": the hash does not match the bytes (damaged)");
  }
  std::uint32_t found = 0;
  std::memcpy(&found, b.data() + 8, 4);
  if (found != version) {
    return error_in(ErrorCode::Unsupported, path.string(), "at offset 8: version " + std::to_string(found));
  }
  b.resize(b.size() - 8);
  return bytes;
}

}  // namespace grain::streaming::detail
