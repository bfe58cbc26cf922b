// The stages' small binary files (the elements stage's shapes and instances, the mask stage's weights): 8 magic
// bytes, a uint32 version, the payload, and a trailing hash_bytes() of everything before it; written atomically.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "grain/core/status.hpp"

namespace grain::streaming::detail {

/// Writes `bytes` (magic and version at their start, put there by the caller) with their hash appended, through
/// io::AtomicFile. Errors: Io naming the path.
Status write_checked_file(const std::filesystem::path& path, std::vector<std::byte> bytes);

/// The file's bytes without the hash, after checking the hash, the magic and the version. `kind` names the file
/// in the message for another magic ("a grain mask file"). Errors: those of read_whole_file(); Malformed naming the
/// file and offset (another magic, a hash that does not match); Unsupported (another version).
Result<std::vector<std::byte>> read_checked_file(const std::filesystem::path& path, const char (&magic)[8],
                                                 std::uint32_t version, const std::string& kind);

}  // namespace grain::streaming::detail
