// LruCache: shared values by key under a byte budget, least recently used evicted first; loads run outside the
// lock, one per key, their result shared with concurrent callers through a future.
#pragma once

#include <cstdint>
#include <exception>
#include <functional>
#include <future>
#include <list>
#include <memory>
#include <mutex>
#include <unordered_map>
#include <utility>

#include "grain/core/assert.hpp"
#include "grain/core/status.hpp"

namespace grain {

/// Counters of an LruCache since it was made. Bytes are the cache's measure of its values.
struct LruCacheStats {
  std::uint64_t hits = 0;            ///< get() answered from a resident value
  std::uint64_t misses = 0;          ///< get() that called the loader
  std::uint64_t joined_loads = 0;    ///< get() that waited for another thread's load of the same key
  std::uint64_t load_errors = 0;     ///< loader calls that failed (not cached)
  std::uint64_t evictions = 0;       ///< values dropped to get back under the budget
  std::uint64_t evicted_in_use = 0;  ///< of those, values a caller still held (their memory outlives the eviction)
  std::uint64_t bytes_loaded = 0;    ///< the measure of every value the loader returned
  std::uint64_t resident_bytes = 0;
  std::uint64_t peak_resident_bytes = 0;  ///< after eviction, so at most max(budget, largest value)
};

/// Keeps values (shared, immutable) by key under a byte budget, evicting the least recently used.
///
/// Budget: the cache accounts `bytes_of(value)` of the values it references. After every insertion it evicts
/// least-recently-used values until resident_bytes() <= budget_bytes(), but never the value just inserted, so
/// resident_bytes() <= max(budget, largest value). Outside the budget: values callers still hold after eviction
/// (stats().evicted_in_use counts them) and values being loaded (at most one per concurrent get()).
///
/// Threads: every member is thread-safe. Concurrent misses on one key call the loader once; the other callers wait
/// for it and get its result (its error too). Misses on different keys load in parallel: the loader and bytes_of
/// run without the cache's lock held, so the loader may be slow (disk, decode) and may itself call get() for other
/// keys (never for the key it is loading). A loader that throws passes its exception to every waiting caller and
/// leaves nothing behind.
template <class Key, class Value>
class LruCache {
 public:
  using Pointer = std::shared_ptr<const Value>;
  /// Produces the value of a key. Its errors go to the callers of get() and are not cached. Never returns null.
  using Loader = std::function<Result<Pointer>(const Key&)>;
  /// The bytes a value accounts for; the same for the same value every time.
  using Measure = std::function<std::uint64_t(const Value&)>;

  LruCache(std::uint64_t budget_bytes, Loader loader, Measure bytes_of)
      : budget_bytes_(budget_bytes), loader_(std::move(loader)), bytes_of_(std::move(bytes_of)) {
    GRAIN_ASSERT(static_cast<bool>(loader_) && static_cast<bool>(bytes_of_));
  }
  LruCache(const LruCache&) = delete;
  LruCache& operator=(const LruCache&) = delete;

  /// The value of `key`: the resident one (a hit, marked most recently used), else the loader's (a miss, then
  /// inserted as the most recently used). Errors: the loader's; a failed load leaves nothing, the next get() retries.
  Result<Pointer> get(const Key& key) {
    std::shared_ptr<Pending> pending;
    {
      std::unique_lock lock(mutex_);
      if (const auto it = resident_.find(key); it != resident_.end()) {
        ++stats_.hits;
        lru_.splice(lru_.begin(), lru_, it->second.lru);
        return it->second.value;
      }
      if (const auto it = pending_.find(key); it != pending_.end()) {
        ++stats_.joined_loads;
        const std::shared_future<Result<Pointer>> future = it->second->future;
        lock.unlock();
        return future.get();
      }
      ++stats_.misses;
      pending = std::make_shared<Pending>();
      pending_.emplace(key, pending);
    }
    return load(key, *pending);
  }

  /// Inserts or replaces `key`'s value as the most recently used. A load of that key already in flight still answers
  /// the callers waiting for it, but its result is not inserted. value must not be null.
  void put(const Key& key, Pointer value) {
    GRAIN_ASSERT(value != nullptr);
    const std::uint64_t bytes = bytes_of_(*value);
    const std::lock_guard lock(mutex_);
    supersede_pending_locked(key);
    insert_locked(key, std::move(value), bytes);
  }

  /// Drops `key`'s value if resident; a load of it in flight is not inserted when it finishes.
  void invalidate(const Key& key) {
    const std::lock_guard lock(mutex_);
    supersede_pending_locked(key);
    if (const auto it = resident_.find(key); it != resident_.end()) erase_locked(it);
  }

  /// Drops every resident value (counters stay).
  void clear() {
    const std::lock_guard lock(mutex_);
    resident_.clear();
    lru_.clear();
    stats_.resident_bytes = 0;
  }

  bool is_resident(const Key& key) const {
    const std::lock_guard lock(mutex_);
    return resident_.count(key) != 0;
  }
  std::uint64_t resident_bytes() const {
    const std::lock_guard lock(mutex_);
    return stats_.resident_bytes;
  }
  std::uint64_t budget_bytes() const { return budget_bytes_; }
  LruCacheStats stats() const {
    const std::lock_guard lock(mutex_);
    return stats_;
  }

 private:
  struct Resident {
    Pointer value;
    std::uint64_t bytes = 0;
    typename std::list<Key>::iterator lru;  // position in lru_ (front = most recent)
  };
  using ResidentMap = std::unordered_map<Key, Resident>;
  // One load in flight: the thread that started it fulfils the promise, the threads that joined wait on the future.
  struct Pending {
    std::promise<Result<Pointer>> promise;
    std::shared_future<Result<Pointer>> future = promise.get_future().share();
    bool superseded = false;  // put()/invalidate() happened meanwhile: answer the callers but do not insert
  };

  Result<Pointer> load(const Key& key, Pending& pending) {
    Result<Pointer> result = Error{};
    std::uint64_t bytes = 0;
    try {
      result = loader_(key);
      if (result.ok()) bytes = bytes_of_(*result.value());
    } catch (...) {
      // Waiters must not block forever on a loader that threw.
      {
        const std::lock_guard lock(mutex_);
        if (!pending.superseded) pending_.erase(key);
        ++stats_.load_errors;
      }
      pending.promise.set_exception(std::current_exception());
      throw;
    }
    {
      const std::lock_guard lock(mutex_);
      if (!pending.superseded) pending_.erase(key);
      if (result.ok()) {
        stats_.bytes_loaded += bytes;
        if (!pending.superseded) insert_locked(key, result.value(), bytes);
      } else {
        ++stats_.load_errors;
      }
    }
    pending.promise.set_value(result);
    return result;
  }

  // Callers of the *_locked members hold mutex_.
  void insert_locked(const Key& key, Pointer value, std::uint64_t bytes) {
    if (const auto it = resident_.find(key); it != resident_.end()) erase_locked(it);
    lru_.push_front(key);
    resident_.emplace(key, Resident{std::move(value), bytes, lru_.begin()});
    stats_.resident_bytes += bytes;
    // The value just inserted is at the front: evicting from the back while more than one is resident keeps it.
    while (stats_.resident_bytes > budget_bytes_ && lru_.size() > 1) {
      const auto victim = resident_.find(lru_.back());
      ++stats_.evictions;
      if (victim->second.value.use_count() > 1) ++stats_.evicted_in_use;
      erase_locked(victim);
    }
    if (stats_.resident_bytes > stats_.peak_resident_bytes) stats_.peak_resident_bytes = stats_.resident_bytes;
  }

  void erase_locked(typename ResidentMap::iterator it) {
    stats_.resident_bytes -= it->second.bytes;
    lru_.erase(it->second.lru);
    resident_.erase(it);
  }

  void supersede_pending_locked(const Key& key) {
    if (const auto it = pending_.find(key); it != pending_.end()) {
      it->second->superseded = true;
      pending_.erase(it);
    }
  }

  const std::uint64_t budget_bytes_;
  const Loader loader_;
  const Measure bytes_of_;
  mutable std::mutex mutex_;
  ResidentMap resident_;
  std::list<Key> lru_;
  std::unordered_map<Key, std::shared_ptr<Pending>> pending_;
  LruCacheStats stats_;
};

}  // namespace grain
