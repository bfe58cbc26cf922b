// The mask stage on the generated panel: a grain-only mask from a second mesh (its top, exported on its own) and a
// no-grain box. No vertex outside the grained set moves, the depth ramps in over the fade, the weights do not depend
// on the tiling, a finished mask is not redone, and bad masks are refused by name.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <set>

#include "grain/core/demo_parts.hpp"
#include "grain/core/mask.hpp"
#include "grain/streaming/apply.hpp"
#include "grain/streaming/mask.hpp"
#include "grain/streaming/plan.hpp"
#include "grain/streaming/tile_codec.hpp"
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

constexpr double kFadeMm = 6;
const std::string kBox = "box:-20,-60,-1,20,0,40";  // a strip across the panel's middle, y < 0

std::vector<Triangle> panel(double edge) {
  auto g = DemoPartGenerator::create({.shape = DemoShape::Panel, .edge_length_mm = edge});
  EXPECT_TRUE(g.ok());
  std::vector<Triangle> out(g.value().triangle_count());
  EXPECT_EQ(g.value().generate(out), out.size());
  return out;
}

// The panel's top: its faces within 20 degrees of +z, as a CAD user would export the A-surface.
std::vector<Triangle> top_of(const std::vector<Triangle>& part) {
  std::vector<Triangle> out;
  for (const Triangle& t : part) {
    if (triangle_normal(t).z > std::cos(20 * 3.14159265358979 / 180)) out.push_back(t);
  }
  return out;
}

struct Folder {
  std::filesystem::path work;
  MaskRecord record;
};

MaskOptions mask_options(const std::filesystem::path& work, const std::string& top) {
  MaskOptions o;
  o.work_dir = work;
  o.grain_only = {top};
  o.no_grain = {kBox};
  o.fade_mm = kFadeMm;
  o.memory_budget_bytes = std::uint64_t{128} << 20;
  return o;
}

Folder planned_and_masked(const ScratchDir& dir, const std::string& name, std::uint32_t tile_triangles,
                          const std::string& input = "panel.stl", std::string top = "") {
  const auto work = dir / name;
  if (top.empty()) top = (dir / "top.stl").string();
  ingest_and_normals(dir / input, work, tile_triangles, 2);
  PlanOptions p;
  p.work_dir = work;
  p.texture = dir / "grain256.exr";
  p.pixel_size_mm = 0.4;
  p.memory_budget_bytes = std::uint64_t{128} << 20;
  auto planned = plan_quilting(p);
  EXPECT_TRUE(planned.ok()) << planned.error().message;
  auto masked = mask_grain(mask_options(work, top));
  EXPECT_TRUE(masked.ok()) << masked.error().message;
  return {work, masked.ok() ? masked.value().record : MaskRecord{}};
}

// Every owned vertex's weight by position (1 where the file has none).
std::map<std::array<float, 3>, float> weights_by_position(const std::filesystem::path& work) {
  std::map<std::array<float, 3>, float> out;
  auto store = TileStore::open(work, 64 << 20);
  EXPECT_TRUE(store.ok());
  for (TileId id = 0; id < store.value().tile_count(); ++id) {
    auto tile = store.value().tile(id);
    auto weights = read_tile_mask(work, id);
    EXPECT_TRUE(tile.ok() && weights.ok());
    std::vector<float> w(tile.value()->owned_count(), 1.0f);
    for (const IndexedFloat& e : weights.value()) w[e.index] = e.value;
    for (std::uint32_t v = 0; v < w.size(); ++v) {
      const Vec3f p = tile.value()->owned_positions[v];
      out[{p.x, p.y, p.z}] = w[v];
    }
  }
  return out;
}

class MaskPanel : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new ScratchDir;
    part_ = new std::vector<Triangle>(panel(test::kUnderAddressSanitizer ? 3.0 : 1.5));  // a quarter of it there
    write_stl(*dir_ / "panel.stl", *part_);
    write_stl(*dir_ / "top.stl", top_of(*part_));
    write_test_texture(dir_->path(), 256, 0.4);
    small_ = new Folder(planned_and_masked(*dir_, "small", kMinTileTriangles));
  }
  static void TearDownTestSuite() {
    delete small_;
    delete part_;
    delete dir_;
  }
  static ScratchDir* dir_;
  static std::vector<Triangle>* part_;
  static Folder* small_;
};
ScratchDir* MaskPanel::dir_ = nullptr;
std::vector<Triangle>* MaskPanel::part_ = nullptr;
Folder* MaskPanel::small_ = nullptr;

// The grained set computed here on its own: faces on the top (within the tolerance: the same faces) and not in the
// box; a vertex is grained when all its faces are.
TEST_F(MaskPanel, NoVertexOutsideTheGrainedSetMovesAndTheDepthRampsIn) {
  const std::vector<Triangle> top = top_of(*part_);
  std::set<std::array<float, 9>> top_faces;
  for (const Triangle& t : top) top_faces.insert({t.v[0].x, t.v[0].y, t.v[0].z, t.v[1].x, t.v[1].y, t.v[1].z, t.v[2].x, t.v[2].y, t.v[2].z});
  auto box = parse_mask(kBox, "box");
  ASSERT_TRUE(box.ok());
  const GrainMasks in_box({}, {box.value()}, {0, 0, 1}, {});
  std::map<std::array<float, 3>, bool> held;
  for (const Triangle& t : *part_) {
    const bool grained = top_faces.count({t.v[0].x, t.v[0].y, t.v[0].z, t.v[1].x, t.v[1].y, t.v[1].z, t.v[2].x,
                                          t.v[2].y, t.v[2].z}) != 0 && !in_box.holds(0, t);
    for (const Vec3f v : t.v) held[{v.x, v.y, v.z}] = held[{v.x, v.y, v.z}] || !grained;
  }
  const auto weights = weights_by_position(small_->work);
  ASSERT_EQ(weights.size(), held.size());
  std::vector<std::array<float, 3>> held_points;
  for (const auto& [p, h] : held) {
    EXPECT_EQ(weights.at(p) == 0.0f, h) << p[0] << " " << p[1] << " " << p[2];
    if (h) held_points.push_back(p);
  }
  // The ramp: a grained vertex at Euclidean distance e from the held ones weighs at least smoothstep(e / fade) (the
  // distance along edges is at least e), and the weights vary by at most the smoothstep's slope along an edge.
  std::size_t faded = 0;
  for (const auto& [p, w] : weights) {
    if (w == 0) continue;
    double e = INFINITY;
    for (const auto& q : held_points) {
      e = std::min(e, std::hypot(double(p[0]) - q[0], double(p[1]) - q[1], double(p[2]) - q[2]));
    }
    EXPECT_GE(w, fade_weight(e, kFadeMm) - 1e-6) << e;
    faded += w < 1 ? 1 : 0;
  }
  EXPECT_EQ(faded, small_->record.faded_vertices);
  EXPECT_GT(faded, 30u);
  for (const Triangle& t : *part_) {
    for (int i = 0; i < 3; ++i) {
      const Vec3f a = t.v[i], b = t.v[(i + 1) % 3];
      const double len = norm(vec_cast<double>(a) - vec_cast<double>(b));
      EXPECT_LE(std::abs(weights.at({a.x, a.y, a.z}) - weights.at({b.x, b.y, b.z})), 1.5 * len / kFadeMm + 1e-5);
    }
  }

  // Applied with the mask: held vertices stay exactly, the others move by their weight's share.
  ApplyOptions a;
  a.work_dir = small_->work;
  a.rule.depth_mm = 0.2;
  a.masked = true;
  a.memory_budget_bytes = std::uint64_t{128} << 20;
  auto applied = apply_displacement(a);
  ASSERT_TRUE(applied.ok()) << applied.error().message;
  auto store = TileStore::open(small_->work, 64 << 20);
  ASSERT_TRUE(store.ok());
  std::size_t moved = 0;
  for (TileId id = 0; id < store.value().tile_count(); ++id) {
    auto before = store.value().tile(id);
    auto after = read_tile_file(applied_tile_path(small_->work, id));
    ASSERT_TRUE(before.ok() && after.ok());
    for (std::uint32_t v = 0; v < before.value()->vertex_count(); ++v) {
      const Vec3f p = before.value()->position(v);
      const Vec3f q = after.value().position(v);
      if (weights.at({p.x, p.y, p.z}) == 0) {
        EXPECT_EQ(p, q);
      } else {
        moved += p == q ? 0 : 1;
      }
    }
  }
  EXPECT_GT(moved, 300u);
}

TEST_F(MaskPanel, AreasAreReportedAndTheWeightsDoNotDependOnTheTiling) {
  const MaskRecord& r = small_->record;
  ASSERT_EQ(r.masks.size(), 2u);
  EXPECT_TRUE(r.masks[0].grain_only);
  EXPECT_FALSE(r.masks[1].grain_only);
  EXPECT_GT(r.masks[0].area_mm2, 0.4 * r.area_mm2);  // the top; the walls and fillets are the rest
  EXPECT_GT(r.masks[1].area_mm2, 0);
  // The grained set is the top less the box's part of it (the box holds walls too).
  EXPECT_LT(r.grained_area_mm2, r.masks[0].area_mm2);
  EXPECT_GT(r.grained_area_mm2, r.masks[0].area_mm2 - r.masks[1].area_mm2);
  EXPECT_GT(r.fade_rounds, 1u);
  const Folder whole = planned_and_masked(*dir_, "whole", 1u << 20);
  EXPECT_EQ(weights_by_position(whole.work), weights_by_position(small_->work));
  EXPECT_EQ(whole.record.held_vertices, r.held_vertices);
  auto again = mask_grain(mask_options(small_->work, (*dir_ / "top.stl").string()));
  ASSERT_TRUE(again.ok());
  EXPECT_TRUE(again.value().already_done);
}

// The stage's files are read strictly: every truncation and a flipped byte of a tile's weights, and a damaged record,
// are refused naming the file (the corpus of malformed mask files).
TEST_F(MaskPanel, DamagedMaskFilesAreRefusedNamingTheFile) {
  const ScratchDir copy;
  std::filesystem::copy(small_->work, copy.path(), std::filesystem::copy_options::recursive);
  TileId id = 0;
  while (read_tile_mask(copy.path(), id).value().empty()) ++id;  // a tile with weights
  const auto path = mask_tile_path(copy.path(), id);
  const std::string good = test::read_bytes(path);
  for (std::size_t cut = 0; cut < good.size(); cut += 1 + good.size() / 9) {
    test::write_bytes(path, good.substr(0, cut));
    auto r = read_tile_mask(copy.path(), id);
    ASSERT_FALSE(r.ok()) << cut;
    EXPECT_NE(r.error().message.find(path.string() + ": at offset"), std::string::npos) << r.error().message;
  }
  std::string flipped = good;
  flipped[20] = static_cast<char>(flipped[20] ^ 0x40);
  test::write_bytes(path, flipped);
  EXPECT_FALSE(read_tile_mask(copy.path(), id).ok());
  const std::string record = test::read_bytes(mask_record_path(copy.path()));
  const RecordEdit edits[] = {{"\"fade_mm\": ", "\"fade_mm\": \"x\", \"y\": ", "fade_mm"},
                              {"\"grain_only\": [", "\"grain_only\": [1, ", "grain_only"},
                              {"\"mesh_hashes\": [", "\"mesh_hashes\": [\"z\", ", "mesh_hashes"},
                              {"\"held_vertices\": ", "\"held_vertices\": -", "held_vertices"},
                              {"{", "[", "invalid JSON"}};
  expect_each_edit_refused(mask_record_path(copy.path()), record, edits, "mask.json",
                           [&] { return read_mask_record(copy.path()); });
}

// The same panel as an OBJ whose top is its face group "top": group:top selects the faces the top's own mesh does.
// OBJ groups and PLY face colours alike.
TEST_F(MaskPanel, AFaceGroupOfTheInputMasksAsItsOwnMeshDoes) {
  const std::vector<Triangle> top = top_of(*part_);
  std::set<std::array<float, 9>> top_faces;
  for (const Triangle& t : top) top_faces.insert({t.v[0].x, t.v[0].y, t.v[0].z, t.v[1].x, t.v[1].y, t.v[1].z, t.v[2].x, t.v[2].y, t.v[2].z});
  std::string obj;
  char line[128];
  for (const bool on_top : {true, false}) {
    obj += on_top ? "g top\n" : "g rest\n";
    for (const Triangle& t : *part_) {
      const bool is_top = top_faces.count({t.v[0].x, t.v[0].y, t.v[0].z, t.v[1].x, t.v[1].y, t.v[1].z, t.v[2].x,
                                           t.v[2].y, t.v[2].z}) != 0;
      if (is_top != on_top) continue;
      for (const Vec3f v : t.v) {
        std::snprintf(line, sizeof line, "v %.9g %.9g %.9g\n", v.x, v.y, v.z);
        obj += line;
      }
      obj += "f -3 -2 -1\n";
    }
  }
  test::write_bytes(*dir_ / "panel.obj", obj);
  const Folder grouped = planned_and_masked(*dir_, "grouped", kMinTileTriangles, "panel.obj", "group:top");
  EXPECT_EQ(weights_by_position(grouped.work), weights_by_position(small_->work));
  EXPECT_EQ(grouped.record.masks[0].mask, "group:top");
  EXPECT_EQ(grouped.record.masks[0].area_mm2, small_->record.masks[0].area_mm2);
  MaskOptions missing = mask_options(grouped.work, "group:a-surface");
  auto refused = mask_grain(missing);
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.error().message.find("its groups: 'top', 'rest'"), std::string::npos) << refused.error().message;
  // The same top as a PLY face colour: its faces red, the rest grey.
  std::string ply_faces;
  std::size_t corners = 0;
  std::string ply_vertices;
  for (const Triangle& t : *part_) {
    const bool is_top = top_faces.count({t.v[0].x, t.v[0].y, t.v[0].z, t.v[1].x, t.v[1].y, t.v[1].z, t.v[2].x,
                                         t.v[2].y, t.v[2].z}) != 0;
    for (const Vec3f v : t.v) {
      std::snprintf(line, sizeof line, "%.9g %.9g %.9g\n", v.x, v.y, v.z);
      ply_vertices += line;
    }
    std::snprintf(line, sizeof line, "3 %zu %zu %zu %s\n", corners, corners + 1, corners + 2,
                  is_top ? "255 0 0" : "128 128 128");
    ply_faces += line;
    corners += 3;
  }
  test::write_bytes(*dir_ / "panel.ply", "ply\nformat ascii 1.0\nelement vertex " + std::to_string(corners) +
                                             "\nproperty float x\nproperty float y\nproperty float z\nelement face " +
                                             std::to_string(part_->size()) +
                                             "\nproperty list uchar int vertex_indices\nproperty uchar red\n"
                                             "property uchar green\nproperty uchar blue\nend_header\n" +
                                             ply_vertices + ply_faces);
  const Folder coloured = planned_and_masked(*dir_, "coloured", kMinTileTriangles, "panel.ply", "group:#ff0000");
  EXPECT_EQ(weights_by_position(coloured.work), weights_by_position(small_->work));
  // And as two bodies, the top and the rest, in separate files named by a body list.
  std::vector<Triangle> rest;
  for (const Triangle& t : *part_) {
    if (top_faces.count({t.v[0].x, t.v[0].y, t.v[0].z, t.v[1].x, t.v[1].y, t.v[1].z, t.v[2].x, t.v[2].y, t.v[2].z}) == 0) {
      rest.push_back(t);
    }
  }
  write_stl(*dir_ / "rest.stl", rest);
  test::write_bytes(*dir_ / "panel.bodies", "# the panel in two bodies\ntop = top.stl\nrest=" +
                                                (*dir_ / "rest.stl").string() + "\n");
  const Folder bodies = planned_and_masked(*dir_, "bodies", kMinTileTriangles, "panel.bodies", "group:top");
  EXPECT_EQ(weights_by_position(bodies.work), weights_by_position(small_->work));
  // A body changed since ingest is a changed input: the finished stage stands (its tiles are the ingested ones), a
  // new mask reads the input again and refuses it.
  write_stl(*dir_ / "rest.stl", std::vector<Triangle>(rest.begin(), rest.end() - 1));
  auto kept = mask_grain(mask_options(bodies.work, "group:top"));
  ASSERT_TRUE(kept.ok()) << kept.error().message;
  EXPECT_TRUE(kept.value().already_done);
  MaskOptions wider = mask_options(bodies.work, "group:top");
  wider.fade_mm = 2 * kFadeMm;
  auto changed = mask_grain(wider);
  ASSERT_FALSE(changed.ok());
  EXPECT_NE(changed.error().message.find("has changed since it was ingested"), std::string::npos)
      << changed.error().message;
  MaskOptions stl = mask_options(small_->work, "group:top");  // a binary STL names no groups
  auto none = mask_grain(stl);
  ASSERT_FALSE(none.ok());
  EXPECT_NE(none.error().message.find("names no face groups"), std::string::npos) << none.error().message;
}

TEST_F(MaskPanel, BadMasksAreRefusedByName) {
  const std::pair<std::string, std::string> bad[] = {{"box:1,2,3", "--grain-only"},
                                                     {"box:5,0,0,1,1,1", "--grain-only"},
                                                     {"draft-below:0", "--grain-only"},
                                                     {(*dir_ / "missing.stl").string(), "missing.stl"}};
  for (const auto& [mask, name] : bad) {
    MaskOptions o = mask_options(small_->work, (*dir_ / "top.stl").string());
    o.grain_only = {mask};
    auto r = mask_grain(o);
    ASSERT_FALSE(r.ok()) << mask;
    EXPECT_NE(r.error().message.find(name), std::string::npos) << r.error().message;
  }
  MaskOptions none = mask_options(small_->work, (*dir_ / "top.stl").string());
  none.grain_only.clear();
  none.no_grain.clear();
  EXPECT_FALSE(mask_grain(none).ok());
}

}  // namespace
}  // namespace grain::streaming
