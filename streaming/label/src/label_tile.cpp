// The label stage's per-tile primitives: triangle keys, binning normals, edge classes (interior, border, boundary,
// non-manifold), local components, and the per-triangle label files of DIR/tmp/label.
#include <algorithm>
#include <cstdio>
#include <cstring>
#include <map>
#include <string>

#include "grain/streaming/normals.hpp"
#include "grain/streaming/tile_edges.hpp"
#include "grain/streaming/whole_file.hpp"
#include "label_internal.hpp"

namespace grain::streaming::regions_detail {

TriangleKey triangle_key(Vec3f a, Vec3f b, Vec3f c) {
  std::array<PositionKey, 3> k{position_key(a), position_key(b), position_key(c)};
  std::sort(k.begin(), k.end());
  TriangleKey out{};
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) out[3 * i + j] = k[i][j];
  }
  return out;
}

void Measures::add(const Measures& m) {
  triangles += m.triangles;
  area += m.area;
  for (int i = 0; i < 3; ++i) {
    normal[i] += m.normal[i];
    centroid[i] += m.centroid[i];
  }
  key = std::min(key, m.key);
}

namespace {

// The corners rotated (orientation kept) so that the one with the smallest position key comes first: sums over
// them then have the same bits in every tiling.
std::array<std::uint32_t, 3> canonical_corners(const Tile& tile, const std::array<std::uint32_t, 3>& t) {
  int first = 0;
  for (int i = 1; i < 3; ++i) {
    if (position_key_less(position_key(tile.position(t[i])), position_key(tile.position(t[first])))) first = i;
  }
  return {t[first], t[(first + 1) % 3], t[(first + 2) % 3]};
}

// A binning normal shorter than this (three unit normals that nearly cancel) is replaced by the geometric normal.
constexpr double kMinNormalSum = 1e-6;

}  // namespace

Result<TriangleData> triangle_data(const Tile& tile, std::span<const Vec3f> ghost_normals,
                                   const std::filesystem::path& tile_path, NormalSource source) {
  const auto smoothed = tile.vertex_attribute<Vec3f>(kSmoothedNormalStream);
  if (!smoothed || smoothed->size() != tile.owned_count()) {
    return stage_missing_in(ErrorCode::Malformed, tile_path.string(),
                            "has no smoothed_normal stream of one value per owned vertex (made by the normals stage)",
                            kNormalsStage);
  }
  if (ghost_normals.size() != tile.ghost_count()) {
    return error_in(ErrorCode::Internal, tile_path.string(), "ghost normals do not match the tile's ghosts");
  }
  const auto vertex_normal = [&](std::uint32_t r) {
    return vec_cast<double>(r < tile.owned_count() ? (*smoothed)[r] : ghost_normals[r - tile.owned_count()]);
  };
  const std::size_t n = tile.triangle_count();
  TriangleData d;
  d.normal.resize(n);
  d.has_normal.assign(n, 0);
  d.area.assign(n, 0.0);
  d.centroid.resize(n);
  d.face_normal.assign(n, Vec3d{});
  for (std::size_t i = 0; i < n; ++i) {
    const auto c = canonical_corners(tile, tile.triangles[i]);
    const Vec3f p0 = tile.position(c[0]), p1 = tile.position(c[1]), p2 = tile.position(c[2]);
    d.centroid[i] = (vec_cast<double>(p0) + vec_cast<double>(p1) + vec_cast<double>(p2)) / 3.0;
    const auto area_vector = triangle_area_vector(p0, p1, p2);
    if (area_vector) {
      d.area[i] = norm(*area_vector) / 2;
      d.face_normal[i] = normalized(*area_vector);
    } else {
      ++d.degenerate;
    }
    if (source == NormalSource::Geometric && area_vector) {
      d.normal[i] = d.face_normal[i];
      d.has_normal[i] = 1;
      continue;
    }
    const Vec3d sum = vertex_normal(c[0]) + vertex_normal(c[1]) + vertex_normal(c[2]);
    const double length = norm(sum);
    if (length >= kMinNormalSum) {
      d.normal[i] = sum / length;
      d.has_normal[i] = 1;
    } else if (area_vector) {
      d.normal[i] = normalized(*area_vector);
      d.has_normal[i] = 1;
    } else {
      ++d.unbinned;
    }
  }
  return d;
}

std::vector<std::uint8_t> shared_flags(const Tile& tile, std::span<const std::uint32_t> shared_owned) {
  std::vector<std::uint8_t> flags(tile.vertex_count(), 0);
  for (const std::uint32_t v : shared_owned) flags[v] = 1;
  for (std::uint32_t g = tile.owned_count(); g < tile.vertex_count(); ++g) flags[g] = 1;
  return flags;
}

TileEdges tile_edges(const Tile& tile, std::span<const std::uint8_t> shared) {
  TileEdges out;
  for_each_tile_edge(tile, [&](std::uint32_t a, std::uint32_t b, std::span<const std::uint32_t> triangles) {
    const Vec3d d = vec_cast<double>(tile.position(a)) - vec_cast<double>(tile.position(b));
    const std::int64_t length = to_fixed(norm(d));
    if (shared[a] != 0 && shared[b] != 0) {
      std::uint64_t ga = tile.global_id(a).value, gb = tile.global_id(b).value;
      if (ga > gb) std::swap(ga, gb);
      for (const std::uint32_t t : triangles) out.border.push_back({ga, gb, tile.id, t, length, 0});
    } else if (triangles.size() == 1) {
      ++out.boundary_edges;
    } else if (triangles.size() == 2) {
      out.interior.push_back({triangles[0], triangles[1], length});
    } else {
      ++out.non_manifold_edges;
    }
  });
  std::sort(out.border.begin(), out.border.end(), [](const BorderSide& x, const BorderSide& y) {
    return x.a != y.a ? x.a < y.a : (x.b != y.b ? x.b < y.b : x.triangle < y.triangle);
  });
  return out;
}

std::vector<std::uint32_t> local_components(std::span<const std::uint64_t> key, std::span<const InteriorEdge> edges,
                                            std::uint32_t& count) {
  UnionFind uf(key.size());
  for (const InteriorEdge& e : edges) {
    if (key[e.t0] == key[e.t1]) uf.unite(e.t0, e.t1);
  }
  std::vector<std::uint32_t> root_id(key.size(), kNone), out(key.size());
  count = 0;
  for (std::uint32_t t = 0; t < key.size(); ++t) {
    const std::uint32_t r = uf.find(t);
    if (root_id[r] == kNone) root_id[r] = count++;
    out[t] = root_id[r];
  }
  return out;
}

void mark_creases(std::vector<InteriorEdge>& edges, const TriangleData& d, double crease_cos) {
  for (InteriorEdge& e : edges) e.crease = is_crease(d.face_normal[e.t0], d.face_normal[e.t1], crease_cos) ? 1 : 0;
}

std::vector<LocalBoundary> local_boundaries(std::span<const std::uint32_t> label, std::span<const InteriorEdge> edges) {
  std::map<std::pair<std::uint32_t, std::uint32_t>, std::pair<std::int64_t, std::int64_t>> sums;
  for (const InteriorEdge& e : edges) {
    const std::uint32_t a = label[e.t0], b = label[e.t1];
    if (a == b) continue;
    auto& [length, crease_length] = sums[{std::min(a, b), std::max(a, b)}];
    length += e.length;
    if (e.crease) crease_length += e.length;
  }
  std::vector<LocalBoundary> out;
  out.reserve(sums.size());
  for (const auto& [pair, lengths] : sums) out.push_back({pair.first, pair.second, lengths.first, lengths.second});
  return out;
}

// Canonical ids of union-find roots: roots ordered by the smallest key of their members.
std::vector<std::uint32_t> canonical_ids(UnionFind& uf, std::span<const TriangleKey> key, std::uint32_t& count) {
  const std::size_t n = uf.size();
  std::vector<TriangleKey> root_key(n, kMaxTriangleKey);
  for (std::uint32_t i = 0; i < n; ++i) {
    const std::uint32_t r = uf.find(i);
    root_key[r] = std::min(root_key[r], key[i]);
  }
  std::vector<std::uint32_t> roots;
  for (std::uint32_t i = 0; i < n; ++i) {
    if (uf.find(i) == i) roots.push_back(i);
  }
  std::sort(roots.begin(), roots.end(), [&](std::uint32_t a, std::uint32_t b) {
    return root_key[a] != root_key[b] ? root_key[a] < root_key[b] : a < b;
  });
  std::vector<std::uint32_t> id_of_root(n, kNone), out(n);
  for (std::uint32_t k = 0; k < roots.size(); ++k) id_of_root[roots[k]] = k;
  for (std::uint32_t i = 0; i < n; ++i) out[i] = id_of_root[uf.find(i)];
  count = static_cast<std::uint32_t>(roots.size());
  return out;
}

TileId BorderTable::tile_of(std::uint64_t side) const {
  const auto it = std::upper_bound(tile_begin.begin(), tile_begin.end(), side);
  return static_cast<TileId>(it - tile_begin.begin() - 1);
}

void BorderTable::set_labels(TileId tile, std::span<const std::uint32_t> label_of_triangle) {
  for (std::uint64_t s = tile_begin[tile]; s < tile_begin[tile + 1]; ++s) side_label[s] = label_of_triangle[side_triangle[s]];
}

BorderTable match_border(std::vector<std::vector<BorderSide>>& sides_per_tile, double crease_cos) {
  BorderTable table;
  table.tile_begin.push_back(0);
  std::vector<BorderSide> all;
  for (auto& sides : sides_per_tile) {
    for (const BorderSide& s : sides) {
      table.side_triangle.push_back(s.triangle);
      table.side_label.push_back(s.label);
      all.push_back(s);
    }
    table.tile_begin.push_back(all.size());
    sides = {};
  }
  std::vector<std::uint64_t> order(all.size());
  for (std::uint64_t i = 0; i < order.size(); ++i) order[i] = i;
  // Side indices follow tile order, so sorting by (ends, index) is deterministic.
  std::sort(order.begin(), order.end(), [&](std::uint64_t x, std::uint64_t y) {
    const BorderSide &p = all[x], &q = all[y];
    return p.a != q.a ? p.a < q.a : (p.b != q.b ? p.b < q.b : x < y);
  });
  for (std::size_t i = 0; i < order.size();) {
    std::size_t j = i + 1;
    while (j < order.size() && all[order[j]].a == all[order[i]].a && all[order[j]].b == all[order[i]].b) ++j;
    if (j - i == 1) {
      ++table.boundary_edges;
    } else if (j - i == 2) {
      const BorderSide &p = all[order[i]], &q = all[order[i + 1]];
      table.pairs.push_back({order[i], order[i + 1], p.length, is_crease(p.face_normal, q.face_normal, crease_cos)});
    } else {
      ++table.non_manifold_edges;
    }
    i = j;
  }
  return table;
}

std::filesystem::path label_tmp_dir(const std::filesystem::path& work_dir) { return work_dir / "tmp" / "label"; }

std::filesystem::path labels_path(const std::filesystem::path& work_dir, const char* kind, TileId tile) {
  char name[32];
  std::snprintf(name, sizeof name, "%06u.%s", static_cast<unsigned>(tile), kind);
  return label_tmp_dir(work_dir) / name;
}

Status write_labels(const std::filesystem::path& path, std::span<const std::uint32_t> values) {
  return detail::write_whole_file(path, std::as_bytes(values));
}

Result<std::vector<std::uint32_t>> read_labels(const std::filesystem::path& path, std::uint32_t count) {
  auto bytes = detail::read_whole_file(path);
  GRAIN_TRY(bytes);
  if (bytes.value().size() != std::uint64_t{count} * 4) {
    return error_in(ErrorCode::Malformed, path.string(),
                    "has " + std::to_string(bytes.value().size()) + " bytes, expected " +
                        std::to_string(std::uint64_t{count} * 4) + " (temporary changed by another process?)");
  }
  std::vector<std::uint32_t> values(count);
  if (count > 0) std::memcpy(values.data(), bytes.value().data(), bytes.value().size());
  return values;
}

}  // namespace grain::streaming::regions_detail
