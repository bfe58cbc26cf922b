// LruCache: hits, least-recently-used eviction under the byte budget that never drops the value just inserted,
// errors and exceptions that are not cached, one load per key shared by concurrent callers, put and invalidate.
#include "grain/core/lru_cache.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <map>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace grain {
namespace {

using StringCache = LruCache<int, std::string>;

std::uint64_t string_bytes(const std::string& s) { return s.size(); }

// A loader of `bytes` copies of the key's letter ('a' + key) that counts its calls per key (single thread).
StringCache::Loader counting_loader(std::map<int, int>& calls, std::size_t bytes = 10) {
  return [&calls, bytes](const int& key) -> Result<StringCache::Pointer> {
    ++calls[key];
    return std::make_shared<const std::string>(bytes, static_cast<char>('a' + key));
  };
}

TEST(LruCache, SecondGetOfAKeyIsAHit) {
  std::map<int, int> calls;
  StringCache cache(100, counting_loader(calls), string_bytes);
  const auto first = cache.get(2);
  ASSERT_TRUE(first.ok());
  EXPECT_EQ(*first.value(), std::string(10, 'c'));
  const auto second = cache.get(2);
  ASSERT_TRUE(second.ok());
  EXPECT_EQ(second.value().get(), first.value().get());
  EXPECT_EQ(calls[2], 1);
  const LruCacheStats stats = cache.stats();
  EXPECT_EQ(stats.hits, 1u);
  EXPECT_EQ(stats.misses, 1u);
  EXPECT_EQ(stats.bytes_loaded, 10u);
  EXPECT_EQ(stats.resident_bytes, 10u);
}

TEST(LruCache, EvictsTheLeastRecentlyUsedFirst) {
  std::map<int, int> calls;
  StringCache cache(25, counting_loader(calls), string_bytes);  // room for two values
  ASSERT_TRUE(cache.get(0).ok());
  ASSERT_TRUE(cache.get(1).ok());
  ASSERT_TRUE(cache.get(0).ok());  // 1 is now the least recently used
  ASSERT_TRUE(cache.get(2).ok());
  EXPECT_TRUE(cache.is_resident(0));
  EXPECT_FALSE(cache.is_resident(1));
  EXPECT_TRUE(cache.is_resident(2));
  EXPECT_EQ(cache.resident_bytes(), 20u);
  EXPECT_EQ(cache.stats().evictions, 1u);
  EXPECT_EQ(cache.stats().evicted_in_use, 0u);
}

TEST(LruCache, KeepsTheValueJustInsertedEvenAboveTheBudget) {
  std::map<int, int> calls;
  StringCache cache(20, counting_loader(calls, 50), string_bytes);
  ASSERT_TRUE(cache.get(0).ok());
  EXPECT_TRUE(cache.is_resident(0));
  EXPECT_EQ(cache.resident_bytes(), 50u);
  const auto held = cache.get(1);
  ASSERT_TRUE(held.ok());
  EXPECT_FALSE(cache.is_resident(0));
  EXPECT_TRUE(cache.is_resident(1));
  EXPECT_EQ(cache.stats().peak_resident_bytes, 50u);  // measured after eviction
  ASSERT_TRUE(cache.get(2).ok());
  EXPECT_EQ(cache.stats().evicted_in_use, 1u);  // `held` still points at value 1
}

TEST(LruCache, LoadErrorsReachTheCallerAndAreNotCached) {
  int calls = 0;
  StringCache cache(
      100,
      [&calls](const int& key) -> Result<StringCache::Pointer> {
        if (++calls == 1) return Error{ErrorCode::Io, "key " + std::to_string(key) + ": unreadable"};
        return std::make_shared<const std::string>("ok");
      },
      string_bytes);
  const auto failed = cache.get(4);
  ASSERT_FALSE(failed.ok());
  EXPECT_EQ(failed.error().code, ErrorCode::Io);
  EXPECT_EQ(failed.error().message, "key 4: unreadable");
  EXPECT_FALSE(cache.is_resident(4));
  EXPECT_EQ(cache.stats().load_errors, 1u);
  const auto retried = cache.get(4);
  ASSERT_TRUE(retried.ok());
  EXPECT_EQ(*retried.value(), "ok");
  EXPECT_EQ(calls, 2);
}

TEST(LruCache, ConcurrentMissesOnOneKeyLoadItOnce) {
  constexpr int kThreads = 4;
  std::atomic<int> calls{0};
  StringCache* cache_ptr = nullptr;
  // The loader holds the miss open until every other thread has joined it, so the test does not depend on timing.
  StringCache cache(
      100,
      [&](const int&) -> Result<StringCache::Pointer> {
        ++calls;
        while (cache_ptr->stats().joined_loads < kThreads - 1) std::this_thread::yield();
        return std::make_shared<const std::string>("shared");
      },
      string_bytes);
  cache_ptr = &cache;
  std::vector<const std::string*> seen(kThreads);
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t) {
    threads.emplace_back([&, t] {
      const auto value = cache.get(7);
      seen[static_cast<std::size_t>(t)] = value.ok() ? value.value().get() : nullptr;
    });
  }
  for (std::thread& t : threads) t.join();
  EXPECT_EQ(calls.load(), 1);
  ASSERT_NE(seen[0], nullptr);
  for (const std::string* p : seen) EXPECT_EQ(p, seen[0]);
  EXPECT_EQ(cache.stats().misses, 1u);
}

TEST(LruCache, ALoaderThatThrowsReleasesTheWaitersAndLeavesNothing) {
  StringCache* cache_ptr = nullptr;
  int calls = 0;
  StringCache cache(
      100,
      [&](const int&) -> Result<StringCache::Pointer> {
        if (++calls == 1) {
          while (cache_ptr->stats().joined_loads < 1) std::this_thread::yield();
          throw std::runtime_error("loader broke");
        }
        return std::make_shared<const std::string>("second try");
      },
      string_bytes);
  cache_ptr = &cache;
  std::thread waiter([&] {
    while (cache.stats().misses < 1) std::this_thread::yield();
    EXPECT_THROW((void)cache.get(3), std::runtime_error);  // joined the load that threw
  });
  EXPECT_THROW((void)cache.get(3), std::runtime_error);
  waiter.join();
  EXPECT_FALSE(cache.is_resident(3));
  const auto retried = cache.get(3);
  ASSERT_TRUE(retried.ok());
  EXPECT_EQ(*retried.value(), "second try");
}

TEST(LruCache, PutReplacesAValueAndInvalidateDropsIt) {
  std::map<int, int> calls;
  StringCache cache(100, counting_loader(calls), string_bytes);
  ASSERT_TRUE(cache.get(1).ok());
  const auto replacement = std::make_shared<const std::string>("new");
  cache.put(1, replacement);
  const auto after_put = cache.get(1);
  ASSERT_TRUE(after_put.ok());
  EXPECT_EQ(after_put.value().get(), replacement.get());
  EXPECT_EQ(cache.resident_bytes(), 3u);
  cache.invalidate(1);
  EXPECT_FALSE(cache.is_resident(1));
  EXPECT_EQ(cache.resident_bytes(), 0u);
  ASSERT_TRUE(cache.get(1).ok());
  EXPECT_EQ(calls[1], 2);
  cache.clear();
  EXPECT_EQ(cache.resident_bytes(), 0u);
  EXPECT_EQ(cache.stats().misses, 2u);  // counters stay
}

}  // namespace
}  // namespace grain
