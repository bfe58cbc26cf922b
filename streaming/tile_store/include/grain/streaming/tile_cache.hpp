// TileCache: decoded tiles kept under a byte budget, least recently used evicted first, safe to share between threads.
#pragma once

#include <cstdint>
#include <functional>
#include <list>
#include <memory>
#include <mutex>
#include <unordered_map>

#include "grain/core/status.hpp"
#include "grain/streaming/tile.hpp"

namespace grain::streaming {

/// Counters of a TileCache since it was made. Bytes are Tile::memory_bytes().
struct TileCacheStats {
  std::uint64_t hits = 0;          ///< get() answered from a resident tile
  std::uint64_t misses = 0;        ///< get() that called the loader
  std::uint64_t joined_loads = 0;  ///< get() that waited for another thread's load of the same tile
  std::uint64_t load_errors = 0;   ///< loader calls that failed (not cached)
  std::uint64_t evictions = 0;     ///< tiles dropped to get back under the budget
  std::uint64_t evicted_in_use = 0;  ///< of those, tiles a caller still held (their memory outlives the eviction)
  std::uint64_t bytes_loaded = 0;  ///< memory_bytes() of every tile the loader returned
  std::uint64_t resident_bytes = 0;
  std::uint64_t peak_resident_bytes = 0;
};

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
  ~TileCache();

  /// The tile `id`: the resident one (a hit, marked most recently used), else the loader's (a miss, then inserted).
  /// Errors: the loader's error, prefixed with nothing (the loader names its file); Internal when the loader returns a
  /// tile with another id or throws. A failed load leaves nothing in the cache; the next get() tries again.
  Result<std::shared_ptr<const Tile>> get(TileId id);

  /// Inserts or replaces tile->id as the most recently used (a stage rewrote it). A load of that tile already in
  /// flight still answers the callers waiting for it, but its result is not inserted. tile must not be null.
  void put(std::shared_ptr<const Tile> tile);

  /// Drops tile `id` if resident (its file changed); an in-flight load of it is not inserted when it finishes.
  void invalidate(TileId id);

  /// Drops every resident tile (counters stay).
  void clear();

  bool is_resident(TileId id) const;
  std::uint64_t resident_bytes() const;
  std::uint64_t budget_bytes() const { return budget_bytes_; }
  TileCacheStats stats() const;

 private:
  struct Resident {
    std::shared_ptr<const Tile> tile;
    std::uint64_t bytes = 0;
    std::list<TileId>::iterator lru;  // position in lru_ (front = most recent)
  };
  struct Pending;

  Result<std::shared_ptr<const Tile>> load(TileId id, const std::shared_ptr<Pending>& pending);
  Result<std::shared_ptr<const Tile>> call_loader(TileId id);
  // Callers hold mutex_.
  void insert_locked(std::shared_ptr<const Tile> tile, std::uint64_t bytes);
  void erase_locked(std::unordered_map<TileId, Resident>::iterator it);
  void evict_locked(TileId keep);
  void supersede_pending_locked(TileId id);

  const std::uint64_t budget_bytes_;
  const Loader loader_;
  mutable std::mutex mutex_;
  std::unordered_map<TileId, Resident> resident_;
  std::list<TileId> lru_;
  std::unordered_map<TileId, std::shared_ptr<Pending>> pending_;
  TileCacheStats stats_;
};

}  // namespace grain::streaming
