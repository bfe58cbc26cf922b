// The manifest of a work folder (DIR/manifest.json): where the tiles came from, how they were made, the partition,
// per-tile counts and the stages done. Written last and atomically, so a finished manifest means complete tiles.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "grain/core/status.hpp"
#include "grain/streaming/partition.hpp"
#include "grain/streaming/tile.hpp"
#include "grain/streaming/work_folder.hpp"

namespace grain::streaming {

/// The manifest format version this grain writes and the only one it reads.
inline constexpr std::uint32_t kManifestVersion = 1;

/// The input file a work folder was made from: a change detector, not a proof of identity.
struct InputRecord {
  std::string path;                ///< as given on the command line
  std::uint64_t size_bytes = 0;
  std::uint64_t content_hash = 0;  ///< hash_file_contents() of its bytes
  friend bool operator==(const InputRecord&, const InputRecord&) = default;
};

/// The ingest parameters that decide the tiles' bytes (memory budget and threads do not).
struct IngestParameters {
  std::optional<double> edge_length_mm;  ///< refinement target; nullopt: no refinement
  std::string units = "mm";              ///< "mm", "in" or "m"
  double weld_tolerance_mm = 0.0;
  std::uint32_t tile_triangles = 0;
  bool drop_nonfinite = false;
  friend bool operator==(const IngestParameters&, const IngestParameters&) = default;
};

/// One tile as the manifest lists it.
struct TileRecord {
  TileId id = 0;
  Box3f bounds;
  std::uint32_t triangles = 0;
  std::uint32_t owned_vertices = 0;
  std::uint32_t ghosts = 0;
  std::uint64_t bytes = 0;  ///< size of its tile file
  friend bool operator==(const TileRecord&, const TileRecord&) = default;
};

/// Totals of an ingest.
struct IngestCounts {
  std::uint64_t input_triangles = 0;     ///< triangles the reader handed out (after dropping non-finite ones)
  std::uint64_t triangles = 0;           ///< triangles in the tiles
  std::uint64_t vertices = 0;            ///< owned vertices over all tiles (each vertex once)
  std::uint64_t merged_corners = 0;      ///< 3 * triangles - vertices
  std::uint64_t collapsed_dropped = 0;   ///< triangles with two corners at one welded position
  std::uint64_t nonfinite_dropped = 0;   ///< triangles with NaN/Inf coordinates (IngestOptions::drop_nonfinite)
  friend bool operator==(const IngestCounts&, const IngestCounts&) = default;
};

/// A stage of the pipeline recorded as finished ("ingest", later "normals", ...).
struct StageRecord {
  bool done = false;
  double seconds = 0.0;
  std::uint64_t peak_rss_bytes = 0;
  friend bool operator==(const StageRecord&, const StageRecord&) = default;
};

/// Everything DIR/manifest.json holds (docs/design.md §7, "Tile store and ingest", shows the JSON).
struct WorkManifest {
  InputRecord input;
  IngestParameters parameters;
  Box3f bbox;  ///< of all welded vertex positions, mm
  KdPartition partition;
  std::vector<TileRecord> tiles;  ///< tiles[i].id == i, one per partition leaf
  IngestCounts counts;
  std::map<std::string, StageRecord> stages;

  bool is_stage_done(const std::string& name) const {
    const auto it = stages.find(name);
    return it != stages.end() && it->second.done;
  }
};

/// Writes the manifest as JSON text through io::AtomicFile (complete or absent). Errors: Io naming the path.
Status write_manifest(const std::filesystem::path& work_dir, const WorkManifest& manifest);

/// Reads DIR/manifest.json strictly. Errors name the file: Io (missing, unreadable), Malformed ("PATH: byte N:
/// invalid JSON ..." for truncated or corrupt text; "PATH: missing key 'tiles[3].bytes'", "PATH: 'counts.triangles'
/// must be an unsigned integer", tile ids out of order, counts that do not add up, tile bounds unlike the
/// partition's leaf boxes, floats not exactly representable as float), Unsupported (another version).
/// Memory: about the file size times ten while parsing.
Result<WorkManifest> read_manifest(const std::filesystem::path& work_dir);

/// Fast 64-bit hash of a file's bytes (read in 4 MiB blocks); a change detector, not cryptographic. The value depends
/// only on the bytes. Errors: Io naming the path.
Result<std::uint64_t> hash_file_contents(const std::filesystem::path& path);

/// The content hash of a mesh input: hash_file_contents() of the file, and for a body list (io::is_body_list()) the
/// hashes of the list and of every body in order, mixed, so a changed body is a changed input. Errors: Io naming the
/// path, those of io::read_body_list().
Result<std::uint64_t> hash_input_contents(const std::filesystem::path& input);
/// The bytes of a mesh input: the file's size, or the list's and its bodies' together.
Result<std::uint64_t> input_size_bytes(const std::filesystem::path& input);

/// The same hash over bytes in memory (hash_file_contents(f) == hash_bytes(bytes of f)).
std::uint64_t hash_bytes(std::span<const std::byte> bytes);

}  // namespace grain::streaming
