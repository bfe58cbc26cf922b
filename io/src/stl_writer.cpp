// Binary STL writer: facets encoded into a large buffer handed to AtomicFile in one piece, count patched at the end.
#include "grain/io/stl_writer.hpp"

#include <cstring>
#include <string_view>

namespace grain::io {

namespace {

constexpr std::size_t kHeaderBytes = 80;
constexpr std::size_t kFacetBytes = 50;
constexpr std::size_t kBufferFacets = 32768;  // 1.6 MB: above AtomicFile's buffer, so writes go straight through
constexpr std::string_view kHeaderText = "grain binary STL";

void put_float(std::byte* p, float value) {
  static_assert(std::endian::native == std::endian::little, "the STL writer assumes a little-endian machine");
  std::memcpy(p, &value, 4);
}

void encode_facet(const Triangle& t, std::byte* p) {
  const Vec3f normal = vec_cast<float>(triangle_normal(t));
  for (int axis = 0; axis < 3; ++axis) put_float(p + 4 * axis, normal[axis]);
  std::memcpy(p + 12, t.v.data(), 36);
  p[48] = std::byte{0};
  p[49] = std::byte{0};
}

}  // namespace

StlWriter::StlWriter(AtomicFile file) : file_(std::move(file)), buffer_(kBufferFacets * kFacetBytes) {}

Result<StlWriter> StlWriter::create(const std::filesystem::path& path) {
  auto file = AtomicFile::create(path);
  if (!file.ok()) return file.error();
  std::byte header[kHeaderBytes + 4];
  std::memset(header, ' ', kHeaderBytes);
  std::memcpy(header, kHeaderText.data(), kHeaderText.size());
  std::memset(header + kHeaderBytes, 0, 4);
  GRAIN_TRY(file.value().write(std::span<const std::byte>(header, sizeof header)));
  return StlWriter(std::move(file.value()));
}

Status StlWriter::flush() {
  if (used_ == 0) return {};
  status_ = file_.write(std::span<const std::byte>(buffer_.data(), used_));
  used_ = 0;
  return status_;
}

Status StlWriter::write(std::span<const Triangle> triangles) {
  if (!status_.ok()) return status_;
  if (finished_) return status_ = error_in(ErrorCode::Internal, path().string(), "write after finish()");
  if (triangles.size() > kMaxTriangles - count_) {
    return status_ = error_in(ErrorCode::TooLarge, path().string(),
                              "a binary STL holds at most 4294967295 triangles");
  }
  for (const Triangle& t : triangles) {
    if (used_ == buffer_.size()) GRAIN_TRY(flush());
    encode_facet(t, buffer_.data() + used_);
    used_ += kFacetBytes;
  }
  count_ += triangles.size();
  return {};
}

Status StlWriter::finish() {
  if (!status_.ok()) return status_;
  if (finished_) return status_ = error_in(ErrorCode::Internal, path().string(), "finish() called twice");
  finished_ = true;
  GRAIN_TRY(flush());
  const auto count = static_cast<std::uint32_t>(count_);
  std::byte bytes[4];
  std::memcpy(bytes, &count, 4);
  status_ = file_.write_at(kHeaderBytes, bytes);
  if (!status_.ok()) return status_;
  return status_ = file_.commit();
}

}  // namespace grain::io
