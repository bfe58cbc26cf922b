// The paper's band and seam in the plan stage: the walked patch handed to core/band_loops.hpp, its loops turned into
// the band's rings, its traced seam into the band's sides.
#include <algorithm>

#include "plan_internal.hpp"

namespace grain::streaming::plan_detail {

namespace {

BandPatch patch_of(const Band& band, std::span<const std::uint8_t> excluded) {
  BandPatch patch;
  patch.vertex_count = static_cast<std::uint32_t>(band.id.size());
  patch.triangles = band.triangles;
  patch.side.resize(band.triangles.size());
  for (std::size_t t = 0; t < band.triangles.size(); ++t) {
    const auto& tri = band.triangles[t];
    const bool left_out = excluded[tri[0]] || excluded[tri[1]] || excluded[tri[2]];
    const std::uint8_t side = band.triangle_side[t];
    patch.side[t] = side == 0 ? PatchSide::Region : side == 1 && !left_out ? PatchSide::Textured : PatchSide::Other;
  }
  return patch;
}

}  // namespace

std::optional<PaperBand> apply_paper_loops(Band& band, std::span<const std::uint8_t> excluded, std::int32_t loops) {
  PaperBand paper{patch_of(band, excluded), {}};
  // Loops 0 .. n - 1 become rings 1 .. n: loop 0 runs through the textured corners of the region's triangles.
  auto built = paper_band_loops(paper.patch, loops - 1);
  if (!built.ok()) return std::nullopt;
  paper.loops = std::move(built).value();
  for (std::size_t v = 0; v < band.ring.size(); ++v) {
    if (band.ring[v] == 0) continue;
    band.ring[v] = paper.loops.loop_of_vertex[v] >= 0 ? paper.loops.loop_of_vertex[v] + 1 : -1;
  }
  derive_band_edges(band);
  return paper;
}

std::optional<std::vector<std::uint8_t>> paper_seam_sides(const Band& band, const PaperBand& paper,
                                                          std::span<const double> node_error, std::int32_t m) {
  auto traced = trace_paper_seam(paper.patch, paper.loops, node_error, m);
  if (!traced.ok()) return std::nullopt;
  std::vector<std::uint8_t> is_new = std::move(traced.value().cut.is_new);
  for (std::size_t v = 0; v < band.ring.size(); ++v) {
    if (band.ring[v] == 0) is_new[v] = 1;
  }
  return is_new;
}

}  // namespace grain::streaming::plan_detail
