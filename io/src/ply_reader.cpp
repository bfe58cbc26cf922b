// PLY reader: vertex positions kept in memory, then faces (fan-triangulated) and triangle strips streamed record by
// record; unknown elements and properties skipped. One parser over the ASCII and binary decoders.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "mesh_reader_impl.hpp"
#include "ply_decoders.hpp"
#include "ply_header.hpp"

namespace grain::io::detail {

namespace {

template <class Decoder>
class PlyReader final : public StickyMeshReader {
 public:
  PlyReader(MeshFormat format, std::unique_ptr<ByteSource> source, std::unique_ptr<TextScanner> scanner,
            PlyHeader header, PlyLayout layout, const MeshReadOptions& options)
      : StickyMeshReader(format, source->name()),
        source_(std::move(source)),
        scanner_(std::move(scanner)),
        decoder_(make_decoder()),
        header_(std::move(header)),
        layout_(std::move(layout)),
        scale_(millimetres_per(options.unit)),
        drop_nonfinite_(options.drop_nonfinite),
        grouped_(layout_.grouped()) {
    stats_.vertices = layout_.vertex_count;
  }

  std::optional<std::uint64_t> declared_triangles() const override { return std::nullopt; }
  std::uint64_t bytes_consumed() const override { return decoder_.position(); }

 protected:
  Result<std::size_t> read_chunk(std::span<Triangle> out) override {
    std::size_t filled = 0;
    flush_pending(out, filled);
    while (filled < out.size()) {
      if (element_ == header_.elements.size()) {
        if (!finished_) GRAIN_TRY(decoder_.finish());
        finished_ = true;
        return filled;
      }
      const PlyElement& element = header_.elements[element_];
      if (record_ == element.count) {
        ++element_;
        record_ = 0;
        continue;
      }
      switch (layout_.roles[element_]) {
        case PlyRole::Vertex: GRAIN_TRY(read_vertices(element)); break;
        case PlyRole::Skipped: GRAIN_TRY(skip_records(element)); break;
        case PlyRole::Face:
        case PlyRole::Tristrips: GRAIN_TRY(read_index_records(element, out, filled)); break;
      }
    }
    return filled;
  }

 private:
  Decoder make_decoder() {
    if constexpr (Decoder::kBinary) {
      return Decoder(*source_);
    } else {
      return Decoder(*scanner_);
    }
  }

  auto describe(const PlyElement& element, const PlyProperty& property) const {
    return [this, &element, &property] {
      return element.name + " " + std::to_string(record_) + " (property " + shown_token(property.name) + ")";
    };
  }

  Status skip_property(const PlyElement& element, const PlyProperty& property) {
    const auto where = describe(element, property);
    if (!property.is_list) return decoder_.skip_value(property.type, where);
    std::int64_t n = 0;
    GRAIN_TRY(decoder_.read_integer(property.count_type, n, where));
    if (n < 0) return decoder_.error(where() + " has a negative list count " + std::to_string(n));
    return decoder_.skip_list_items(static_cast<std::uint64_t>(n), property.type, where);
  }

  Status skip_records(const PlyElement& element) {
    if (Decoder::kBinary && element.is_fixed_size()) {
      const auto where = [&element] { return "element " + shown_token(element.name); };
      GRAIN_TRY(decoder_.skip_fixed_records(element.count - record_, element.min_binary_bytes(), where));
      record_ = element.count;
      return {};
    }
    for (; record_ < element.count; ++record_) {
      decoder_.begin_record();
      for (const PlyProperty& property : element.properties) GRAIN_TRY(skip_property(element, property));
      GRAIN_TRY(decoder_.end_record());
    }
    return {};
  }

  Status read_vertex(const PlyElement& element, Vec3f& position) {
    decoder_.begin_record();
    for (std::size_t i = 0; i < element.properties.size(); ++i) {
      const PlyProperty& property = element.properties[i];
      const int axis = i == layout_.xyz[0] ? 0 : i == layout_.xyz[1] ? 1 : i == layout_.xyz[2] ? 2 : -1;
      if (axis < 0) {
        GRAIN_TRY(skip_property(element, property));
        continue;
      }
      GRAIN_TRY(decoder_.read_coordinate(property.type, scale_, position[axis], describe(element, property)));
      if (is_nonfinite(position[axis]) && !drop_nonfinite_) {
        return decoder_.error("vertex " + std::to_string(record_) + " has a non-finite coordinate" +
                              std::string(kNonfiniteHint));
      }
    }
    return decoder_.end_record();
  }

  Status read_vertices(const PlyElement& element) {
    positions_.reserve(static_cast<std::size_t>(element.count));  // the count was checked against the file size
    for (; record_ < element.count; ++record_) {
      Vec3f position;
      GRAIN_TRY(read_vertex(element, position));
      positions_.push_back(position);
    }
    return {};
  }

  // Reads face or strip records until the element ends or `out` is full, resuming inside a list if need be.
  Status read_index_records(const PlyElement& element, std::span<Triangle> out, std::size_t& filled) {
    const std::size_t index_property = layout_.index_property[element_];
    const std::vector<std::size_t>& group = layout_.group_properties[element_];
    while (record_ < element.count) {
      if (filled == out.size()) return {};
      if (!record_open_) {
        decoder_.begin_record();
        record_open_ = true;
        group_values_ = {0, 0, 0};
      }
      for (; property_ < element.properties.size(); ++property_) {
        const PlyProperty& property = element.properties[property_];
        const auto g = std::find(group.begin(), group.end(), property_);
        if (g != group.end()) {
          GRAIN_TRY(decoder_.read_number(property.type, group_values_[g - group.begin()], describe(element, property)));
          continue;
        }
        if (property_ != index_property) {
          GRAIN_TRY(skip_property(element, property));
          continue;
        }
        if (!in_list_) GRAIN_TRY(begin_list(element, property));
        while (list_remaining_ > 0) {
          if (!grouped_ && filled == out.size()) return {};
          GRAIN_TRY(read_corner(element, property, out, filled));
        }
        in_list_ = false;
        if (layout_.roles[element_] == PlyRole::Face && list_size_ > 3) ++stats_.polygons_triangulated;
      }
      GRAIN_TRY(decoder_.end_record());
      record_open_ = false;
      property_ = 0;
      ++record_;
      if (grouped_) {
        pending_groups_.resize(pending_.size(), group_id(group_name(element, group)));
        flush_pending(out, filled);
      }
    }
    return {};
  }

  // A face's group name: its `group` value in decimal, or its colour as #rrggbb (float components in [0, 1]
  // scaled to 255); "" for an element without them.
  std::string group_name(const PlyElement& element, const std::vector<std::size_t>& group) const {
    char text[32];
    if (group.size() == 1) {
      std::snprintf(text, sizeof text, "%.17g", group_values_[0]);
      return text;
    }
    if (group.size() != 3) return "";
    int c[3];
    for (int k = 0; k < 3; ++k) {
      const PlyType type = element.properties[group[k]].type;
      const bool unit = type == PlyType::Float32 || type == PlyType::Float64;
      const double v = unit ? group_values_[k] * 255.0 : group_values_[k];
      c[k] = static_cast<int>(std::lround(std::clamp(std::isfinite(v) ? v : 0.0, 0.0, 255.0)));
    }
    std::snprintf(text, sizeof text, "#%02x%02x%02x", c[0], c[1], c[2]);
    return text;
  }

  // Hands the finished faces' triangles out, with their groups, as far as `out` has room.
  void flush_pending(std::span<Triangle> out, std::size_t& filled) {
    while (pending_next_ < pending_groups_.size() && filled < out.size()) {
      out[filled++] = pending_[pending_next_];
      last_groups_.push_back(pending_groups_[pending_next_]);
      ++pending_next_;
    }
    if (pending_next_ == pending_groups_.size()) {
      pending_.erase(pending_.begin(), pending_.begin() + static_cast<std::ptrdiff_t>(pending_next_));
      pending_groups_.clear();
      pending_next_ = 0;
    }
  }

  Status begin_list(const PlyElement& element, const PlyProperty& property) {
    std::int64_t n = 0;
    GRAIN_TRY(decoder_.read_integer(property.count_type, n, describe(element, property)));
    if (n < 0) return decoder_.error(element.name + " " + std::to_string(record_) + " has a negative vertex count");
    if (layout_.roles[element_] == PlyRole::Face && n < 3) {
      return decoder_.error("face " + std::to_string(record_) + " has " + std::to_string(n) +
                            " vertex indices; a face needs at least 3");
    }
    list_size_ = list_remaining_ = static_cast<std::uint64_t>(n);
    corners_ = 0;
    in_list_ = true;
    return {};
  }

  Status read_corner(const PlyElement& element, const PlyProperty& property, std::span<Triangle> out,
                     std::size_t& filled) {
    std::int64_t index = 0;
    GRAIN_TRY(decoder_.read_integer(property.type, index, describe(element, property)));
    --list_remaining_;
    const bool strips = layout_.roles[element_] == PlyRole::Tristrips;
    if (strips && index == -1) {
      corners_ = 0;  // restart the strip
      return {};
    }
    if (index < 0 || static_cast<std::uint64_t>(index) >= positions_.size()) {
      return decoder_.error(element.name + " " + std::to_string(record_) + ": vertex index " +
                            std::to_string(index) + " out of range (the file has " +
                            std::to_string(positions_.size()) + " vertices)");
    }
    const auto v = static_cast<std::size_t>(index);
    if (strips) {
      add_strip_corner(v, out, filled);
    } else {
      add_fan_corner(v, out, filled);
    }
    return {};
  }

  // Polygon (a, b, c, d, ...) becomes (a, b, c), (a, c, d), ...
  void add_fan_corner(std::size_t v, std::span<Triangle> out, std::size_t& filled) {
    if (corners_ == 0) first_ = v;
    if (corners_ >= 2) emit(first_, previous_, v, out, filled);
    previous_ = v;
    ++corners_;
  }

  // Strip (a, b, c, d, ...) becomes (a, b, c), (c, b, d), ... : every other triangle flipped to keep the winding.
  // Triangles with a repeated corner only stitch strips together and are not emitted.
  void add_strip_corner(std::size_t v, std::span<Triangle> out, std::size_t& filled) {
    if (corners_ >= 2 && first_ != previous_ && previous_ != v && first_ != v) {
      if ((corners_ - 2) % 2 == 0) {
        emit(first_, previous_, v, out, filled);
      } else {
        emit(previous_, first_, v, out, filled);
      }
    }
    first_ = previous_;
    previous_ = v;
    ++corners_;
  }

  void emit(std::size_t a, std::size_t b, std::size_t c, std::span<Triangle> out, std::size_t& filled) {
    const Triangle t{{positions_[a], positions_[b], positions_[c]}};
    if (drop_nonfinite_ && first_nonfinite(t) >= 0) {
      ++stats_.nonfinite_dropped;
      return;
    }
    if (grouped_) {
      pending_.push_back(t);  // its group is known at the record's end
      return;
    }
    out[filled++] = t;
  }

  std::unique_ptr<ByteSource> source_;
  std::unique_ptr<TextScanner> scanner_;  // ASCII only
  Decoder decoder_;
  PlyHeader header_;
  PlyLayout layout_;
  double scale_;
  bool drop_nonfinite_;
  // With face groups (PlyLayout::grouped()), triangles wait here until their face's record ends; the ones before
  // pending_next_ were handed out, pending_groups_ covers the finished faces.
  bool grouped_;
  std::vector<Triangle> pending_;
  std::vector<std::uint32_t> pending_groups_;
  std::size_t pending_next_ = 0;
  std::array<double, 3> group_values_{0, 0, 0};
  std::vector<Vec3f> positions_;
  // Where the body stands: element, record, property within the record, list progress.
  std::size_t element_ = 0;
  std::uint64_t record_ = 0;
  std::size_t property_ = 0;
  bool record_open_ = false;
  bool in_list_ = false;
  bool finished_ = false;
  std::uint64_t list_size_ = 0;
  std::uint64_t list_remaining_ = 0;
  // Fan: first_ and previous_ corners; strip: the two previous corners. corners_ counts since the list (re)start.
  std::size_t first_ = 0;
  std::size_t previous_ = 0;
  std::uint64_t corners_ = 0;
};

template <class Decoder>
ReaderResult make(MeshFormat format, std::unique_ptr<ByteSource> source, std::unique_ptr<TextScanner> scanner,
                  PlyHeader header, PlyLayout layout, const MeshReadOptions& options) {
  return std::unique_ptr<MeshReader>(new PlyReader<Decoder>(format, std::move(source), std::move(scanner),
                                                            std::move(header), std::move(layout), options));
}

}  // namespace

ReaderResult make_ply_reader(std::unique_ptr<ByteSource> source, const MeshReadOptions& options) {
  auto scanner = std::make_unique<TextScanner>(*source, false);
  auto header = parse_ply_header(*scanner, source->name());
  if (!header.ok()) return header.error();
  auto layout = plan_ply_layout(header.value(), source->name(), source->size() - scanner->position());
  if (!layout.ok()) return layout.error();
  const PlyEncoding encoding = header.value().encoding;
  if (encoding == PlyEncoding::Ascii) {
    return make<PlyAsciiDecoder>(MeshFormat::PlyAscii, std::move(source), std::move(scanner),
                                 std::move(header.value()), std::move(layout.value()), options);
  }
  scanner->release();
  scanner.reset();
  if (encoding == PlyEncoding::BinaryLittleEndian) {
    return make<PlyBinaryDecoder<false>>(MeshFormat::PlyBinaryLittleEndian, std::move(source), nullptr,
                                         std::move(header.value()), std::move(layout.value()), options);
  }
  return make<PlyBinaryDecoder<true>>(MeshFormat::PlyBinaryBigEndian, std::move(source), nullptr,
                                      std::move(header.value()), std::move(layout.value()), options);
}

}  // namespace grain::io::detail
