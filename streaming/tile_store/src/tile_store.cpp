// TileStore: the manifest and a TileCache whose loader reads and checks tile files against the manifest.
#include "grain/streaming/tile_store.hpp"

#include <mutex>
#include <string>
#include <system_error>

#include "grain/streaming/tile_codec.hpp"

namespace grain::streaming {

struct TileStore::State {
  std::filesystem::path work_dir;
  WorkManifest manifest;
  mutable std::mutex manifest_mutex;  // tile byte counts and stages
  std::unique_ptr<TileCache> cache;

  // A tile file must be the tile the manifest describes: a stale or swapped file is refused by name.
  Result<Tile> load(TileId id) const {
    const std::filesystem::path path = tile_file_path(work_dir, id);
    Result<Tile> tile = read_tile_file(path);
    GRAIN_TRY(tile);
    const Tile& t = tile.value();
    const TileRecord& r = manifest.tiles[id];
    if (t.id != id || t.owned_count() != r.owned_vertices || t.ghost_count() != r.ghosts ||
        t.triangle_count() != r.triangles || !(Box3f{t.bounds_min, t.bounds_max} == r.bounds)) {
      return error_in(ErrorCode::Malformed, path.string(),
                      "tile " + std::to_string(t.id) + " does not match the manifest's tile " + std::to_string(id) +
                          " (id, counts or bounds differ)");
    }
    return tile;
  }
};

TileStore::TileStore(std::unique_ptr<State> state) : state_(std::move(state)) {}
TileStore::TileStore(TileStore&&) noexcept = default;
TileStore& TileStore::operator=(TileStore&&) noexcept = default;
TileStore::~TileStore() = default;

Result<TileStore> TileStore::open(const std::filesystem::path& work_dir, std::uint64_t cache_budget_bytes) {
  auto manifest = read_manifest(work_dir);
  GRAIN_TRY(manifest);
  if (!manifest.value().is_stage_done("ingest")) {
    return stage_missing_in(ErrorCode::InvalidArgument, work_dir.string(), "the ingest stage has not finished",
                            "ingest");
  }
  auto state = std::make_unique<State>();
  state->work_dir = work_dir;
  state->manifest = std::move(manifest).value();
  const State* raw = state.get();
  state->cache = std::make_unique<TileCache>(cache_budget_bytes, [raw](TileId id) { return raw->load(id); });
  return TileStore(std::move(state));
}

const std::filesystem::path& TileStore::work_dir() const { return state_->work_dir; }
const WorkManifest& TileStore::manifest() const { return state_->manifest; }

namespace {

// InvalidArgument naming the folder when the store has no tile `id`.
Status check_tile_id(const TileStore& store, TileId id) {
  if (id < store.tile_count()) return {};
  return error_in(ErrorCode::InvalidArgument, store.work_dir().string(),
                  "tile " + std::to_string(id) + " does not exist (" + std::to_string(store.tile_count()) + " tiles)");
}

}  // namespace

Result<std::shared_ptr<const Tile>> TileStore::tile(TileId id) {
  GRAIN_TRY(check_tile_id(*this, id));
  return state_->cache->get(id);
}

Result<Tile> TileStore::read_tile(TileId id) const {
  GRAIN_TRY(check_tile_id(*this, id));
  return state_->load(id);
}

Status TileStore::write_tile(const Tile& tile) { return write_tile(Tile(tile)); }

Status TileStore::write_tile(Tile&& moved) {
  const Tile& tile = moved;
  GRAIN_TRY(check_tile_id(*this, tile.id));
  const TileRecord& r = state_->manifest.tiles[tile.id];
  if (tile.owned_count() != r.owned_vertices || tile.ghost_count() != r.ghosts ||
      tile.triangle_count() != r.triangles || !(Box3f{tile.bounds_min, tile.bounds_max} == r.bounds)) {
    return error_in(ErrorCode::InvalidArgument, tile_path(tile.id).string(),
                    "a stage may change a tile's attributes, not its geometry (counts or bounds differ)");
  }
  const std::filesystem::path path = tile_path(tile.id);
  // The streams the stage left as they were keep their blobs; the cached copy, when there is one, is what the file
  // decodes to (the store writes its tiles and updates its cache), so they are compared with it, not decompressed.
  std::shared_ptr<const Tile> cached;
  if (state_->cache->is_resident(tile.id)) {
    auto got = state_->cache->get(tile.id);
    if (got.ok()) cached = std::move(got).value();
  }
  GRAIN_TRY(write_tile_file(path, tile, {}, /*reuse_existing=*/true, cached.get()));
  std::error_code ec;
  const std::uint64_t bytes = std::filesystem::file_size(path, ec);
  if (ec) return io_error(path, "cannot stat tile file", ec.value());
  {
    const std::lock_guard lock(state_->manifest_mutex);
    state_->manifest.tiles[tile.id].bytes = bytes;
  }
  state_->cache->put(std::make_shared<const Tile>(std::move(moved)));
  return {};
}

Status TileStore::mark_stage_done(const std::string& name, const StageRecord& record) {
  if (name.empty() || name == "ingest") {
    return error_in(ErrorCode::InvalidArgument, work_dir().string(),
                    "stage name '" + name + "' cannot be marked done by a later stage");
  }
  const std::lock_guard lock(state_->manifest_mutex);
  StageRecord done = record;
  done.done = true;
  WorkManifest updated = state_->manifest;
  updated.stages[name] = done;
  GRAIN_TRY(write_manifest(work_dir(), updated));
  state_->manifest.stages[name] = done;  // in place: loads running meanwhile read the tile records
  return {};
}

TileCacheStats TileStore::cache_stats() const { return state_->cache->stats(); }

void TileStore::drop_cached_tiles() { state_->cache->clear(); }

}  // namespace grain::streaming
