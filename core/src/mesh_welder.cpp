// MeshWelder: open-addressing hash of uint32 vertex ids whose keys are read back from the positions array.
#include "grain/core/mesh_welder.hpp"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <new>
#include <string>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace grain {
namespace {

constexpr std::uint32_t kEmptySlot = 0xFFFFFFFFu;
constexpr std::size_t kInitialSlots = 1024;

std::uint64_t mix64(std::uint64_t h) {  // the splitmix64 finaliser: every input bit affects every output bit
  h ^= h >> 30;
  h *= 0xBF58476D1CE4E5B9ull;
  h ^= h >> 27;
  h *= 0x94D049BB133111EBull;
  h ^= h >> 31;
  return h;
}

// +0.0 for -0.0 so both zeros hash alike (they already compare equal).
std::uint32_t canonical_bits(float v) { return std::bit_cast<std::uint32_t>(v == 0.0f ? 0.0f : v); }

double snapped(float v, double tolerance) {
  const double s = std::round(static_cast<double>(v) / tolerance);
  return s == 0.0 ? 0.0 : s;
}

// Lookups hit random places of the slot and position arrays; with 4 KiB pages nearly every one is also a TLB
// miss. Asking for transparent huge pages on those arrays (a hint; no effect where unsupported or disabled)
// measured 10-20 % faster welding at 12 M vertices.
template <class T>
void advise_huge_pages(const std::vector<T>& array) {
#if defined(MADV_HUGEPAGE)
  constexpr std::uintptr_t kHugePage = std::uintptr_t{2} << 20;
  const auto begin = reinterpret_cast<std::uintptr_t>(array.data());
  const std::uintptr_t end = begin + array.capacity() * sizeof(T);
  const std::uintptr_t first = (begin + kHugePage - 1) & ~(kHugePage - 1);
  if (end > first + kHugePage) {
    madvise(reinterpret_cast<void*>(first), (end - first) & ~(kHugePage - 1), MADV_HUGEPAGE);
  }
#else
  (void)array;
#endif
}

Error out_of_memory(std::string_view what) {
  return Error{ErrorCode::TooLarge, "mesh welder: not enough memory for " + std::string(what)};
}

}  // namespace

Result<MeshWelder> MeshWelder::create(const MeshWelderOptions& options) {
  const double t = options.tolerance_mm;
  if (!(t == 0.0 || (t >= 1e-9 && t <= 1e3))) {
    return Error{ErrorCode::InvalidArgument,
                 "weld tolerance " + std::to_string(t) + " mm must be 0 (exact) or in [1e-9, 1000] mm"};
  }
  if (options.max_vertex_count > kMaxWeldedVertices) {
    return Error{ErrorCode::InvalidArgument, "max_vertex_count above 4294967294"};
  }
  MeshWelder welder(options);
  GRAIN_TRY(welder.ensure_table());
  return welder;
}

std::uint64_t MeshWelder::hash_of(Vec3f p) const {
  if (options_.tolerance_mm == 0.0) {
    const std::uint64_t xy = (std::uint64_t{canonical_bits(p.x)} << 32) | canonical_bits(p.y);
    return mix64(mix64(xy) ^ canonical_bits(p.z));
  }
  const double t = options_.tolerance_mm;
  const std::uint64_t hx = std::bit_cast<std::uint64_t>(snapped(p.x, t));
  const std::uint64_t hy = std::bit_cast<std::uint64_t>(snapped(p.y, t));
  const std::uint64_t hz = std::bit_cast<std::uint64_t>(snapped(p.z, t));
  return mix64(mix64(mix64(hx) ^ hy) ^ hz);
}

bool MeshWelder::same_key(Vec3f a, Vec3f b) const {
  if (options_.tolerance_mm == 0.0) return a.x == b.x && a.y == b.y && a.z == b.z;  // +0 == -0, no NaN here
  const double t = options_.tolerance_mm;
  return snapped(a.x, t) == snapped(b.x, t) && snapped(a.y, t) == snapped(b.y, t) &&
         snapped(a.z, t) == snapped(b.z, t);
}

Status MeshWelder::grow_table() {
  std::vector<std::uint32_t> bigger;
  try {
    bigger.reserve(slots_.size() * 2);
    advise_huge_pages(bigger);  // before the pages are first touched
    bigger.assign(slots_.size() * 2, kEmptySlot);
  } catch (const std::bad_alloc&) {
    return out_of_memory("the hash table");
  }
  const std::uint64_t mask = bigger.size() - 1;
  for (std::uint32_t id = 0; id < positions_.size(); ++id) {
    std::uint64_t slot = hash_of(positions_[id]) & mask;
    while (bigger[slot] != kEmptySlot) slot = (slot + 1) & mask;
    bigger[slot] = id;
  }
  slots_.swap(bigger);
  return {};
}

Result<std::uint32_t> MeshWelder::vertex_for(Vec3f p, std::uint64_t hash) {
  GRAIN_ASSERT(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z));
  const std::uint64_t mask = slots_.size() - 1;
  std::uint64_t slot = hash & mask;
  while (slots_[slot] != kEmptySlot) {
    if (same_key(positions_[slots_[slot]], p)) return slots_[slot];
    slot = (slot + 1) & mask;
  }
  if (positions_.size() >= options_.max_vertex_count) {
    return Error{ErrorCode::TooLarge, "mesh welder: more than " + std::to_string(options_.max_vertex_count) +
                                          " distinct vertices"};
  }
  const auto id = static_cast<std::uint32_t>(positions_.size());
  if (positions_.size() == positions_.capacity()) {
    positions_.reserve(2 * positions_.size() + 1024);
    advise_huge_pages(positions_);
  }
  positions_.push_back(p);
  // Keep the load at or below 0.7; after growing, the free slot for p has to be found again.
  if (10 * (positions_.size()) > 7 * slots_.size()) {
    GRAIN_TRY(grow_table());
  } else {
    slots_[slot] = id;
  }
  return id;
}

Status MeshWelder::ensure_table() {
  if (!slots_.empty()) return {};
  try {
    slots_.assign(kInitialSlots, kEmptySlot);
  } catch (const std::bad_alloc&) {
    return out_of_memory("the hash table");
  }
  return {};
}

Status MeshWelder::reserve(std::uint64_t triangle_count) {
  if (!failure_.ok()) return failure_;
  GRAIN_TRY(ensure_table());
  try {
    triangles_.reserve(triangle_count);
    positions_.reserve(triangle_count / 2 + 3);
    advise_huge_pages(positions_);
  } catch (const std::bad_alloc&) {
    return out_of_memory(std::to_string(triangle_count) + " triangles");
  } catch (const std::length_error&) {
    return out_of_memory(std::to_string(triangle_count) + " triangles");
  }
  while (10 * (triangle_count / 2 + 3) > 7 * slots_.size()) {
    if (slots_.size() >= (std::size_t{1} << 34)) break;  // past 2^32 vertices the welder refuses anyway
    GRAIN_TRY(grow_table());
  }
  return {};
}

Status MeshWelder::add(std::span<const Triangle> triangles) {
  if (!failure_.ok()) return failure_;
  GRAIN_TRY(ensure_table());
  // Lookups are random accesses into two arrays far larger than the caches once meshes are big. Hashing a batch
  // of corners first and prefetching their slots, then the positions those slots name, overlaps those misses
  // (measured about 20 % faster at 0.7 M vertices); prefetches are hints only, the probing below decides.
  constexpr std::size_t kBatchTriangles = 128;
  std::array<std::uint64_t, 3 * kBatchTriangles> hashes;
  try {
    for (std::size_t start = 0; start < triangles.size(); start += kBatchTriangles) {
      const std::size_t count = std::min(kBatchTriangles, triangles.size() - start);
      const std::uint64_t mask = slots_.size() - 1;
      for (std::size_t k = 0; k < 3 * count; ++k) {
        hashes[k] = hash_of(triangles[start + k / 3].v[k % 3]);
        __builtin_prefetch(&slots_[hashes[k] & mask]);
      }
      for (std::size_t k = 0; k < 3 * count; ++k) {
        const std::uint32_t id = slots_[hashes[k] & mask];
        if (id != kEmptySlot) __builtin_prefetch(&positions_[id]);
      }
      for (std::size_t t = 0; t < count; ++t) {
        TriangleIds ids{};
        for (int c = 0; c < 3; ++c) {
          Result<std::uint32_t> id = vertex_for(triangles[start + t].v[c], hashes[3 * t + c]);
          if (!id.ok()) {
            failure_ = id.error();
            return failure_;
          }
          ids[c] = id.value();
        }
        triangles_.push_back(ids);
      }
    }
  } catch (const std::bad_alloc&) {
    failure_ = out_of_memory("the welded mesh");
    return failure_;
  }
  return {};
}

std::uint64_t MeshWelder::memory_bytes() const {
  return positions_.capacity() * sizeof(Vec3f) + triangles_.capacity() * sizeof(TriangleIds) +
         slots_.capacity() * sizeof(std::uint32_t);
}

WeldedMesh MeshWelder::release() {
  WeldedMesh mesh{std::move(positions_), std::move(triangles_)};
  positions_ = {};
  triangles_ = {};
  slots_ = {};  // freed now (the caller analyses the mesh next); add() makes a small table again
  return mesh;
}

}  // namespace grain
