// Procedural demo grains: seamless, deterministic leather-like and cellular height maps (`grain gen texture`).
#pragma once

#include <cstdint>
#include <optional>
#include <string_view>

#include "grain/core/height_map.hpp"
#include "grain/core/status.hpp"

namespace grain {

/// Which pattern make_procedural_grain draws.
enum class ProceduralGrainKind {
  Leather,  ///< irregular rounded pebbles between creases, directional wrinkles, fine pores/noise
  Cells,    ///< a clean cellular (Voronoi) pattern: flat-topped cells with grooves between them
};

/// "leather" / "cells".
std::string_view procedural_grain_kind_name(ProceduralGrainKind kind);
/// The kind named `name` (as printed by procedural_grain_kind_name), or nullopt.
std::optional<ProceduralGrainKind> parse_procedural_grain_kind(std::string_view name);

/// Parameters of a procedural grain. All physical sizes are in mm, so the same options give the same-looking relief
/// at any resolution (the pitch decides how many pixels a cell covers).
struct ProceduralGrainOptions {
  ProceduralGrainKind kind = ProceduralGrainKind::Leather;
  std::int32_t size_px = 1024;    ///< the map is size_px x size_px; 1 .. kMaxSizePx
  double pixel_pitch_mm = 0.05;   ///< mm per pixel, > 0
  std::uint64_t seed = 1;         ///< every seed gives a different, reproducible pattern
  double cell_size_mm = 0.5;      ///< typical cell (pebble) diameter, > 0

  static constexpr std::int32_t kMaxSizePx = 16384;
};

/// Makes a size_px x size_px height map of the chosen grain with the given pixel pitch.
///
/// - Heights lie in [0, 1] with min exactly 0 and max exactly 1 (high = raised grain, low = creases); only a map
///   too small to hold a pattern (a 1 x 1 map) is constant, and then all 0.
/// - Seamless: every noise layer is periodic with the image size, so the map tiles with Wrap::Repeat. For that the
///   number of cells across the image is rounded to an integer (at least 1), and cells are kept at least 3 px wide,
///   so the realised cell size can differ a little from cell_size_mm.
/// - Deterministic: the bytes depend only on the options, not on the thread count (rows run in parallel with TBB;
///   each pixel is a pure function of (x, y, seed) built from integer hashing, without shared RNG state).
/// Memory: the map (4 * size_px^2 bytes) plus small per-seed lattice tables. Thread-safe (no global state).
/// Errors: InvalidArgument for a size outside 1..kMaxSizePx or a non-positive / non-finite pitch or cell size;
/// TooLarge if the map cannot be allocated.
Result<HeightMap> make_procedural_grain(const ProceduralGrainOptions& options);

}  // namespace grain
