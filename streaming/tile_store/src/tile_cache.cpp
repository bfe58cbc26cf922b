// TileCache: an LruCache of tiles whose loader turns a wrong tile id and the caller loader's exceptions into errors
// that name the tile.
#include "grain/streaming/tile_cache.hpp"

#include <exception>
#include <new>
#include <string>
#include <utility>

namespace grain::streaming {

namespace {

using TileResult = Result<std::shared_ptr<const Tile>>;

TileResult call_loader(const TileCache::Loader& loader, TileId id) {
  // The loader is the caller's code: its exceptions become errors like any failed load.
  try {
    Result<Tile> loaded = loader(id);
    if (!loaded.ok()) return loaded.error();
    if (loaded.value().id != id) {
      return Error{ErrorCode::Internal, "tile cache: the loader returned tile " + std::to_string(loaded.value().id) +
                                            " when asked for tile " + std::to_string(id)};
    }
    return std::shared_ptr<const Tile>(std::make_shared<Tile>(std::move(loaded).value()));
  } catch (const std::bad_alloc&) {
    return Error{ErrorCode::TooLarge, "tile " + std::to_string(id) + ": out of memory while loading"};
  } catch (const std::exception& e) {
    return Error{ErrorCode::Internal, "tile " + std::to_string(id) + ": the loader threw: " + e.what()};
  } catch (...) {
    return Error{ErrorCode::Internal, "tile " + std::to_string(id) + ": the loader threw"};
  }
}

LruCache<TileId, Tile>::Loader checked_loader(TileCache::Loader loader) {
  GRAIN_ASSERT(static_cast<bool>(loader));
  return [loader = std::move(loader)](const TileId& id) { return call_loader(loader, id); };
}

}  // namespace

// memory_bytes() walks the attribute streams; the cache measures outside its lock.
TileCache::TileCache(std::uint64_t budget_bytes, Loader loader)
    : cache_(budget_bytes, checked_loader(std::move(loader)), [](const Tile& tile) { return tile.memory_bytes(); }) {}

}  // namespace grain::streaming
