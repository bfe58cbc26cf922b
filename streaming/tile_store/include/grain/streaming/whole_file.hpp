// Whole-file POSIX I/O for the tile store and the stages: tile files and the temporaries in DIR/tmp (buckets, rings,
// values, labels). Every call checked, every error naming the file. Not io::AtomicFile: temporaries are never
// outputs (a killed run's are discarded), and tiles are published through AtomicFile by their writer.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <span>
#include <vector>

#include "grain/core/status.hpp"

namespace grain::streaming::detail {

/// Creates or truncates `path` and writes `bytes`. Errors: Io.
Status write_whole_file(const std::filesystem::path& path, std::span<const std::byte> bytes);
/// Appends `bytes` to `path`, creating it if missing. Errors: Io.
Status append_to_file(const std::filesystem::path& path, std::span<const std::byte> bytes);

/// Reads the whole regular file into the span `size_for` returns for the file's size. Errors: Io (cannot open or
/// read, not a regular file, a span of another size than the file, the file shrank while read).
Status read_whole_file_into(const std::filesystem::path& path,
                            const std::function<std::span<std::byte>(std::uint64_t)>& size_for);
/// Reads a file of exactly out.size() bytes into `out`. Errors: those of read_whole_file_into().
Status read_exact_file(const std::filesystem::path& path, std::span<std::byte> out);
/// The whole file. Errors: those of read_whole_file_into().
Result<std::vector<std::byte>> read_whole_file(const std::filesystem::path& path);

}  // namespace grain::streaming::detail
