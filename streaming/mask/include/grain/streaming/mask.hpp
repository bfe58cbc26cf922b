// The mask stage (`--grain-only`, `--no-grain`, `--mask-fade`): which vertices the grain may move, and by how much
// of its depth. Runs after the label stage (the pull direction of draft masks is the label's); apply multiplies
// each vertex's offset by its weight. Out of core: one pass over the tiles for the grained set, rounds of a
// per-tile Dijkstra exchanging the border vertices' distances until none changes, one pass writing each tile's
// weights (DIR/tiles/mask/NNNNNN.bin) and DIR/tiles/mask.json.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "grain/core/mask.hpp"
#include "grain/core/status.hpp"
#include "grain/streaming/progress.hpp"
#include "grain/streaming/tile.hpp"

namespace grain::streaming {

inline constexpr std::string_view kMaskStage = "mask";
using grain::kDefaultMaskToleranceMm;

struct MaskOptions {
  std::filesystem::path work_dir;  ///< a folder whose label stage has finished
  /// Masks (core/mask.hpp's parse_mask()): a face is grained when some grain_only mask holds it (or there are
  /// none) and no no_grain mask does. A vertex is grained when all its faces are.
  std::vector<std::string> grain_only, no_grain;
  /// mm >= 0: the depth ramps from 0 at the grained set's border (its non-grained vertices) to full over this
  /// distance along the mesh's edges (smoothstep); 0: full depth up to the border.
  double fade_mm = 0;
  double mesh_tolerance_mm = kDefaultMaskToleranceMm;  ///< > 0
  std::uint64_t memory_budget_bytes = std::uint64_t{1} << 30;
  std::function<bool()> is_cancelled;
  /// Phases "grained", "fade N" (round N, over the tiles it revisits), "write", in tiles.
  ProgressCallback on_progress;
};

struct MaskParameters {
  std::vector<std::string> grain_only, no_grain;
  std::vector<std::uint64_t> mesh_hashes;  ///< mask_surface_hashes(): each mesh mask's file, the input for a group
  double fade_mm = 0;
  double mesh_tolerance_mm = kDefaultMaskToleranceMm;
  Vec3d eject{0, 0, 1};  ///< the label's, for draft masks
  friend bool operator==(const MaskParameters&, const MaskParameters&) = default;
};

/// One mask's area: the faces it holds.
struct MaskArea {
  std::string mask;
  bool grain_only = false;
  double area_mm2 = 0;
};

struct MaskRecord {
  MaskParameters parameters;
  double area_mm2 = 0;          ///< of every face
  double grained_area_mm2 = 0;  ///< of the grained faces
  std::vector<MaskArea> masks;
  std::uint64_t held_vertices = 0;   ///< weight 0: they do not move
  std::uint64_t faded_vertices = 0;  ///< 0 < weight < 1
  std::uint32_t fade_rounds = 0;     ///< rounds of the distance exchange until nothing changed
  double seconds = 0;
  std::uint64_t peak_rss_bytes = 0;
};

struct MaskReport {
  bool already_done = false;
  MaskRecord record;
};

/// Computes the weights. A group mask reads the input again (the manifest's path, its units), which must be the
/// file ingested (its hash), and keeps the faces of that group as a mesh mask would. Errors: InvalidArgument
/// (options, masks, a group the input does not have, listing its groups; a changed input; a folder without
/// labels), those of the mesh readers (a mask mesh, named), of the store, Io naming a file, Cancelled.
/// Memory: the mask meshes (about 60 B a triangle), 1 B per vertex of the part for the grained set, and the
/// distances of the vertices within the fade of the border (about 40 B each); tiles through the cache.
Result<MaskReport> mask_grain(const MaskOptions& options);

/// DIR/tiles/mask.json, read strictly. Errors: Io, Malformed naming the file and key.
Result<MaskRecord> read_mask_record(const std::filesystem::path& work_dir);
/// The weights below 1 of tile `id`'s owned vertices, ascending index (DIR/tiles/mask/NNNNNN.bin: magic GRAINMSK,
/// version 1, count, (index uint32, weight float32) pairs, trailing hash_bytes). Errors: Io, Malformed naming the
/// file and offset.
Result<std::vector<IndexedFloat>> read_tile_mask(const std::filesystem::path& work_dir, TileId id);
/// DIR/tiles/mask.json and DIR/tiles/mask.
std::filesystem::path mask_record_path(const std::filesystem::path& work_dir);
std::filesystem::path mask_tile_path(const std::filesystem::path& work_dir, TileId id);

}  // namespace grain::streaming
