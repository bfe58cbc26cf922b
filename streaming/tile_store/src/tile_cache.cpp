// TileCache: an LRU list and a map under one mutex; loads run outside it, one per tile, shared through a future.
#include "grain/streaming/tile_cache.hpp"

#include <exception>
#include <future>
#include <new>
#include <string>
#include <utility>

namespace grain::streaming {

using TileResult = Result<std::shared_ptr<const Tile>>;

// One load in flight: the thread that started it fulfils the promise, the threads that joined wait on the future.
struct TileCache::Pending {
  std::promise<TileResult> promise;
  std::shared_future<TileResult> future = promise.get_future().share();
  bool superseded = false;  // put()/invalidate() happened meanwhile: answer the callers but do not insert
};

TileCache::TileCache(std::uint64_t budget_bytes, Loader loader)
    : budget_bytes_(budget_bytes), loader_(std::move(loader)) {
  GRAIN_ASSERT(static_cast<bool>(loader_));
}

TileCache::~TileCache() = default;

TileResult TileCache::get(TileId id) {
  std::shared_ptr<Pending> pending;
  {
    std::unique_lock lock(mutex_);
    if (const auto it = resident_.find(id); it != resident_.end()) {
      ++stats_.hits;
      lru_.splice(lru_.begin(), lru_, it->second.lru);
      return it->second.tile;
    }
    if (const auto it = pending_.find(id); it != pending_.end()) {
      ++stats_.joined_loads;
      const std::shared_future<TileResult> future = it->second->future;
      lock.unlock();
      return future.get();
    }
    ++stats_.misses;
    pending = std::make_shared<Pending>();
    pending_.emplace(id, pending);
  }
  return load(id, pending);
}

TileResult TileCache::load(TileId id, const std::shared_ptr<Pending>& pending) {
  TileResult result = call_loader(id);
  // Measured outside the lock: memory_bytes() walks the attribute streams.
  const std::uint64_t bytes = result.ok() ? result.value()->memory_bytes() : 0;
  {
    const std::lock_guard lock(mutex_);
    if (!pending->superseded) pending_.erase(id);
    if (result.ok()) {
      stats_.bytes_loaded += bytes;
      if (!pending->superseded) insert_locked(result.value(), bytes);
    } else {
      ++stats_.load_errors;
    }
  }
  pending->promise.set_value(result);
  return result;
}

TileResult TileCache::call_loader(TileId id) {
  // The loader is the caller's code: an exception must not leave the joined waiters blocked forever.
  try {
    Result<Tile> loaded = loader_(id);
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

void TileCache::put(std::shared_ptr<const Tile> tile) {
  GRAIN_ASSERT(tile != nullptr);
  const std::uint64_t bytes = tile->memory_bytes();
  const std::lock_guard lock(mutex_);
  supersede_pending_locked(tile->id);
  insert_locked(std::move(tile), bytes);
}

void TileCache::invalidate(TileId id) {
  const std::lock_guard lock(mutex_);
  supersede_pending_locked(id);
  if (const auto it = resident_.find(id); it != resident_.end()) erase_locked(it);
}

void TileCache::clear() {
  const std::lock_guard lock(mutex_);
  resident_.clear();
  lru_.clear();
  stats_.resident_bytes = 0;
}

bool TileCache::is_resident(TileId id) const {
  const std::lock_guard lock(mutex_);
  return resident_.count(id) != 0;
}

std::uint64_t TileCache::resident_bytes() const {
  const std::lock_guard lock(mutex_);
  return stats_.resident_bytes;
}

TileCacheStats TileCache::stats() const {
  const std::lock_guard lock(mutex_);
  return stats_;
}

void TileCache::insert_locked(std::shared_ptr<const Tile> tile, std::uint64_t bytes) {
  const TileId id = tile->id;
  if (const auto it = resident_.find(id); it != resident_.end()) erase_locked(it);
  lru_.push_front(id);
  resident_.emplace(id, Resident{std::move(tile), bytes, lru_.begin()});
  stats_.resident_bytes += bytes;
  evict_locked(id);
  if (stats_.resident_bytes > stats_.peak_resident_bytes) stats_.peak_resident_bytes = stats_.resident_bytes;
}

void TileCache::erase_locked(std::unordered_map<TileId, Resident>::iterator it) {
  stats_.resident_bytes -= it->second.bytes;
  lru_.erase(it->second.lru);
  resident_.erase(it);
}

void TileCache::evict_locked(TileId keep) {
  while (stats_.resident_bytes > budget_bytes_ && !lru_.empty() && lru_.back() != keep) {
    const auto it = resident_.find(lru_.back());
    ++stats_.evictions;
    if (it->second.tile.use_count() > 1) ++stats_.evicted_in_use;
    erase_locked(it);
  }
}

void TileCache::supersede_pending_locked(TileId id) {
  if (const auto it = pending_.find(id); it != pending_.end()) {
    it->second->superseded = true;
    pending_.erase(it);
  }
}

}  // namespace grain::streaming
