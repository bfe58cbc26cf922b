// The mask stage (mask.hpp): the grained set, the fade's distances across tiles, the weights.
#include "grain/streaming/mask.hpp"

#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <mutex>
#include <queue>
#include <unordered_map>

#include "grain/core/mask.hpp"
#include "grain/core/pull_direction.hpp"
#include "grain/streaming/checked_file.hpp"
#include "grain/streaming/label.hpp"
#include "grain/streaming/manifest.hpp"
#include "grain/streaming/mask_surfaces.hpp"
#include "grain/streaming/records.hpp"
#include "grain/streaming/stage_support.hpp"
#include "grain/streaming/tile_store.hpp"
#include "grain/streaming/work_folder.hpp"

namespace grain::streaming {

namespace {

using detail::ordered_json;
constexpr std::uint64_t kRecordVersion = 1;
constexpr char kMagic[8] = {'G', 'R', 'A', 'I', 'N', 'M', 'S', 'K'};
constexpr std::uint32_t kFileVersion = 1;
constexpr double kInf = std::numeric_limits<double>::infinity();

// The distances known within the fade: per tile, owned local index -> mm.
using Distances = std::unordered_map<std::uint32_t, double>;

struct Context {
  TileStore& store;
  const MaskOptions& options;
  const GrainMasks& masks;
  tbb::task_arena& arena;
  std::vector<std::vector<std::uint8_t>> held;  // per tile, per owned vertex: 1 when a face of it is not grained
  std::vector<Distances> distance;               // per tile
  std::vector<std::vector<TileId>> ghost_owners;  // per tile: the tiles its ghosts belong to
};

Status cancelled_check(const Context& ctx) {
  if (ctx.options.is_cancelled && ctx.options.is_cancelled()) {
    return error_in(ErrorCode::Cancelled, ctx.options.work_dir.string(), "mask stage cancelled");
  }
  return {};
}

struct GrainedTotals {
  std::vector<AreaUnits> mask_area;
  AreaUnits area = 0, grained = 0;
};

// Pass 1: each face grained or not; a vertex of a non-grained face is held (ghosts tell their owners).
Result<GrainedTotals> grained_set(Context& ctx) {
  const std::uint32_t tiles = ctx.store.tile_count();
  ctx.held.assign(tiles, {});
  ctx.ghost_owners.assign(tiles, {});
  std::mutex mutex;
  std::vector<std::pair<TileId, std::uint32_t>> remote;  // (owner, local) held through another tile's face
  GrainedTotals totals;
  totals.mask_area.assign(ctx.masks.mask_count(), 0);
  const auto body = [&](TileId id) -> Status {
    GRAIN_TRY(cancelled_check(ctx));
    auto loaded = ctx.store.tile(id);
    GRAIN_TRY(loaded);
    const Tile& t = *loaded.value();
    std::vector<std::uint8_t> held(t.owned_count(), 0);
    std::vector<std::pair<TileId, std::uint32_t>> out;
    GrainedTotals local;
    local.mask_area.assign(ctx.masks.mask_count(), 0);
    std::vector<std::uint8_t> holds(ctx.masks.mask_count());
    for (std::uint32_t k = 0; k < t.triangle_count(); ++k) {
      const Triangle tri = t.triangle(k);
      const AreaUnits area = area_units(std::isfinite(triangle_area(tri)) ? triangle_area(tri) : 0.0);
      local.area += area;
      for (std::size_t m = 0; m < holds.size(); ++m) {
        holds[m] = ctx.masks.holds(m, tri) ? 1 : 0;
        local.mask_area[m] += holds[m] != 0 ? area : 0;
      }
      if (ctx.masks.grained_by(holds)) {
        local.grained += area;
        continue;
      }
      for (const std::uint32_t ref : t.triangles[k]) {
        if (!t.is_ghost(ref)) {
          held[ref] = 1;
        } else {
          const GhostVertex& g = t.ghosts[ref - t.owned_count()];
          out.emplace_back(g.owner, g.owner_local);
        }
      }
    }
    std::vector<TileId> owners;
    for (const GhostVertex& g : t.ghosts) owners.push_back(g.owner);
    std::sort(owners.begin(), owners.end());
    owners.erase(std::unique(owners.begin(), owners.end()), owners.end());
    const std::lock_guard lock(mutex);
    ctx.held[id] = std::move(held);
    ctx.ghost_owners[id] = std::move(owners);
    remote.insert(remote.end(), out.begin(), out.end());
    totals.area += local.area;
    totals.grained += local.grained;
    for (std::size_t m = 0; m < local.mask_area.size(); ++m) totals.mask_area[m] += local.mask_area[m];
    return {};
  };
  GRAIN_TRY(detail::for_each_tile(ctx.arena, tiles, body, ctx.options.on_progress, "grained"));
  for (const auto& [owner, local] : remote) {
    if (owner >= tiles || local >= ctx.held[owner].size()) {
      return error_in(ErrorCode::Malformed, ctx.store.work_dir().string(), "a ghost refers past its owner's vertices");
    }
    ctx.held[owner][local] = 1;
  }
  return totals;
}

// The distance of a vertex as the last round left it: 0 when held, else its entry, else unknown.
double known(const Context& ctx, TileId tile, std::uint32_t local) {
  if (ctx.held[tile][local] != 0) return 0.0;
  const auto it = ctx.distance[tile].find(local);
  return it == ctx.distance[tile].end() ? kInf : it->second;
}

struct Update {
  TileId tile;
  std::uint32_t local;
  double distance;
};

// Dijkstra over the edges of tile `id`'s triangles, from every vertex whose distance is known, up to the fade:
// the distances it improves, for owned vertices and ghosts alike.
Result<std::vector<Update>> relax_tile(const Context& ctx, TileId id) {
  auto loaded = ctx.store.tile(id);
  GRAIN_TRY(loaded);
  const Tile& t = *loaded.value();
  const std::uint32_t n = t.vertex_count();
  const auto owner_of = [&](std::uint32_t ref) {
    return t.is_ghost(ref) ? std::pair{t.ghosts[ref - t.owned_count()].owner, t.ghosts[ref - t.owned_count()].owner_local}
                           : std::pair{id, ref};
  };
  // Each vertex's neighbours along the triangles' sides (both ways; a side shared by two triangles twice, which
  // Dijkstra does not mind), as offsets into one array.
  std::vector<std::uint32_t> first(n + 1, 0), next(6 * std::size_t{t.triangle_count()});
  for (const auto& tri : t.triangles) {
    for (int i = 0; i < 3; ++i) ++first[tri[i] + 1], ++first[tri[(i + 1) % 3] + 1];
  }
  for (std::uint32_t v = 0; v < n; ++v) first[v + 1] += first[v];
  std::vector<std::uint32_t> fill(first.begin(), first.end() - 1);
  for (const auto& tri : t.triangles) {
    for (int i = 0; i < 3; ++i) {
      const std::uint32_t a = tri[i], b = tri[(i + 1) % 3];
      next[fill[a]++] = b;
      next[fill[b]++] = a;
    }
  }
  std::vector<double> d(n);
  using Item = std::pair<double, std::uint32_t>;
  std::priority_queue<Item, std::vector<Item>, std::greater<>> queue;
  for (std::uint32_t v = 0; v < n; ++v) {
    const auto [tile, local] = owner_of(v);
    d[v] = known(ctx, tile, local);
    if (d[v] < kInf) queue.emplace(d[v], v);
  }
  std::vector<double> start = d;
  while (!queue.empty()) {
    const auto [dv, v] = queue.top();
    queue.pop();
    if (dv > d[v]) continue;
    const Vec3d pv = vec_cast<double>(t.position(v));
    for (std::uint32_t k = first[v]; k < first[v + 1]; ++k) {
      const std::uint32_t u = next[k];
      const double du = dv + norm(vec_cast<double>(t.position(u)) - pv);
      if (du < d[u] && du < ctx.options.fade_mm) {
        d[u] = du;
        queue.emplace(du, u);
      }
    }
  }
  std::vector<Update> out;
  for (std::uint32_t v = 0; v < n; ++v) {
    if (d[v] < start[v]) {
      const auto [tile, local] = owner_of(v);
      out.push_back({tile, local, d[v]});
    }
  }
  return out;
}

// Rounds of relax_tile() over the tiles that may change, until no distance does.
Result<std::uint32_t> fade_distances(Context& ctx) {
  const std::uint32_t tiles = ctx.store.tile_count();
  ctx.distance.assign(tiles, {});
  if (!(ctx.options.fade_mm > 0)) return 0u;
  std::vector<TileId> dirty(tiles);
  for (TileId t = 0; t < tiles; ++t) dirty[t] = t;
  std::uint32_t rounds = 0;
  while (!dirty.empty()) {
    ++rounds;
    GRAIN_TRY(cancelled_check(ctx));
    std::vector<std::vector<Update>> found(dirty.size());
    detail::PhaseProgress progress(ctx.options.on_progress, "fade " + std::to_string(rounds), dirty.size(), "tiles");
    const Status relaxed =
        detail::for_each_index(ctx.arena, static_cast<std::uint32_t>(dirty.size()), [&](std::uint32_t i) -> Status {
          auto r = relax_tile(ctx, dirty[i]);
          GRAIN_TRY(r);
          found[i] = std::move(r).value();
          progress.advance();
          return {};
        });
    GRAIN_TRY(relaxed);
    progress.finish();
    std::vector<std::uint8_t> changed(tiles, 0);
    for (const std::vector<Update>& list : found) {
      for (const Update& u : list) {
        if (u.distance < known(ctx, u.tile, u.local)) {
          ctx.distance[u.tile][u.local] = u.distance;
          changed[u.tile] = 1;
        }
      }
    }
    // A tile changes again when one of its own vertices did or one its ghosts stand for did.
    dirty.clear();
    for (TileId t = 0; t < tiles; ++t) {
      bool again = changed[t] != 0;
      for (const TileId o : ctx.ghost_owners[t]) again = again || changed[o] != 0;
      if (again) dirty.push_back(t);
    }
  }
  return rounds;
}

Status write_tile_weights(const std::filesystem::path& path, const std::vector<IndexedFloat>& weights) {
  std::vector<std::byte> out(8 + 4 + 4 + 8 * weights.size());
  std::memcpy(out.data(), kMagic, 8);
  std::memcpy(out.data() + 8, &kFileVersion, 4);
  const auto count = static_cast<std::uint32_t>(weights.size());
  std::memcpy(out.data() + 12, &count, 4);
  for (std::size_t k = 0; k < weights.size(); ++k) {
    std::memcpy(out.data() + 16 + 8 * k, &weights[k].index, 4);
    std::memcpy(out.data() + 20 + 8 * k, &weights[k].value, 4);
  }
  return detail::write_checked_file(path, std::move(out));
}

// Pass 3: each owned vertex's weight, written where it is below 1.
Status write_weights(Context& ctx, MaskRecord& record) {
  std::atomic<std::uint64_t> held{0}, faded{0};
  const auto body = [&](TileId id) -> Status {
    GRAIN_TRY(cancelled_check(ctx));
    std::vector<IndexedFloat> weights;
    std::uint64_t h = 0, f = 0;
    for (std::uint32_t v = 0; v < ctx.held[id].size(); ++v) {
      // Rounded to float first: a weight just under 1 that rounds to 1 is full depth.
      const auto w =
          static_cast<float>(ctx.held[id][v] != 0 ? 0.0 : fade_weight(known(ctx, id, v), ctx.options.fade_mm));
      if (w >= 1.0f) continue;
      weights.push_back({v, w});
      (w == 0 ? h : f) += 1;
    }
    held += h;
    faded += f;
    return write_tile_weights(mask_tile_path(ctx.store.work_dir(), id), weights);
  };
  GRAIN_TRY(detail::for_each_tile(ctx.arena, ctx.store.tile_count(), body, ctx.options.on_progress, "write"));
  record.held_vertices = held;
  record.faded_vertices = faded;
  return {};
}

ordered_json strings_json(const std::vector<std::string>& v) { return ordered_json(v); }

Status write_record(const std::filesystem::path& work_dir, const MaskRecord& r) {
  const MaskParameters& p = r.parameters;
  ordered_json hashes = ordered_json::array();
  for (const std::uint64_t h : p.mesh_hashes) hashes.push_back(detail::hex64(h));
  ordered_json masks = ordered_json::array();
  for (const MaskArea& m : r.masks) {
    masks.push_back({{"mask", m.mask}, {"grain_only", m.grain_only}, {"area_mm2", m.area_mm2}});
  }
  const ordered_json root = {
      {"version", kRecordVersion},
      {"parameters",
       {{"grain_only", strings_json(p.grain_only)},
        {"no_grain", strings_json(p.no_grain)},
        {"mesh_hashes", hashes},
        {"fade_mm", p.fade_mm},
        {"mesh_tolerance_mm", p.mesh_tolerance_mm},
        {"eject", detail::vec_json(p.eject)}}},
      {"figures",
       {{"area_mm2", r.area_mm2},
        {"grained_area_mm2", r.grained_area_mm2},
        {"masks", masks},
        {"held_vertices", r.held_vertices},
        {"faded_vertices", r.faded_vertices},
        {"fade_rounds", r.fade_rounds}}},
      {"seconds", r.seconds},
      {"peak_rss_bytes", r.peak_rss_bytes}};
  return detail::write_json_record(mask_record_path(work_dir), root);
}

Status check_options(const MaskOptions& o) {
  if (o.work_dir.empty()) return error_in(ErrorCode::InvalidArgument, "`work_dir`", "is required");
  if (!(o.fade_mm >= 0) || !std::isfinite(o.fade_mm)) {
    return error_in(ErrorCode::InvalidArgument, "`fade_mm`", "must be a finite length >= 0 mm");
  }
  if (!(o.mesh_tolerance_mm > 0) || !std::isfinite(o.mesh_tolerance_mm)) {
    return error_in(ErrorCode::InvalidArgument, "`mesh_tolerance_mm`", "must be a finite length > 0 mm");
  }
  if (o.grain_only.empty() && o.no_grain.empty()) {
    return error_in(ErrorCode::InvalidArgument, "`grain_only`", "or `no_grain`: the stage needs a mask");
  }
  return {};
}

}  // namespace

std::filesystem::path mask_record_path(const std::filesystem::path& work_dir) { return tiles_dir(work_dir) / "mask.json"; }
std::filesystem::path mask_tile_path(const std::filesystem::path& work_dir, TileId id) {
  char name[32];
  std::snprintf(name, sizeof name, "%06u.bin", id);
  return tiles_dir(work_dir) / "mask" / name;
}

Result<MaskRecord> read_mask_record(const std::filesystem::path& work_dir) {
  const std::filesystem::path path = mask_record_path(work_dir);
  auto parsed = detail::read_versioned_record(path, "the mask record", kRecordVersion);
  GRAIN_TRY(parsed);
  const detail::JsonReader in(path);
  MaskRecord r;
  auto params = in.member(parsed.value(), "", "parameters");
  GRAIN_TRY(params);
  const ordered_json& p = *params.value();
  auto only = in.strings(p, "parameters", "grain_only");
  GRAIN_TRY(only);
  auto no = in.strings(p, "parameters", "no_grain");
  GRAIN_TRY(no);
  r.parameters.grain_only = only.value();
  r.parameters.no_grain = no.value();
  auto hashes = in.hashes(p, "parameters", "mesh_hashes");
  GRAIN_TRY(hashes);
  r.parameters.mesh_hashes = hashes.value();
  GRAIN_TRY(in.fields<double>(p, "parameters", {{"fade_mm", &r.parameters.fade_mm},
                                                {"mesh_tolerance_mm", &r.parameters.mesh_tolerance_mm}}));
  GRAIN_TRY(in.fields<Vec3d>(p, "parameters", {{"eject", &r.parameters.eject}}));
  auto figures = in.member(parsed.value(), "", "figures");
  GRAIN_TRY(figures);
  const ordered_json& f = *figures.value();
  GRAIN_TRY(in.fields<double>(f, "figures", {{"area_mm2", &r.area_mm2}, {"grained_area_mm2", &r.grained_area_mm2}}));
  GRAIN_TRY(in.fields<std::uint64_t>(f, "figures", {{"held_vertices", &r.held_vertices},
                                                    {"faded_vertices", &r.faded_vertices}}));
  GRAIN_TRY(in.fields<std::uint32_t>(f, "figures", {{"fade_rounds", &r.fade_rounds}}));
  auto masks = in.member(f, "figures", "masks");
  GRAIN_TRY(masks);
  if (!masks.value()->is_array()) return in.bad("figures.masks", "must be an array");
  for (std::size_t k = 0; k < masks.value()->size(); ++k) {
    const std::string at = "figures.masks[" + std::to_string(k) + "]";
    const ordered_json& m = (*masks.value())[k];
    MaskArea a;
    auto text = in.text(m, at, "mask");
    GRAIN_TRY(text);
    a.mask = text.value();
    GRAIN_TRY(in.fields<bool>(m, at, {{"grain_only", &a.grain_only}}));
    GRAIN_TRY(in.fields<double>(m, at, {{"area_mm2", &a.area_mm2}}));
    r.masks.push_back(a);
  }
  GRAIN_TRY(in.fields<double>(parsed.value(), "", {{"seconds", &r.seconds}}));
  GRAIN_TRY(in.fields<std::uint64_t>(parsed.value(), "", {{"peak_rss_bytes", &r.peak_rss_bytes}}));
  return r;
}

Result<std::vector<IndexedFloat>> read_tile_mask(const std::filesystem::path& work_dir, TileId id) {
  const std::filesystem::path path = mask_tile_path(work_dir, id);
  auto bytes = detail::read_checked_file(path, kMagic, kFileVersion, "a grain mask file");
  GRAIN_TRY(bytes);
  const std::vector<std::byte>& b = bytes.value();
  const auto bad = [&](std::size_t at, const std::string& why) {
    return error_in(ErrorCode::Malformed, path.string(), "at offset " + std::to_string(at) + ": " + why);
  };
  if (b.size() < 16) return bad(b.size(), "ends inside the count");
  std::uint32_t count = 0;
  std::memcpy(&count, b.data() + 12, 4);
  if (b.size() != 16 + std::uint64_t{8} * count) return bad(12, "the count does not fit the file's length");
  std::vector<IndexedFloat> out(count);
  for (std::uint32_t k = 0; k < count; ++k) {
    std::memcpy(&out[k].index, b.data() + 16 + 8 * k, 4);
    std::memcpy(&out[k].value, b.data() + 20 + 8 * k, 4);
    if ((k > 0 && out[k].index <= out[k - 1].index) || !(out[k].value >= 0 && out[k].value < 1)) {
      return bad(16 + 8 * k, "the weights must be in ascending vertex order and in [0, 1)");
    }
  }
  return out;
}

Result<MaskReport> mask_grain(const MaskOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  GRAIN_TRY(check_options(options));
  auto only = parse_masks(options.grain_only, "--grain-only");
  GRAIN_TRY(only);
  auto no = parse_masks(options.no_grain, "--no-grain");
  GRAIN_TRY(no);
  auto store = TileStore::open(options.work_dir, options.memory_budget_bytes / 4);
  GRAIN_TRY(store);
  if (!store.value().manifest().is_stage_done(std::string(kLabelStage))) {
    return stage_missing_in(ErrorCode::InvalidArgument, options.work_dir.string(), "the label stage has not finished",
                            kLabelStage);
  }
  auto labels = read_regions(options.work_dir);
  GRAIN_TRY(labels);
  MaskRecord record;
  MaskParameters& p = record.parameters;
  p.grain_only = options.grain_only;
  p.no_grain = options.no_grain;
  p.fade_mm = options.fade_mm;
  p.mesh_tolerance_mm = options.mesh_tolerance_mm;
  p.eject = labels.value().parameters.eject;
  std::vector<MaskSpec> all = only.value();
  all.insert(all.end(), no.value().begin(), no.value().end());
  auto hashes = mask_surface_hashes(all, store.value().manifest());
  GRAIN_TRY(hashes);
  p.mesh_hashes = hashes.value();
  if (store.value().manifest().is_stage_done(std::string(kMaskStage))) {
    auto done = read_mask_record(options.work_dir);
    if (done.ok() && done.value().parameters == p) return MaskReport{.already_done = true, .record = done.value()};
  }
  std::error_code ec;
  std::filesystem::remove(mask_record_path(options.work_dir), ec);
  std::filesystem::create_directories(mask_tile_path(options.work_dir, 0).parent_path(), ec);
  if (ec) return io_error(mask_tile_path(options.work_dir, 0).parent_path(), "cannot create folder", ec.value());
  auto surfaces = load_mask_surfaces(all, store.value().manifest(), options.mesh_tolerance_mm);
  GRAIN_TRY(surfaces);
  const GrainMasks masks(only.value(), no.value(), p.eject, std::move(surfaces).value());
  tbb::task_arena arena(detail::tiles_in_flight(store.value(), options.memory_budget_bytes / 4, 64));
  Context ctx{store.value(), options, masks, arena, {}, {}, {}};
  auto totals = grained_set(ctx);
  GRAIN_TRY(totals);
  auto rounds = fade_distances(ctx);
  GRAIN_TRY(rounds);
  GRAIN_TRY(write_weights(ctx, record));
  record.area_mm2 = area_mm2(totals.value().area);
  record.grained_area_mm2 = area_mm2(totals.value().grained);
  for (std::size_t k = 0; k < masks.mask_count(); ++k) {
    record.masks.push_back({masks.mask(k).text, masks.is_grain_only(k), area_mm2(totals.value().mask_area[k])});
  }
  record.fade_rounds = rounds.value();
  record.seconds = detail::seconds_since(start);
  record.peak_rss_bytes = detail::peak_rss_bytes();
  GRAIN_TRY(write_record(options.work_dir, record));
  GRAIN_TRY(store.value().mark_stage_done(std::string(kMaskStage), {.done = true, .seconds = record.seconds,
                                                                   .peak_rss_bytes = record.peak_rss_bytes}));
  return MaskReport{.already_done = false, .record = std::move(record)};
}

}  // namespace grain::streaming
