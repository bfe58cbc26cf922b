#include "grain/streaming/tile_cache.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <map>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <vector>

namespace grain::streaming {
namespace {

// A tile whose memory grows with `vertices`: owned positions only, ids as requested.
Tile sized_tile(TileId id, std::uint32_t vertices) {
  Tile tile;
  tile.id = id;
  tile.owned_positions.assign(vertices, Vec3f{float(id), 0.0f, 0.0f});
  return tile;
}

// Counts loader calls per tile id (thread-safe).
class CountingLoader {
 public:
  explicit CountingLoader(std::uint32_t vertices = 1000) : vertices_(vertices) {}
  TileCache::Loader loader() {
    return [this](TileId id) -> Result<Tile> {
      const std::lock_guard lock(mutex_);
      ++calls_[id];
      return sized_tile(id, vertices_);
    };
  }
  int calls(TileId id) {
    const std::lock_guard lock(mutex_);
    return calls_[id];
  }

 private:
  std::uint32_t vertices_;
  std::mutex mutex_;
  std::map<TileId, int> calls_;
};

const std::uint64_t kTileBytes = sized_tile(0, 1000).memory_bytes();

TEST(TileCache, SecondGetOfATileIsAHit) {
  CountingLoader counting;
  TileCache cache(10 * kTileBytes, counting.loader());
  Result<std::shared_ptr<const Tile>> first = cache.get(3);
  ASSERT_TRUE(first.ok());
  EXPECT_EQ(first.value()->id, 3u);
  Result<std::shared_ptr<const Tile>> second = cache.get(3);
  ASSERT_TRUE(second.ok());
  EXPECT_EQ(second.value().get(), first.value().get());
  EXPECT_EQ(counting.calls(3), 1);
  const TileCacheStats stats = cache.stats();
  EXPECT_EQ(stats.hits, 1u);
  EXPECT_EQ(stats.misses, 1u);
  EXPECT_EQ(stats.bytes_loaded, kTileBytes);
  EXPECT_EQ(stats.resident_bytes, kTileBytes);
  EXPECT_EQ(cache.resident_bytes(), kTileBytes);
}

TEST(TileCache, EvictsTheLeastRecentlyUsedTileUnderATinyBudget) {
  CountingLoader counting;
  TileCache cache(2 * kTileBytes + kTileBytes / 2, counting.loader());  // room for two tiles
  ASSERT_TRUE(cache.get(0).ok());
  ASSERT_TRUE(cache.get(1).ok());
  ASSERT_TRUE(cache.get(0).ok());  // 0 is now more recent than 1
  ASSERT_TRUE(cache.get(2).ok());  // evicts 1
  EXPECT_TRUE(cache.is_resident(0));
  EXPECT_FALSE(cache.is_resident(1));
  EXPECT_TRUE(cache.is_resident(2));
  ASSERT_TRUE(cache.get(1).ok());  // a miss again; evicts 0, the least recent
  EXPECT_FALSE(cache.is_resident(0));
  EXPECT_EQ(counting.calls(1), 2);
  const TileCacheStats stats = cache.stats();
  EXPECT_EQ(stats.misses, 4u);
  EXPECT_EQ(stats.hits, 1u);
  EXPECT_EQ(stats.evictions, 2u);
  EXPECT_EQ(stats.resident_bytes, 2 * kTileBytes);
  EXPECT_EQ(stats.peak_resident_bytes, 2 * kTileBytes);
}

TEST(TileCache, EvictedTilesStillHeldByACallerAreCounted) {
  CountingLoader counting;
  TileCache cache(kTileBytes, counting.loader());
  Result<std::shared_ptr<const Tile>> held = cache.get(0);
  ASSERT_TRUE(held.ok());
  ASSERT_TRUE(cache.get(1).ok());  // evicts 0, which `held` keeps alive
  EXPECT_EQ(held.value()->id, 0u);
  EXPECT_EQ(cache.stats().evicted_in_use, 1u);
  EXPECT_EQ(cache.resident_bytes(), kTileBytes);
}

TEST(TileCache, KeepsATileLargerThanTheBudgetUntilTheNextOne) {
  CountingLoader counting(5000);
  TileCache cache(kTileBytes, counting.loader());
  ASSERT_TRUE(cache.get(0).ok());
  EXPECT_TRUE(cache.is_resident(0));
  ASSERT_TRUE(cache.get(0).ok());
  EXPECT_EQ(counting.calls(0), 1);
  ASSERT_TRUE(cache.get(1).ok());
  EXPECT_FALSE(cache.is_resident(0));
  EXPECT_EQ(cache.resident_bytes(), sized_tile(1, 5000).memory_bytes());
}

TEST(TileCache, LoadErrorsPropagateAndAreNotCached) {
  int calls = 0;
  TileCache cache(10 * kTileBytes, [&calls](TileId id) -> Result<Tile> {
    if (++calls == 1) return Error{ErrorCode::Malformed, "tiles/000004.tile: tile 4: header: checksum mismatch"};
    return sized_tile(id, 10);
  });
  Result<std::shared_ptr<const Tile>> failed = cache.get(4);
  ASSERT_FALSE(failed.ok());
  EXPECT_EQ(failed.error().code, ErrorCode::Malformed);
  EXPECT_EQ(failed.error().message, "tiles/000004.tile: tile 4: header: checksum mismatch");
  EXPECT_FALSE(cache.is_resident(4));
  EXPECT_EQ(cache.resident_bytes(), 0u);
  ASSERT_TRUE(cache.get(4).ok());
  EXPECT_EQ(calls, 2);
  EXPECT_EQ(cache.stats().load_errors, 1u);
  EXPECT_EQ(cache.stats().misses, 2u);
}

TEST(TileCache, LoaderThatThrowsOrReturnsAnotherTileGivesAnError) {
  TileCache cache(kTileBytes, [](TileId id) -> Result<Tile> {
    if (id == 1) throw std::runtime_error("disk on fire");
    return sized_tile(id + 1, 10);
  });
  Result<std::shared_ptr<const Tile>> thrown = cache.get(1);
  ASSERT_FALSE(thrown.ok());
  EXPECT_EQ(thrown.error().code, ErrorCode::Internal);
  EXPECT_EQ(thrown.error().message, "tile 1: the loader threw: disk on fire");
  Result<std::shared_ptr<const Tile>> wrong = cache.get(2);
  ASSERT_FALSE(wrong.ok());
  EXPECT_EQ(wrong.error().message, "tile cache: the loader returned tile 3 when asked for tile 2");
  EXPECT_EQ(cache.resident_bytes(), 0u);
}

TEST(TileCache, ConcurrentGetsOfOneTileLoadItOnce) {
  constexpr int kThreads = 4;
  std::atomic<int> calls{0};
  TileCache* cache_ptr = nullptr;
  // The loader holds the miss open until every other thread has joined it, so the test does not depend on timing.
  TileCache cache(10 * kTileBytes, [&](TileId id) -> Result<Tile> {
    ++calls;
    while (cache_ptr->stats().joined_loads < kThreads - 1) std::this_thread::yield();
    return sized_tile(id, 100);
  });
  cache_ptr = &cache;
  std::vector<const Tile*> seen(kThreads);
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t) {
    threads.emplace_back([&, t] {
      Result<std::shared_ptr<const Tile>> tile = cache.get(7);
      seen[static_cast<std::size_t>(t)] = tile.ok() ? tile.value().get() : nullptr;
    });
  }
  for (std::thread& t : threads) t.join();
  EXPECT_EQ(calls.load(), 1);
  for (const Tile* p : seen) EXPECT_EQ(p, seen[0]);
  ASSERT_NE(seen[0], nullptr);
  EXPECT_EQ(cache.stats().misses, 1u);
  EXPECT_EQ(cache.stats().joined_loads, static_cast<std::uint64_t>(kThreads - 1));
}

TEST(TileCache, LoadsOfDifferentTilesRunInParallel) {
  // Tile 1's load waits for tile 2's load to start: possible only if no lock is held while loading. A bounded wait
  // turns a regression into a failure rather than a hang.
  std::atomic<bool> second_started{false};
  std::atomic<bool> overlapped{false};
  TileCache cache(10 * kTileBytes, [&](TileId id) -> Result<Tile> {
    if (id == 2) second_started = true;
    if (id == 1) {
      const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
      while (!second_started && std::chrono::steady_clock::now() < deadline) std::this_thread::yield();
      overlapped = second_started.load();
    }
    return sized_tile(id, 10);
  });
  std::thread first([&] { EXPECT_TRUE(cache.get(1).ok()); });
  while (cache.stats().misses < 1) std::this_thread::yield();
  EXPECT_TRUE(cache.get(2).ok());
  first.join();
  EXPECT_TRUE(overlapped.load());
}

TEST(TileCache, PeakResidentBytesNeverExceedBudgetPlusOneTile) {
  // Tiles of different sizes, fetched by several threads in a fixed pseudo-random order.
  const auto vertices_of = [](TileId id) { return 200 + (id * 7919u) % 1800; };
  std::uint64_t largest = 0;
  for (TileId id = 0; id < 40; ++id) largest = std::max(largest, sized_tile(id, vertices_of(id)).memory_bytes());
  const std::uint64_t budget = 5 * kTileBytes;
  TileCache cache(budget, [&](TileId id) -> Result<Tile> { return sized_tile(id, vertices_of(id)); });
  std::vector<std::thread> threads;
  for (std::uint32_t t = 0; t < 3; ++t) {
    threads.emplace_back([&cache, t] {
      std::uint32_t state = 12345 + t;
      for (int i = 0; i < 2000; ++i) {
        state = state * 1664525u + 1013904223u;
        const TileId id = (state >> 8) % 40;
        Result<std::shared_ptr<const Tile>> tile = cache.get(id);
        EXPECT_TRUE(tile.ok() && tile.value()->id == id);
      }
    });
  }
  for (std::thread& t : threads) t.join();
  const TileCacheStats stats = cache.stats();
  EXPECT_LE(stats.peak_resident_bytes, budget + largest);
  EXPECT_LE(stats.resident_bytes, budget + largest);
  EXPECT_GT(stats.evictions, 0u);
  EXPECT_EQ(stats.hits + stats.misses + stats.joined_loads, 6000u);
}

TEST(TileCache, PutReplacesAResidentTileAndInvalidateDropsIt) {
  CountingLoader counting;
  TileCache cache(10 * kTileBytes, counting.loader());
  ASSERT_TRUE(cache.get(5).ok());
  auto rewritten = std::make_shared<Tile>(sized_tile(5, 3));
  rewritten->bounds_max = {1.0f, 2.0f, 3.0f};
  cache.put(rewritten);
  Result<std::shared_ptr<const Tile>> after_put = cache.get(5);
  ASSERT_TRUE(after_put.ok());
  EXPECT_EQ(after_put.value().get(), rewritten.get());
  EXPECT_EQ(cache.resident_bytes(), rewritten->memory_bytes());
  cache.invalidate(5);
  EXPECT_FALSE(cache.is_resident(5));
  EXPECT_EQ(cache.resident_bytes(), 0u);
  ASSERT_TRUE(cache.get(5).ok());
  EXPECT_EQ(counting.calls(5), 2);
}

TEST(TileCache, ALoadSupersededByPutIsNotInserted) {
  std::atomic<bool> release{false};
  TileCache* cache_ptr = nullptr;
  TileCache cache(10 * kTileBytes, [&](TileId id) -> Result<Tile> {
    while (!release) std::this_thread::yield();
    return sized_tile(id, 50);
  });
  cache_ptr = &cache;
  std::shared_ptr<const Tile> loaded;
  std::thread loader_thread([&] {
    Result<std::shared_ptr<const Tile>> t = cache_ptr->get(8);
    if (t.ok()) loaded = t.value();
  });
  while (cache.stats().misses < 1) std::this_thread::yield();
  auto newer = std::make_shared<const Tile>(sized_tile(8, 2));
  cache.put(newer);
  release = true;
  loader_thread.join();
  ASSERT_NE(loaded, nullptr);
  EXPECT_EQ(loaded->owned_count(), 50u);  // the caller that asked before put() got the load it started
  Result<std::shared_ptr<const Tile>> now = cache.get(8);
  ASSERT_TRUE(now.ok());
  EXPECT_EQ(now.value().get(), newer.get());
  EXPECT_EQ(cache.resident_bytes(), newer->memory_bytes());
}

}  // namespace
}  // namespace grain::streaming
