// The two ways a PLY body is decoded: binary values from the ByteSource window (either byte order) and ASCII
// tokens from a TextScanner, behind one interface so ply_reader.cpp has one parser. Private to grain::io.
#pragma once

#include <algorithm>
#include <cstdint>
#include <string>

#include "mesh_reader_impl.hpp"
#include "ply_header.hpp"
#include "text_scanner.hpp"

namespace grain::io::detail {

/// Binary PLY values. `Describe` callables give the context of an error ("face 12") and run only on failure.
template <bool kSwap>
class PlyBinaryDecoder {
 public:
  static constexpr bool kBinary = true;
  explicit PlyBinaryDecoder(ByteSource& source) : source_(source), window_offset_(source.position()) {}

  void begin_record() {}
  Status end_record() { return {}; }

  template <class Describe>
  Status read_number(PlyType type, double& value, const Describe& describe) {
    GRAIN_TRY(ensure(ply_type_bytes(type), describe));
    value = decode(type);
    return {};
  }

  template <class Describe>
  Status read_integer(PlyType type, std::int64_t& value, const Describe& describe) {
    GRAIN_TRY(ensure(ply_type_bytes(type), describe));
    value = decode_integer(type);
    return {};
  }

  /// A coordinate converted to mm in double and rounded to float once.
  template <class Describe>
  Status read_coordinate(PlyType type, double mm_per_unit, float& value, const Describe& describe) {
    double raw = 0;
    GRAIN_TRY(read_number(type, raw, describe));
    value = to_float(raw * mm_per_unit);
    return {};
  }

  template <class Describe>
  Status skip_value(PlyType type, const Describe& describe) {
    return skip_bytes(ply_type_bytes(type), describe);
  }

  template <class Describe>
  Status skip_list_items(std::uint64_t n, PlyType type, const Describe& describe) {
    return skip_bytes(n * ply_type_bytes(type), describe);
  }

  /// Skips `count` records of a list-free element at once.
  template <class Describe>
  Status skip_fixed_records(std::uint64_t count, std::uint64_t record_bytes, const Describe& describe) {
    return skip_bytes(count * record_bytes, describe);
  }

  template <class Describe>
  Status skip_bytes(std::uint64_t n, const Describe& describe) {
    while (n > 0) {
      GRAIN_TRY(ensure(1, describe));
      const std::size_t step = static_cast<std::size_t>(std::min<std::uint64_t>(n, end_ - p_));
      p_ += step;
      n -= step;
    }
    return {};
  }

  /// An error at the start of the last value read: "FILE: byte N: reason".
  Error error(const std::string& reason) const { return malformed_at_byte(source_.name(), last_value_, reason); }

  Status finish() {
    sync();
    if (source_.remaining() == 0) return {};
    return malformed_at_byte(source_.name(), source_.position(),
                             std::to_string(source_.remaining()) + " bytes after the last element");
  }

  /// Offset in the file of the next byte to decode.
  std::uint64_t position() const { return window_offset_ + static_cast<std::uint64_t>(p_ - begin_); }

 private:
  void sync() {
    source_.advance(static_cast<std::size_t>(p_ - begin_));
    begin_ = p_;
    window_offset_ = source_.position();  // position() stays right after a sync
  }

  template <class Describe>
  Status ensure(std::size_t n, const Describe& describe) {
    last_value_ = position();
    if (static_cast<std::size_t>(end_ - p_) >= n) return {};
    sync();
    auto window = source_.window(n);
    if (!window.ok()) return window.error();
    window_offset_ = source_.position();
    begin_ = p_ = window.value().data();
    end_ = p_ + window.value().size();
    if (window.value().size() >= n) return {};
    return malformed_at_byte(source_.name(), source_.size(), "the file ends inside " + describe());
  }

  template <class T>
  T take() {
    T value = load_le<T>(p_);
    if constexpr (kSwap) value = byte_swapped(value);
    p_ += sizeof(T);
    return value;
  }

  double decode(PlyType type) {
    switch (type) {
      case PlyType::Float32: return take<float>();
      case PlyType::Float64: return take<double>();
      default: return static_cast<double>(decode_integer(type));
    }
  }

  std::int64_t decode_integer(PlyType type) {
    switch (type) {
      case PlyType::Int8: return take<std::int8_t>();
      case PlyType::UInt8: return take<std::uint8_t>();
      case PlyType::Int16: return take<std::int16_t>();
      case PlyType::UInt16: return take<std::uint16_t>();
      case PlyType::Int32: return take<std::int32_t>();
      case PlyType::UInt32: return take<std::uint32_t>();
      case PlyType::Float32:  // not reached: integer types are checked at the header
      case PlyType::Float64: p_ += ply_type_bytes(type); return 0;
    }
    return 0;
  }

  ByteSource& source_;
  const std::byte* begin_ = nullptr;
  const std::byte* p_ = nullptr;
  const std::byte* end_ = nullptr;
  std::uint64_t window_offset_ = 0;
  std::uint64_t last_value_ = 0;
};

/// ASCII PLY values: one record per line, values separated by spaces; blank lines between records are allowed.
class PlyAsciiDecoder {
 public:
  static constexpr bool kBinary = false;
  explicit PlyAsciiDecoder(TextScanner& scanner) : scanner_(scanner) {}

  /// Offset in the file of the next byte to scan.
  std::uint64_t position() const { return scanner_.position(); }

  void begin_record() { at_record_start_ = true; }

  Status end_record() {
    const std::string_view extra = scanner_.next_token_on_line();
    if (scanner_.failed()) return scanner_.status();
    if (!extra.empty()) {
      return error("more values on the line than the element declares (" + shown_token(extra) + ")");
    }
    scanner_.skip_line();
    return {};
  }

  template <class Describe>
  Status read_number(PlyType type, double& value, const Describe& describe) {
    const std::string_view token = next(describe);
    if (scanner_.failed()) return scanner_.status();
    if (token.empty()) return error("the line ends before " + describe());
    if (is_integer(type)) {
      std::int64_t integer = 0;
      if (!parse_integer(token, integer)) {
        return error("malformed integer " + shown_token(token) + " in " + describe());
      }
      value = static_cast<double>(integer);
    } else if (!parse_double(token, value)) {
      return error("malformed number " + shown_token(token) + " in " + describe());
    }
    return {};
  }

  /// A coordinate as float mm straight from its text (one rounding).
  template <class Describe>
  Status read_coordinate(PlyType /*type*/, double mm_per_unit, float& value, const Describe& describe) {
    const std::string_view token = next(describe);
    if (scanner_.failed()) return scanner_.status();
    if (token.empty()) return error("the line ends before " + describe());
    if (!parse_coordinate(token, mm_per_unit, value)) {
      return error("malformed number " + shown_token(token) + " in " + describe());
    }
    return {};
  }

  template <class Describe>
  Status read_integer(PlyType /*type*/, std::int64_t& value, const Describe& describe) {
    const std::string_view token = next(describe);
    if (scanner_.failed()) return scanner_.status();
    if (token.empty()) return error("the line ends before " + describe());
    if (!parse_integer(token, value)) return error("malformed integer " + shown_token(token) + " in " + describe());
    return {};
  }

  template <class Describe>
  Status skip_value(PlyType type, const Describe& describe) {
    double ignored = 0;
    return read_number(type, ignored, describe);
  }

  template <class Describe>
  Status skip_list_items(std::uint64_t n, PlyType type, const Describe& describe) {
    for (std::uint64_t i = 0; i < n; ++i) GRAIN_TRY(skip_value(type, describe));
    return {};
  }

  template <class Describe>
  Status skip_fixed_records(std::uint64_t, std::uint64_t, const Describe&) {
    GRAIN_ASSERT(false);  // ASCII records are skipped value by value
    return {};
  }

  /// An error on the line of the last token read: "FILE: line N: reason".
  Error error(const std::string& reason) const {
    return malformed_at_line(scanner_.source_name(), scanner_.line(), reason);
  }

  Status finish() {
    if (scanner_.at_end()) return scanner_.status();
    return error("unexpected " + shown_token(scanner_.next_token()) + " after the last element");
  }

 private:
  template <class Describe>
  std::string_view next(const Describe& /*describe*/) {
    if (at_record_start_) {
      at_record_start_ = false;
      return scanner_.next_token();
    }
    return scanner_.next_token_on_line();
  }

  TextScanner& scanner_;
  bool at_record_start_ = true;
};

}  // namespace grain::io::detail
