// TileCache: decoded tiles kept under a byte budget, least recently used evicted first, safe to share between threads
// (an LruCache of tiles whose loader reports a tile's failures by its id).
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <utility>

#include "grain/core/lru_cache.hpp"
#include "grain/core/status.hpp"
#include "grain/streaming/tile.hpp"

namespace grain::streaming {

/// Counters of a TileCache since it was made. Bytes are Tile::memory_bytes().
using TileCacheStats = LruCacheStats;

/// Keeps decoded tiles in memory under a byte budget, evicting the least recently used.
///
/// Budget: the cache accounts the Tile::memory_bytes() of the tiles it references. After every insertion it evicts
/// least-recently-used tiles until resident_bytes() <= budget_bytes(), but never the tile just inserted, so
/// resident_bytes() <= max(budget, largest tile) <= budget + one tile. Outside the budget: tiles callers still hold
/// through their shared_ptr after eviction (stats().evicted_in_use counts them) and tiles being loaded (at most one per
/// concurrent get()). Callers that must stay within a process-wide limit drop their pointers early.
///
/// Threads: every member is thread-safe. Concurrent misses on the same tile call the loader once; the other callers
/// wait for it. Misses on different tiles load in parallel: the loader runs without the cache's lock held, so it may
/// be slow (disk, decode) and may itself call get() for other tiles (never for the tile it is loading).
class TileCache {
 public:
  /// Produces tile `id` (read and decode its file, say). Its errors are passed to the caller of get() and not cached.
  /// It is called from the threads that call get(), possibly several at once for different tiles.
  using Loader = std::function<Result<Tile>(TileId)>;

  TileCache(std::uint64_t budget_bytes, Loader loader);
  TileCache(const TileCache&) = delete;
  TileCache& operator=(const TileCache&) = delete;

  /// The tile `id`: the resident one (a hit, marked most recently used), else the loader's (a miss, then inserted).
  /// Errors: the loader's error, prefixed with nothing (the loader names its file); Internal when the loader returns a
  /// tile with another id or throws. A failed load leaves nothing in the cache; the next get() tries again.
  Result<std::shared_ptr<const Tile>> get(TileId id) { return cache_.get(id); }

  /// Inserts or replaces tile->id as the most recently used (a stage rewrote it). A load of that tile already in
  /// flight still answers the callers waiting for it, but its result is not inserted. tile must not be null.
  void put(std::shared_ptr<const Tile> tile) {
    GRAIN_ASSERT(tile != nullptr);
    const TileId id = tile->id;
    cache_.put(id, std::move(tile));
  }

  /// Drops tile `id` if resident (its file changed); an in-flight load of it is not inserted when it finishes.
  void invalidate(TileId id) { cache_.invalidate(id); }

  /// Drops every resident tile (counters stay).
  void clear() { cache_.clear(); }

  bool is_resident(TileId id) const { return cache_.is_resident(id); }
  std::uint64_t resident_bytes() const { return cache_.resident_bytes(); }
  std::uint64_t budget_bytes() const { return cache_.budget_bytes(); }
  TileCacheStats stats() const { return cache_.stats(); }

 private:
  LruCache<TileId, Tile> cache_;
};

}  // namespace grain::streaming
