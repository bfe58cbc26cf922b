// Binary STL reader: 80-byte header, uint32 count, 50-byte facets decoded straight from the source window.
#include <algorithm>

#include "mesh_reader_impl.hpp"

namespace grain::io::detail {

namespace {

constexpr std::size_t kHeaderBytes = 84;
constexpr std::size_t kFacetBytes = 50;
constexpr std::size_t kNormalBytes = 12;
static_assert(sizeof(Triangle) == 36, "Triangle must be nine packed floats");

class StlBinaryReader final : public StickyMeshReader {
 public:
  StlBinaryReader(std::unique_ptr<ByteSource> source, std::uint32_t declared, const MeshReadOptions& options)
      : StickyMeshReader(MeshFormat::StlBinary, source->name()),
        source_(std::move(source)),
        declared_(declared),
        scale_(millimetres_per(options.unit)),
        drop_nonfinite_(options.drop_nonfinite) {}

  std::optional<std::uint64_t> declared_triangles() const override { return declared_; }
  std::uint64_t bytes_consumed() const override { return source_->position(); }

 protected:
  Result<std::size_t> read_chunk(std::span<Triangle> out) override {
    std::size_t filled = 0;
    while (filled < out.size() && next_facet_ < declared_) {
      auto window = source_->window(kFacetBytes);
      if (!window.ok()) return window.error();
      const std::uint64_t in_window = window.value().size() / kFacetBytes;
      const std::size_t n = static_cast<std::size_t>(
          std::min<std::uint64_t>({out.size() - filled, declared_ - next_facet_, in_window}));
      auto decoded = decode(window.value().data(), n, out.subspan(filled));
      if (!decoded.ok()) return decoded;
      filled += decoded.value();
      source_->advance(n * kFacetBytes);
      next_facet_ += n;
    }
    return filled;
  }

 private:
  // Decodes n facets into out; returns how many triangles were kept (fewer when non-finite ones are dropped).
  Result<std::size_t> decode(const std::byte* facets, std::size_t n, std::span<Triangle> out) {
    std::size_t kept = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const std::byte* corners = facets + i * kFacetBytes + kNormalBytes;
      Triangle& t = out[kept];
      load_corners(corners, t);
      const int bad = first_nonfinite(t);
      if (bad < 0) {
        ++kept;
        continue;
      }
      if (!drop_nonfinite_) {
        const std::uint64_t offset = source_->position() + i * kFacetBytes + kNormalBytes + 4u * unsigned(bad);
        return malformed_at_byte(source_->name(), offset,
                                 "facet " + std::to_string(next_facet_ + i) + " has a non-finite coordinate" +
                                     std::string(kNonfiniteHint));
      }
      ++stats_.nonfinite_dropped;
    }
    return kept;
  }

  void load_corners(const std::byte* corners, Triangle& t) const {
    if (scale_ == 1.0 && std::endian::native == std::endian::little) {
      std::memcpy(static_cast<void*>(&t), corners, sizeof(Triangle));
      return;
    }
    for (std::size_t c = 0; c < 9; ++c) {
      const float value = load_le<float>(corners + 4 * c);
      t.v[c / 3][static_cast<int>(c % 3)] = to_float(static_cast<double>(value) * scale_);
    }
  }

  std::unique_ptr<ByteSource> source_;
  std::uint64_t declared_;
  std::uint64_t next_facet_ = 0;
  double scale_;
  bool drop_nonfinite_;
};

}  // namespace

ReaderResult make_stl_binary_reader(std::unique_ptr<ByteSource> source, const MeshReadOptions& options) {
  auto header = source->window(kHeaderBytes);
  if (!header.ok()) return header.error();
  if (header.value().size() < kHeaderBytes) {
    return malformed_at_byte(source->name(), header.value().size(), "binary STL shorter than its 84-byte header");
  }
  const auto declared = load_le<std::uint32_t>(header.value().data() + 80);
  GRAIN_ASSERT(kHeaderBytes + kFacetBytes * std::uint64_t{declared} == source->size());
  source->advance(kHeaderBytes);
  return std::unique_ptr<MeshReader>(new StlBinaryReader(std::move(source), declared, options));
}

}  // namespace grain::io::detail
