// Whole-file I/O of a stage's temporaries (DIR/tmp/...): plain POSIX, every call checked. Not io::AtomicFile: they
// are never outputs, and a killed run's are discarded, never read.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <span>
#include <vector>

#include "grain/core/status.hpp"

namespace grain::streaming::detail {

/// Creates or truncates `path` and writes `bytes`. Errors: Io naming the file.
Status write_scratch_file(const std::filesystem::path& path, std::span<const std::byte> bytes);

/// Reads the whole file into the span `size_for` returns for the file's size; a span of another size refuses the
/// file. Errors: Io, Malformed (the size differs) naming the file.
Status read_scratch_file_into(const std::filesystem::path& path,
                              const std::function<std::span<std::byte>(std::uint64_t)>& size_for);

/// The whole file. Errors: Io naming the file.
Result<std::vector<std::byte>> read_scratch_file(const std::filesystem::path& path);

}  // namespace grain::streaming::detail
