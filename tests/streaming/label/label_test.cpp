// The label stage: the paper's cap bound on the 1/8 sphere, the same regions at any tile size / thread count /
// budget with ids ordered by their smallest triangle, parts, the longest-boundary merge, the max-extent split,
// non-manifold edges, unbinned triangles, resuming, and the strict region table.
#include "grain/streaming/label.hpp"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <atomic>
#include <bit>
#include <cmath>
#include <fstream>
#include <map>
#include <numbers>
#include <set>

#include "grain/io/stl_writer.hpp"
#include "grain/streaming/normals.hpp"
#include "grain/streaming/tile_store.hpp"
#include "streaming/ingest_test_util.hpp"
#include "streaming/stage_test_util.hpp"
#include "support/mesh_files.hpp"
#include "support/sanitizers.hpp"
#include "support/test_paths.hpp"

namespace grain::streaming {
namespace {

using test::ScratchDir;
using namespace test_util;

constexpr double kPi = std::numbers::pi;

// The paper's bins (most tests here are about them); chart tests set RegionMode::Charts.
LabelOptions label_options(const std::filesystem::path& work, std::string_view bins = "latlong:4x8") {
  LabelOptions o;
  o.work_dir = work;
  o.regions = RegionMode::Bins;
  auto spec = parse_bin_spec(bins);
  EXPECT_TRUE(spec.ok());
  o.bins = spec.value();
  return o;
}

LabelOptions chart_options(const std::filesystem::path& work) {
  LabelOptions o;
  o.work_dir = work;
  o.regions = RegionMode::Charts;
  return o;
}

Result<LabelReport> label(const LabelOptions& o, int threads = 2) {
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(threads));
  return label_regions(o);
}

using Key = std::array<std::uint32_t, 9>;

Key key_of(const std::array<Vec3f, 3>& p) {
  std::array<std::array<std::uint32_t, 3>, 3> k;
  for (int i = 0; i < 3; ++i) {
    k[i] = {std::bit_cast<std::uint32_t>(p[i].x), std::bit_cast<std::uint32_t>(p[i].y), std::bit_cast<std::uint32_t>(p[i].z)};
  }
  std::sort(k.begin(), k.end());
  Key out;
  for (int i = 0; i < 9; ++i) out[i] = k[i / 3][i % 3];
  return out;
}

struct Labelled {
  std::array<Vec3f, 3> corners;
  std::int32_t region = -1;
  std::int32_t bin = -1;
};

// Every triangle of the tiles with its streams, by triangle key.
std::map<Key, Labelled> read_labels(const std::filesystem::path& work) {
  std::map<Key, Labelled> out;
  auto store = TileStore::open(work, 64 << 20);
  EXPECT_TRUE(store.ok());
  if (!store.ok()) return out;
  for (TileId id = 0; id < store.value().tile_count(); ++id) {
    auto tile = store.value().tile(id);
    EXPECT_TRUE(tile.ok());
    if (!tile.ok()) return out;
    const Tile& t = *tile.value();
    const auto region = t.triangle_attribute<std::int32_t>(kRegionStream);
    const auto bin = t.triangle_attribute<std::int32_t>(kBinStream);
    EXPECT_TRUE(region && bin) << "tile " << id << " lacks the label streams";
    if (!region || !bin) return out;
    for (std::uint32_t i = 0; i < t.triangle_count(); ++i) {
      const auto& tri = t.triangles[i];
      Labelled l{{t.position(tri[0]), t.position(tri[1]), t.position(tri[2])}, (*region)[i], (*bin)[i]};
      EXPECT_TRUE(out.emplace(key_of(l.corners), l).second);
    }
  }
  return out;
}

// Edge-connected components (edges of exactly two triangles) of a set of triangles, as a count.
std::size_t component_count(const std::vector<std::array<Vec3f, 3>>& triangles) {
  std::map<std::pair<std::array<std::uint32_t, 3>, std::array<std::uint32_t, 3>>, std::vector<std::size_t>> edges;
  const auto k = [](Vec3f p) {
    return std::array{std::bit_cast<std::uint32_t>(p.x), std::bit_cast<std::uint32_t>(p.y), std::bit_cast<std::uint32_t>(p.z)};
  };
  for (std::size_t t = 0; t < triangles.size(); ++t) {
    for (int i = 0; i < 3; ++i) {
      auto a = k(triangles[t][i]), b = k(triangles[t][(i + 1) % 3]);
      if (b < a) std::swap(a, b);
      edges[{a, b}].push_back(t);
    }
  }
  std::vector<std::size_t> parent(triangles.size());
  for (std::size_t i = 0; i < parent.size(); ++i) parent[i] = i;
  const std::function<std::size_t(std::size_t)> find = [&](std::size_t i) { return parent[i] == i ? i : parent[i] = find(parent[i]); };
  for (const auto& [edge, ts] : edges) {
    if (ts.size() == 2) parent[find(ts[0])] = find(ts[1]);
  }
  std::set<std::size_t> roots;
  for (std::size_t i = 0; i < parent.size(); ++i) roots.insert(find(i));
  return roots.size();
}

const RegionRecord* region_with_bin(const RegionsRecord& r, std::int32_t bin) {
  const RegionRecord* best = nullptr;
  for (const RegionRecord& g : r.regions) {
    if (g.bin == bin && (best == nullptr || g.area_mm2 > best->area_mm2)) best = &g;
  }
  return best;
}

// ---- The paper's figure ----

TEST(Regions, OctantCapReproducesThePaperBoundsAndTheDefaultProjectionMeasuresNoWorse) {
  ScratchDir dir;
  write_demo_part(dir / "octant.stl", DemoShape::Octant, 0.1);
  ingest_and_normals(dir / "octant.stl", dir / "w", 1u << 16);
  LabelOptions o = label_options(dir / "w", "latlong:4x8");
  o.projection = ProjectionRule::Paper;
  auto paper = label(o);
  ASSERT_TRUE(paper.ok()) << paper.error().message;
  const RegionRecord* cap = region_with_bin(paper.value().record, 0);
  ASSERT_NE(cap, nullptr);
  ASSERT_TRUE(cap->elongation_bound_percent && cap->elongation_max_percent && cap->elongation_bound2_percent);
  EXPECT_EQ(std::round(*cap->elongation_bound_percent * 10) / 10, 8.2);  // (1/cos 22.5° - 1)·100
  EXPECT_NEAR(*cap->elongation_max_percent, *cap->elongation_bound_percent, 0.5);
  EXPECT_LE(*cap->elongation_max_percent, *cap->elongation_bound_percent + 1e-9);
  EXPECT_NEAR(cap->normal.z, 1.0, 1e-12);  // the paper projects the cap along its bin centre
  EXPECT_EQ(paper.value().record.regions.size(), 7u);  // the cap, and two cells in each of bands 1-3

  o.projection = kDefaultProjection;
  auto fallback = label(o);
  ASSERT_TRUE(fallback.ok()) << fallback.error().message;
  const RegionRecord* default_cap = region_with_bin(fallback.value().record, 0);
  ASSERT_NE(default_cap, nullptr);
  EXPECT_LE(*default_cap->elongation_max_percent, *cap->elongation_max_percent);
  for (std::size_t i = 0; i < fallback.value().record.regions.size(); ++i) {
    EXPECT_LE(*fallback.value().record.regions[i].elongation_max_percent,
              *paper.value().record.regions[i].elongation_max_percent + 1e-9) << "region " << i;
  }

  o.bins = parse_bin_spec("latlong:12x12").value();
  auto fine = label(o);
  ASSERT_TRUE(fine.ok()) << fine.error().message;
  const RegionRecord* fine_cap = region_with_bin(fine.value().record, 0);
  ASSERT_NE(fine_cap, nullptr);
  EXPECT_EQ(std::round(*fine_cap->elongation_bound2_percent * 10) / 10, 1.2);  // the paper's 1.2 %
}

// ---- Determinism and ids ----

TEST(Regions, SameRegionsAtEveryTileSizeThreadCountAndBudgetWithIdsInTriangleKeyOrder) {
  ScratchDir dir;
  write_jittered_demo_part(dir / "box.stl", DemoShape::Box, test::kUnderAddressSanitizer ? 2.5 : 1.5);
  struct Run {
    std::uint32_t tile_triangles;
    int threads;
    std::uint64_t memory;
  };
  const Run runs[] = {{kMinTileTriangles, 1, std::uint64_t{1} << 30},
                      {kMinTileTriangles, 2, kMinLabelMemoryBytes},
                      {kMaxTileTriangles, 2, std::uint64_t{1} << 30}};
  for (const char* bins : {"healpix:2", "latlong:12x12", "charts"}) {
    std::vector<std::map<Key, Labelled>> labels;
    std::vector<RegionsRecord> records;
    for (const Run& run : runs) {
      const std::filesystem::path work = dir / (std::string(bins).substr(0, 4) + std::to_string(&run - runs));
      ingest_and_normals(dir / "box.stl", work, run.tile_triangles);
      LabelOptions o = std::string_view(bins) == "charts" ? chart_options(work) : label_options(work, bins);
      o.max_extent_mm = 25.0;
      o.memory_budget_bytes = run.memory;
      auto report = label(o, run.threads);
      ASSERT_TRUE(report.ok()) << report.error().message;
      labels.push_back(read_labels(work));
      records.push_back(report.value().record);
    }
    ASSERT_GT(records[0].regions.size(), 10u) << bins;
    EXPECT_GT(records[0].totals.split_regions, 0u) << bins;
    for (std::size_t k = 1; k < labels.size(); ++k) {
      ASSERT_EQ(labels[k].size(), labels[0].size());
      std::size_t differ = 0;
      for (const auto& [key, l] : labels[0]) {
        const auto it = labels[k].find(key);
        ASSERT_NE(it, labels[k].end());
        differ += it->second.region != l.region || it->second.bin != l.bin ? 1 : 0;
      }
      EXPECT_EQ(differ, 0u) << bins << " run " << k;
      ASSERT_EQ(records[k].regions.size(), records[0].regions.size());
      for (std::size_t r = 0; r < records[0].regions.size(); ++r) {
        const RegionRecord &a = records[0].regions[r], &b = records[k].regions[r];
        EXPECT_EQ(a.bin, b.bin);
        EXPECT_EQ(a.part, b.part);
        EXPECT_EQ(a.triangles, b.triangles);
        EXPECT_EQ(a.area_mm2, b.area_mm2);  // fixed-point sums: exact
        EXPECT_EQ(a.normal, b.normal);
        EXPECT_EQ(a.elongation_max_percent, b.elongation_max_percent);
        EXPECT_EQ(a.cone_angle_deg, b.cone_angle_deg);
        EXPECT_EQ(a.border_length_mm, b.border_length_mm);
        EXPECT_EQ(a.crease_border_length_mm, b.crease_border_length_mm);
        EXPECT_NEAR(*a.elongation_mean_percent, *b.elongation_mean_percent, 1e-9);
        ASSERT_EQ(a.neighbours.size(), b.neighbours.size());
        for (std::size_t n = 0; n < a.neighbours.size(); ++n) {
          EXPECT_EQ(a.neighbours[n].region, b.neighbours[n].region);
          EXPECT_EQ(a.neighbours[n].shared_length_mm, b.neighbours[n].shared_length_mm);
        }
      }
    }
    // Ids follow the smallest member triangle's key, and each region is connected.
    std::vector<Key> smallest(records[0].regions.size(), Key{~0u, ~0u, ~0u, ~0u, ~0u, ~0u, ~0u, ~0u, ~0u});
    std::vector<std::vector<std::array<Vec3f, 3>>> members(records[0].regions.size());
    for (const auto& [key, l] : labels[0]) {
      ASSERT_GE(l.region, 0);
      ASSERT_LT(static_cast<std::size_t>(l.region), smallest.size());
      smallest[l.region] = std::min(smallest[l.region], key);
      members[l.region].push_back(l.corners);
    }
    for (std::size_t r = 1; r < smallest.size(); ++r) EXPECT_LT(smallest[r - 1], smallest[r]) << bins;
    for (std::size_t r = 0; r < members.size(); ++r) {
      EXPECT_EQ(component_count(members[r]), 1u) << bins << " region " << r;
      EXPECT_EQ(members[r].size(), records[0].regions[r].triangles);
    }
  }
}

// ---- Charts ----

TEST(Charts, FewerRegionsAndShorterBordersThanTheBinsWithEveryChartInsideItsBound) {
  ScratchDir dir;
  write_demo_part(dir / "box.stl", DemoShape::Box, 1.0);
  ingest_and_normals(dir / "box.stl", dir / "bins", 1u << 14);
  ingest_and_normals(dir / "box.stl", dir / "charts", 1u << 14);
  auto bins = label(label_options(dir / "bins", "latlong:12x12"));
  auto charts = label(chart_options(dir / "charts"));
  ASSERT_TRUE(bins.ok() && charts.ok());
  const RegionsRecord &b = bins.value().record, &c = charts.value().record;
  EXPECT_EQ(c.parameters.regions, RegionMode::Charts);
  EXPECT_EQ(c.parameters.projection, ProjectionRule::Minimax);
  EXPECT_LE(3 * c.totals.regions, b.totals.regions) << c.totals.regions << " charts, " << b.totals.regions << " regions";
  EXPECT_LE(2 * c.totals.border_length_mm, b.totals.border_length_mm);
  const double bound = kDefaultMaxElongationPercent;
  const double half_angle_deg = chart_half_angle_rad(bound) * 180 / kPi;
  EXPECT_NEAR(half_angle_deg, 15.351, 0.001);  // arccos(1 / 1.037)
  double border_sum = 0;
  for (const RegionRecord& r : c.regions) {
    ASSERT_TRUE(r.elongation_bound_percent && r.elongation_max_percent && r.cone_angle_deg) << "chart " << r.id;
    EXPECT_NEAR(*r.elongation_bound_percent, bound, 1e-9);
    EXPECT_LE(*r.elongation_max_percent, bound + 1e-9) << "chart " << r.id;
    EXPECT_LE(*r.cone_angle_deg, half_angle_deg + 1e-9) << "chart " << r.id;
    EXPECT_LE(*r.elongation_mean_percent, *r.elongation_max_percent + 1e-12);
    border_sum += r.border_length_mm;
  }
  EXPECT_NEAR(c.totals.border_length_mm, border_sum / 2, 1e-6);
}

// The atoms' bins are the coarsest whose every pixel (all twelve base faces, though chart_atom_bins looks at one
// face of each ring) has a radius within a third of the chart's cone.
TEST(Charts, AtomBinsAreTheCoarsestHealpixWithinAThirdOfTheCone) {
  const auto largest_radius = [](std::uint32_t nside) {
    BinSpec spec;
    spec.scheme = BinScheme::Healpix;
    spec.nside = nside;
    auto bins = NormalBins::create(spec, Vec3d{0, 0, 1});
    EXPECT_TRUE(bins.ok());
    double largest = 0;
    for (std::uint32_t k = 0; k < bins.value().bin_count(); ++k) largest = std::max(largest, bins.value().max_angle_rad(k));
    return largest;
  };
  for (const double percent : {kDefaultMaxElongationPercent, 12.0}) {
    const BinSpec spec = chart_atom_bins(percent);
    const double limit = chart_half_angle_rad(percent) / 3;
    EXPECT_EQ(spec.scheme, BinScheme::Healpix);
    EXPECT_LE(largest_radius(spec.nside), limit) << percent << " %";
    if (spec.nside > 1) {
      EXPECT_GT(largest_radius(spec.nside - 1), limit) << percent << " %";
    }
  }
}

TEST(Charts, ACubesChartsAreItsFacesAndAllTheirBordersAreCreases) {
  ScratchDir dir;
  write_stl(dir / "cube.stl", test::box_triangles({0, 0, 0}, {10, 10, 10}));
  IngestOptions io = small_options(dir / "cube.stl", dir / "w");
  io.edge_length_mm = 0.5;
  auto ingested = ingest_mesh(io);
  ASSERT_TRUE(ingested.ok()) << ingested.error().message;
  NormalsOptions n;
  n.work_dir = dir / "w";
  ASSERT_TRUE(compute_normals(n).ok());
  auto report = label(chart_options(dir / "w"));
  ASSERT_TRUE(report.ok()) << report.error().message;
  const RegionsRecord& r = report.value().record;
  ASSERT_EQ(r.totals.regions, 6u);
  EXPECT_NEAR(r.totals.border_length_mm, 120.0, 1e-6);  // 12 edges of 10 mm
  EXPECT_NEAR(r.totals.crease_border_length_mm, 120.0, 1e-6);
  for (const RegionRecord& g : r.regions) {
    EXPECT_NEAR(g.area_mm2, 100.0, 1e-6);
    EXPECT_EQ(g.neighbours.size(), 4u);
    EXPECT_NEAR(*g.cone_angle_deg, 0.0, 1e-6) << "a face's normals are one direction";
    EXPECT_NEAR(*g.elongation_max_percent, 0.0, 1e-9);
  }
  // The bins of the smoothed normals, by contrast, cut the cube's faces near their edges.
  auto bins = label(label_options(dir / "w", "latlong:12x12"));
  ASSERT_TRUE(bins.ok());
  EXPECT_LT(bins.value().record.totals.crease_border_length_mm, bins.value().record.totals.border_length_mm);
}

TEST(Charts, BadElongationOrCreaseAngleIsRefusedByName) {
  ScratchDir dir;
  write_demo_part(dir / "octant.stl", DemoShape::Octant, 2.0);
  ingest_and_normals(dir / "octant.stl", dir / "w");
  for (const double e : {0.0, -1.0, 50.5, std::nan("")}) {
    LabelOptions o = chart_options(dir / "w");
    o.max_elongation_percent = e;
    auto r = label(o);
    ASSERT_FALSE(r.ok()) << e;
    EXPECT_NE(r.error().message.find("max_elongation_percent"), std::string::npos) << r.error().message;
  }
  for (const double a : {0.0, 180.0}) {
    LabelOptions o = chart_options(dir / "w");
    o.crease_angle_deg = a;
    auto r = label(o);
    ASSERT_FALSE(r.ok()) << a;
    EXPECT_NE(r.error().message.find("crease_angle_deg"), std::string::npos) << r.error().message;
  }
  // A looser bound is another labelling: redone, with fewer charts.
  auto tight = label(chart_options(dir / "w"));
  LabelOptions loose = chart_options(dir / "w");
  loose.max_elongation_percent = 10;
  auto relabelled = label(loose);
  ASSERT_TRUE(tight.ok() && relabelled.ok());
  EXPECT_FALSE(relabelled.value().already_done);
  EXPECT_LT(relabelled.value().record.totals.regions, tight.value().record.totals.regions);
  EXPECT_TRUE(label(loose).value().already_done);
}

// ---- Parts, merging, splitting ----

TEST(Regions, DisconnectedPartsGetDistinctPartIds) {
  ScratchDir dir;
  std::vector<Triangle> mesh = flat_grid(8, 8, 0.5f);
  const std::vector<Triangle> second = flat_grid(6, 6, 0.5f, 20, 0, 3);
  const std::vector<Triangle> third = flat_grid(5, 7, 0.5f, 0, 20, -2);
  mesh.insert(mesh.end(), second.begin(), second.end());
  mesh.insert(mesh.end(), third.begin(), third.end());
  write_stl(dir / "parts.stl", mesh);
  ingest_and_normals(dir / "parts.stl", dir / "w");
  auto report = label(label_options(dir / "w"));
  ASSERT_TRUE(report.ok()) << report.error().message;
  const RegionsRecord& r = report.value().record;
  EXPECT_EQ(r.totals.parts, 3u);
  ASSERT_EQ(r.regions.size(), 3u);
  std::set<std::uint32_t> parts;
  for (const RegionRecord& g : r.regions) parts.insert(g.part);
  EXPECT_EQ(parts.size(), 3u);
  std::map<std::uint64_t, std::uint32_t> triangles_of_part;
  for (const RegionRecord& g : r.regions) triangles_of_part[g.part] += static_cast<std::uint32_t>(g.triangles);
  std::multiset<std::uint32_t> sizes;
  for (const auto& [p, n] : triangles_of_part) sizes.insert(n);
  EXPECT_EQ(sizes, (std::multiset<std::uint32_t>{70, 72, 128}));
}

// Normals chosen so every triangle's bin is known (latlong:2x3, bins 45° wide): zone A +Z (the cap), zones B and C
// 70° from the pole at longitudes 60° and 180° (band 1, cells 0 and 1). Triangles mixing zones land in one of them.
Vec3f zone_normal(char zone) {
  const double t = 70 * kPi / 180;
  const double phi = zone == 'B' ? kPi / 3 : kPi;
  if (zone == 'A') return {0, 0, 1};
  return {static_cast<float>(std::sin(t) * std::cos(phi)), static_cast<float>(std::sin(t) * std::sin(phi)),
          static_cast<float>(std::cos(t))};
}

TEST(Regions, SmallRegionsMergeIntoTheNeighbourWithTheLongestSharedBoundary) {
  ScratchDir dir;
  write_stl(dir / "grid.stl", flat_grid(40, 20, 0.5f));  // 20 x 10 mm
  ingest_and_normals(dir / "grid.stl", dir / "w");
  // A: x < 10; B: x >= 10. Small zone-C patches: R1 along A's lower edge touching B at its end (A's boundary much
  // longer), R2 along B's upper edge touching A at its end (B's much longer).
  const auto zone = [](Vec3f p) {
    if (p.x >= 6 && p.x < 10 && p.y <= 1) return 'C';
    if (p.x >= 10 && p.x <= 16 && p.y >= 9) return 'C';
    return p.x < 10 ? 'A' : 'B';
  };
  set_smoothed_normals(dir / "w", [&](Vec3f p) { return zone_normal(zone(p)); });
  LabelOptions o = label_options(dir / "w", "latlong:2x3");
  o.min_region_area_mm2 = 0;
  auto unmerged = label(o);
  ASSERT_TRUE(unmerged.ok()) << unmerged.error().message;
  const RegionsRecord& u = unmerged.value().record;
  // A, B, R1, R2, and one cap triangle at R1's corner (corners in A, B and C) cut off by B and C triangles.
  ASSERT_EQ(u.regions.size(), 5u);
  EXPECT_EQ(u.totals.merged_regions, 0u);
  const std::map<Key, Labelled> before = read_labels(dir / "w");
  // The patches' regions, by where their triangles lie, and the neighbour each shares the most boundary with.
  std::int32_t r1 = -1, r2 = -1;
  for (const auto& [key, l] : before) {
    if (l.bin != 2) continue;  // zone C's bin: band 1, longitude 120°-240°
    (l.corners[0].y + l.corners[1].y + l.corners[2].y < 15 ? r1 : r2) = l.region;  // R1 at the bottom
  }
  ASSERT_GE(r1, 0);
  ASSERT_GE(r2, 0);
  const auto longest = [&](std::int32_t region, double& margin) {
    std::vector<RegionNeighbour> n = u.regions[static_cast<std::size_t>(region)].neighbours;
    std::sort(n.begin(), n.end(), [](const RegionNeighbour& a, const RegionNeighbour& b) {
      return a.shared_length_mm > b.shared_length_mm;
    });
    margin = n.size() > 1 ? n[0].shared_length_mm - n[1].shared_length_mm : 1e9;
    return static_cast<std::int32_t>(n[0].region);
  };
  double margin1 = 0, margin2 = 0;
  const std::int32_t host1 = longest(r1, margin1), host2 = longest(r2, margin2);
  EXPECT_EQ(u.regions[static_cast<std::size_t>(host1)].bin, 0);  // R1's longest boundary is with A
  EXPECT_EQ(u.regions[static_cast<std::size_t>(host2)].bin, 1);  // R2's with B
  EXPECT_GT(margin1, 2.0);
  EXPECT_GT(margin2, 2.0);
  EXPECT_LT(u.regions[static_cast<std::size_t>(r1)].area_mm2, 10.0);
  EXPECT_LT(u.regions[static_cast<std::size_t>(r2)].area_mm2, 10.0);

  o.min_region_area_mm2 = 10;
  auto merged = label(o);
  ASSERT_TRUE(merged.ok()) << merged.error().message;
  const RegionsRecord& r = merged.value().record;
  ASSERT_EQ(r.regions.size(), 2u);
  EXPECT_EQ(r.totals.merged_regions, 3u);
  const std::map<Key, Labelled> after = read_labels(dir / "w");
  // Every triangle of R1 is now in the region of its host's triangles, and likewise for R2; hosts keep their bins.
  std::map<std::int32_t, std::set<std::int32_t>> now;  // region before -> regions after
  for (const auto& [key, l] : before) now[l.region].insert(after.at(key).region);
  for (const auto& [region, after_ids] : now) EXPECT_EQ(after_ids.size(), 1u) << "region " << region << " was split";
  EXPECT_EQ(*now[r1].begin(), *now[host1].begin());
  EXPECT_EQ(*now[r2].begin(), *now[host2].begin());
  EXPECT_NE(*now[host1].begin(), *now[host2].begin());
  EXPECT_EQ(r.regions[static_cast<std::size_t>(*now[host1].begin())].bin, 0);
  EXPECT_EQ(r.regions[static_cast<std::size_t>(*now[host2].begin())].bin, 1);
  ASSERT_EQ(r.regions[0].neighbours.size(), 1u);
  ASSERT_EQ(r.regions[1].neighbours.size(), 1u);
  EXPECT_EQ(r.regions[0].neighbours[0].shared_length_mm, r.regions[1].neighbours[0].shared_length_mm);
}

TEST(Regions, MaxExtentSplitsLargeRegionsIntoConnectedPiecesThatFit) {
  ScratchDir dir;
  write_stl(dir / "grid.stl", flat_grid(40, 20, 0.5f));  // 20 x 10 mm, all in the cap
  ingest_and_normals(dir / "grid.stl", dir / "w");
  LabelOptions o = label_options(dir / "w");
  auto whole = label(o);
  ASSERT_TRUE(whole.ok()) << whole.error().message;
  ASSERT_EQ(whole.value().record.regions.size(), 1u);
  EXPECT_NEAR(whole.value().record.regions[0].extent_mm[0], 20, 1e-5);
  EXPECT_NEAR(whole.value().record.regions[0].extent_mm[1], 10, 1e-5);

  o.max_extent_mm = 6.0;
  auto split = label(o);
  ASSERT_TRUE(split.ok()) << split.error().message;
  const RegionsRecord& r = split.value().record;
  EXPECT_EQ(r.totals.split_regions, 1u);
  // Cells of 6 - 4/3 · 0.707 = 5.06 mm: 4 x 2 of them.
  ASSERT_EQ(r.regions.size(), 8u);
  const std::map<Key, Labelled> labels = read_labels(dir / "w");
  std::vector<std::vector<std::array<Vec3f, 3>>> members(r.regions.size());
  for (const auto& [key, l] : labels) members[static_cast<std::size_t>(l.region)].push_back(l.corners);
  double area = 0;
  for (const RegionRecord& g : r.regions) {
    EXPECT_LE(g.extent_mm[0], 6.0);
    EXPECT_LE(g.extent_mm[1], 6.0);
    EXPECT_EQ(component_count(members[g.id]), 1u);
    float u0 = 1e9f, u1 = -1e9f, v0 = 1e9f, v1 = -1e9f;
    for (const auto& t : members[g.id]) {
      for (const Vec3f& p : t) {
        u0 = std::min(u0, p.x), u1 = std::max(u1, p.x), v0 = std::min(v0, p.y), v1 = std::max(v1, p.y);
      }
    }
    EXPECT_LE(u1 - u0, 6.0f);
    EXPECT_LE(v1 - v0, 6.0f);
    EXPECT_EQ(g.normal, whole.value().record.regions[0].normal);  // pieces keep the region's frame
    area += g.area_mm2;
  }
  EXPECT_NEAR(area, 200.0, 1e-6);

  o.max_extent_mm = 1.0;  // smaller than 4 x the cells' needs: refused, naming the option
  auto tiny = label(o);
  ASSERT_FALSE(tiny.ok());
  EXPECT_EQ(tiny.error().code, ErrorCode::InvalidArgument);
  EXPECT_NE(tiny.error().message.find("`max_extent_mm`"), std::string::npos);
}

// ---- Awkward geometry ----

TEST(Regions, NonManifoldEdgesAcrossTilesAreCountedAndConnectNothing) {
  ScratchDir dir;
  std::vector<Triangle> mesh = flat_grid(40, 40, 0.5f);  // 3200 triangles: several tiles of 1024
  // A fin standing on the line y = 5 from x = 0 to 10: its 20 base edges have three triangles each.
  for (int i = 0; i < 20; ++i) {
    const float x0 = 0.5f * static_cast<float>(i), x1 = 0.5f * static_cast<float>(i + 1);
    mesh.push_back({{Vec3f{x0, 5, 0}, Vec3f{x1, 5, 0}, Vec3f{x1, 5, 1}}});
    mesh.push_back({{Vec3f{x0, 5, 0}, Vec3f{x1, 5, 1}, Vec3f{x0, 5, 1}}});
  }
  write_stl(dir / "fin.stl", mesh);
  ingest_and_normals(dir / "fin.stl", dir / "w");
  auto report = label(label_options(dir / "w"));
  ASSERT_TRUE(report.ok()) << report.error().message;
  const RegionsRecord& r = report.value().record;
  EXPECT_EQ(r.totals.non_manifold_edges, 20u);
  EXPECT_EQ(r.totals.parts, 2u);  // the fin is not connected to the grid through its base
  auto store = TileStore::open(dir / "w", 16 << 20);
  ASSERT_TRUE(store.ok());
  EXPECT_GT(store.value().tile_count(), 2u);
  const std::map<Key, Labelled> labels = read_labels(dir / "w");
  std::set<std::int32_t> fin_regions, grid_regions;
  for (const auto& [key, l] : labels) {
    const bool fin = l.corners[0].y == 5 && l.corners[1].y == 5 && l.corners[2].y == 5;
    (fin ? fin_regions : grid_regions).insert(l.region);
  }
  for (const std::int32_t f : fin_regions) EXPECT_EQ(grid_regions.count(f), 0u);
}

TEST(Regions, UnbinnedTrianglesJoinTheirNeighbourOrStayAloneWithoutBounds) {
  ScratchDir dir;
  std::vector<Triangle> mesh = flat_grid(10, 10, 0.5f);
  // A needle on the boundary edge (0,0)-(0.5,0), its third corner on the same line: degenerate, manifold edge.
  mesh.push_back({{Vec3f{0.5f, 0, 0}, Vec3f{0, 0, 0}, Vec3f{1.0f, 0, 0}}});
  // Three needles far away, each alone.
  for (int i = 0; i < 3; ++i) {
    const float x = 100.0f + 2.0f * static_cast<float>(i);
    mesh.push_back({{Vec3f{x, 0, 0}, Vec3f{x, 1, 0}, Vec3f{x, 2, 0}}});
  }
  write_stl(dir / "needles.stl", mesh);
  ingest_and_normals(dir / "needles.stl", dir / "w");
  // The attached needle's corners get no normal either, so it has neither a smoothed nor a geometric normal.
  set_smoothed_normals(dir / "w", [](Vec3f p) {
    return p.y == 0 && p.x <= 1.0f ? Vec3f{} : (p.x >= 100 ? Vec3f{} : Vec3f{0, 0, 1});
  });
  LabelOptions o = label_options(dir / "w");
  o.min_region_area_mm2 = 0;
  auto report = label(o);
  ASSERT_TRUE(report.ok()) << report.error().message;
  const RegionsRecord& r = report.value().record;
  EXPECT_EQ(r.totals.unbinned_triangles, 4u);
  EXPECT_EQ(r.totals.degenerate_triangles, 4u);
  ASSERT_EQ(r.regions.size(), 4u);  // the grid with its needle, and the three lone needles
  std::size_t alone = 0;
  for (const RegionRecord& g : r.regions) {
    if (g.bin >= 0) {
      EXPECT_EQ(g.triangles, 201u);
      EXPECT_TRUE(g.elongation_max_percent.has_value());
      continue;
    }
    ++alone;
    EXPECT_EQ(g.triangles, 1u);
    EXPECT_FALSE(g.elongation_bound_percent.has_value());
    EXPECT_FALSE(g.elongation_max_percent.has_value());
  }
  EXPECT_EQ(alone, 3u);
  EXPECT_EQ(r.totals.parts, 4u);
}

// ---- Resuming and the table ----

TEST(Regions, FinishedStageWithTheSameParametersIsNotRedoneAndOtherParametersAre) {
  ScratchDir dir;
  write_demo_part(dir / "octant.stl", DemoShape::Octant, 1.0);
  ingest_and_normals(dir / "octant.stl", dir / "w");
  LabelOptions o = label_options(dir / "w");
  auto first = label(o);
  ASSERT_TRUE(first.ok()) << first.error().message;
  EXPECT_FALSE(first.value().already_done);
  EXPECT_FALSE(std::filesystem::exists(dir / "w" / "tmp"));
  const auto time0 = std::filesystem::last_write_time(tile_file_path(dir / "w", 0));
  auto again = label(o);
  ASSERT_TRUE(again.ok());
  EXPECT_TRUE(again.value().already_done);
  EXPECT_EQ(again.value().record.regions.size(), first.value().record.regions.size());
  EXPECT_EQ(std::filesystem::last_write_time(tile_file_path(dir / "w", 0)), time0);
  o.projection = ProjectionRule::Mean;
  auto other = label(o);
  ASSERT_TRUE(other.ok());
  EXPECT_FALSE(other.value().already_done);
  auto table = read_regions(dir / "w");
  ASSERT_TRUE(table.ok()) << table.error().message;
  EXPECT_EQ(table.value().parameters.projection, ProjectionRule::Mean);
  EXPECT_EQ(table.value().parameters.smoothing_passes, 10u);
  EXPECT_EQ(table.value().regions.size(), other.value().record.regions.size());
  auto store = TileStore::open(dir / "w", 16 << 20);
  ASSERT_TRUE(store.ok());
  EXPECT_TRUE(store.value().manifest().is_stage_done(std::string(kLabelStage)));
}

TEST(Regions, CancelledRunIsNotDoneAndTheNextRunLabelsEverything) {
  ScratchDir dir;
  write_demo_part(dir / "octant.stl", DemoShape::Octant, 1.0);
  ingest_and_normals(dir / "octant.stl", dir / "w");
  LabelOptions o = label_options(dir / "w");
  std::atomic<int> asked{0};
  o.is_cancelled = [&] { return ++asked > 5; };
  auto cancelled = label(o);
  ASSERT_FALSE(cancelled.ok());
  EXPECT_EQ(cancelled.error().code, ErrorCode::Cancelled);
  EXPECT_FALSE(std::filesystem::exists(regions_path(dir / "w")));
  {
    auto store = TileStore::open(dir / "w", 16 << 20);
    ASSERT_TRUE(store.ok());
    EXPECT_FALSE(store.value().manifest().is_stage_done(std::string(kLabelStage)));
  }
  o.is_cancelled = nullptr;
  auto resumed = label(o);
  ASSERT_TRUE(resumed.ok()) << resumed.error().message;
  EXPECT_FALSE(resumed.value().already_done);
  EXPECT_EQ(read_labels(dir / "w").size(), resumed.value().record.totals.triangles);
}

TEST(Regions, RefusesBadOptionsAndFoldersWithoutNormals) {
  ScratchDir dir;
  write_demo_part(dir / "octant.stl", DemoShape::Octant, 2.0);
  auto ingested = ingest_mesh(small_options(dir / "octant.stl", dir / "w"));
  ASSERT_TRUE(ingested.ok());
  LabelOptions o = label_options(dir / "w");
  auto no_normals = label(o);
  ASSERT_FALSE(no_normals.ok());
  EXPECT_NE(no_normals.error().message.find("the normals stage has not finished"), std::string::npos)
      << no_normals.error().message;
  EXPECT_EQ(no_normals.error().missing_stage, kNormalsStage);
  o.memory_budget_bytes = kMinLabelMemoryBytes - 1;
  EXPECT_EQ(label(o).error().code, ErrorCode::InvalidArgument);
  o.memory_budget_bytes = kMinLabelMemoryBytes;
  o.eject = {0, 0, 0};
  auto zero = label(o);
  ASSERT_FALSE(zero.ok());
  EXPECT_NE(zero.error().message.find("`eject`"), std::string::npos);
  o.eject = {0, 0, 1};
  o.min_region_area_mm2 = -1;
  EXPECT_NE(label(o).error().message.find("`min_region_area_mm2`"), std::string::npos);
  o.min_region_area_mm2 = 1;
  o.max_extent_mm = 0.0;
  EXPECT_NE(label(o).error().message.find("`max_extent_mm`"), std::string::npos);
  EXPECT_FALSE(parse_projection_rule("central").ok());
  EXPECT_EQ(parse_projection_rule("minimax").value(), ProjectionRule::Minimax);
}

TEST(Regions, TableRejectsMissingKeysByName) {
  ScratchDir dir;
  write_demo_part(dir / "octant.stl", DemoShape::Octant, 2.0);
  ingest_and_normals(dir / "octant.stl", dir / "w");
  ASSERT_TRUE(label(label_options(dir / "w")).ok());
  const std::string text = test::read_bytes(regions_path(dir / "w"));
  ASSERT_NE(text.find("\"elongation_mean_percent\""), std::string::npos);
  std::string broken = text;
  const std::size_t at = broken.find("\"triangles\"", broken.find("\"regions\": ["));
  ASSERT_NE(at, std::string::npos);
  broken.replace(at, 11, "\"triangels\"");
  test::write_bytes(regions_path(dir / "w"), broken);
  auto record = read_regions(dir / "w");
  ASSERT_FALSE(record.ok());
  EXPECT_EQ(record.error().code, ErrorCode::Malformed);
  EXPECT_NE(record.error().message.find("regions[0].triangles"), std::string::npos) << record.error().message;
  test::write_bytes(regions_path(dir / "w"), text.substr(0, text.size() / 2));
  EXPECT_FALSE(read_regions(dir / "w").ok());
  // A broken table is not a finished stage: the next run labels again.
  auto again = label(label_options(dir / "w"));
  ASSERT_TRUE(again.ok()) << again.error().message;
  EXPECT_FALSE(again.value().already_done);
}

}  // namespace
}  // namespace grain::streaming
