// What the format readers share: the sticky-error base class, coordinate conversion to mm, number parsing, and
// the factories open_mesh_reader dispatches to. Private to grain::io.
#pragma once

#include <bit>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <memory>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>

#include "byte_source.hpp"
#include "grain/io/mesh_reader.hpp"

namespace grain::io::detail {

/// The value with its bytes in reverse order.
template <class T>
inline T byte_swapped(T value) {
  std::byte bytes[sizeof(T)];
  std::memcpy(bytes, &value, sizeof(T));
  for (std::size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(bytes[i], bytes[sizeof(T) - 1 - i]);
  std::memcpy(&value, bytes, sizeof(T));
  return value;
}

/// `s` without its leading and trailing white space (group and body names).
inline std::string_view trimmed(std::string_view s) {
  const auto space = [](char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\v' || c == '\f'; };
  while (!s.empty() && space(s.front())) s.remove_prefix(1);
  while (!s.empty() && space(s.back())) s.remove_suffix(1);
  return s;
}

/// A MeshReader whose first error is kept and returned by every later read(); counts handed-out triangles.
class StickyMeshReader : public MeshReader {
 public:
  Result<std::size_t> read(std::span<Triangle> out) final {
    if (!status_.ok()) return status_.error();
    last_groups_.clear();
    if (out.empty()) return std::size_t{0};
    Result<std::size_t> n = read_chunk(out);
    if (!n.ok()) {
      status_ = n.status();
      return n;
    }
    stats_.triangles += n.value();
    return n;
  }

 protected:
  using MeshReader::MeshReader;
  /// Fills `out` (not empty): at least one triangle unless the input is exhausted.
  virtual Result<std::size_t> read_chunk(std::span<Triangle> out) = 0;

 private:
  Status status_;
};

/// Rounds a coordinate already scaled to mm to float once; out-of-range magnitudes become ±infinity (never UB).
inline float to_float(double mm) {
  constexpr double kMax = static_cast<double>(std::numeric_limits<float>::max());
  // Halfway between FLT_MAX and the next power of two: anything below rounds to FLT_MAX.
  constexpr double kOverflow = kMax + 0x1p103;
  if (!(std::fabs(mm) <= kMax)) {
    if (std::isnan(mm)) return std::numeric_limits<float>::quiet_NaN();
    if (std::fabs(mm) < kOverflow) return mm > 0 ? std::numeric_limits<float>::max() : -std::numeric_limits<float>::max();
    return mm > 0 ? std::numeric_limits<float>::infinity() : -std::numeric_limits<float>::infinity();
  }
  return static_cast<float>(mm);
}

/// Clinger's fast path: a plain decimal ([-+]digits[.digits][e[-+]digits]) with at most 19 digits whose value is
/// m·10^e with m < 2^53 and |e| <= 22 is exactly one IEEE multiplication or division of exact doubles, so it is
/// correctly rounded. Returns false for anything else (the caller then uses std::from_chars).
inline bool parse_simple_decimal(std::string_view token, double& out) {
  static constexpr double kPow10[23] = {1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,  1e8,  1e9,  1e10, 1e11,
                                        1e12, 1e13, 1e14, 1e15, 1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};
  const char* p = token.data();
  const char* end = p + token.size();
  bool negative = false;
  if (p < end && (*p == '-' || *p == '+')) negative = *p++ == '-';
  std::uint64_t mantissa = 0;
  int digits = 0;
  int exponent = 0;
  for (; p < end && *p >= '0' && *p <= '9'; ++p, ++digits) mantissa = mantissa * 10 + static_cast<unsigned>(*p - '0');
  if (p < end && *p == '.') {
    for (++p; p < end && *p >= '0' && *p <= '9'; ++p, ++digits, --exponent) {
      mantissa = mantissa * 10 + static_cast<unsigned>(*p - '0');
    }
  }
  if (digits == 0 || digits > 19) return false;
  if (p < end && (*p == 'e' || *p == 'E')) {
    ++p;
    bool negative_exponent = false;
    if (p < end && (*p == '-' || *p == '+')) negative_exponent = *p++ == '-';
    if (p == end) return false;
    int e = 0;
    for (; p < end && *p >= '0' && *p <= '9' && e < 10000; ++p) e = e * 10 + (*p - '0');
    exponent += negative_exponent ? -e : e;
  }
  if (p != end || mantissa >= (std::uint64_t{1} << 53) || exponent < -22 || exponent > 22) return false;
  const double m = static_cast<double>(mantissa);
  out = exponent >= 0 ? m * kPow10[exponent] : m / kPow10[-exponent];
  if (negative) out = -out;
  return true;
}

/// Parses a whole token as a decimal number (a leading '+' allowed; "inf"/"nan" parse as non-finite).
inline bool parse_double(std::string_view token, double& out) {
  if (parse_simple_decimal(token, out)) return true;
  if (token.size() > 1 && token[0] == '+' && token[1] != '-' && token[1] != '+') token.remove_prefix(1);
  const char* last = token.data() + token.size();
  const auto [end, ec] = std::from_chars(token.data(), last, out);
  if (ec == std::errc::result_out_of_range && end == last) {
    // Overflow or underflow of double: keep the sign, infinity or zero.
    const bool negative = !token.empty() && token[0] == '-';
    const std::size_t e = token.find_first_of("eE");
    const bool tiny = e != std::string_view::npos && e + 1 < token.size() && token[e + 1] == '-';
    out = tiny ? 0.0 : std::numeric_limits<double>::infinity();
    if (negative) out = -out;
    return true;
  }
  return ec == std::errc() && end == last;
}

/// Parses a coordinate token and converts it to mm as float: directly as float when no scaling is needed (one
/// correct rounding), otherwise in double, scaled, then rounded once.
inline bool parse_coordinate(std::string_view token, double mm_per_unit, float& out) {
  if (mm_per_unit == 1.0) {
    // The correctly rounded double rounds to the correctly rounded float unless it lies exactly halfway between
    // two floats (the 29 bits below float precision are 1000...0); then float parsing decides.
    double fast = 0;
    if (parse_simple_decimal(token, fast) &&
        (fast == 0 || (std::bit_cast<std::uint64_t>(fast) & 0x1FFFFFFFu) != 0x10000000u)) {
      out = static_cast<float>(fast);
      return true;
    }
    std::string_view t = token;
    if (t.size() > 1 && t[0] == '+' && t[1] != '-' && t[1] != '+') t.remove_prefix(1);
    const char* last = t.data() + t.size();
    const auto [end, ec] = std::from_chars(t.data(), last, out);
    if (ec == std::errc() && end == last) return true;
    if (ec != std::errc::result_out_of_range || end != last) return false;
  }
  double value = 0;
  if (!parse_double(token, value)) return false;
  out = to_float(value * mm_per_unit);
  return true;
}

/// Parses a whole token as a decimal integer (a leading '+' allowed).
inline bool parse_integer(std::string_view token, std::int64_t& out) {
  if (token.size() > 1 && token[0] == '+' && token[1] != '-') token.remove_prefix(1);
  const char* last = token.data() + token.size();
  const auto [end, ec] = std::from_chars(token.data(), last, out);
  return ec == std::errc() && end == last;
}

/// Loads a little-endian (or, with swap, big-endian) integer or float from unaligned bytes.
template <class T>
inline T load_le(const std::byte* p) {
  static_assert(std::is_trivially_copyable_v<T>);
  T value;
  std::memcpy(&value, p, sizeof(T));
  if constexpr (std::endian::native == std::endian::big) value = byte_swapped(value);
  return value;
}

/// True when the float is NaN or infinite (bit test: fast, and exact under -ffast-math too).
inline bool is_nonfinite(float value) {
  return (std::bit_cast<std::uint32_t>(value) & 0x7f800000u) == 0x7f800000u;
}

/// Index (0-8) of the first non-finite coordinate of t, or -1.
inline int first_nonfinite(const Triangle& t) {
  for (int i = 0; i < 9; ++i) {
    if (is_nonfinite(t.v[static_cast<std::size_t>(i / 3)][i % 3])) return i;
  }
  return -1;
}

/// Added to non-finite errors so the user knows the way out.
inline constexpr std::string_view kNonfiniteHint = " (drop_nonfinite would drop the triangle instead)";

using ReaderResult = Result<std::unique_ptr<MeshReader>>;

/// The binary STL reader; the caller has checked 84 + 50·n == size.
ReaderResult make_stl_binary_reader(std::unique_ptr<ByteSource> source, const MeshReadOptions& options);
/// The ASCII STL reader; `not_binary_note` (may be empty) is appended to its errors to say why binary was ruled out.
ReaderResult make_stl_ascii_reader(std::unique_ptr<ByteSource> source, const MeshReadOptions& options,
                                   std::string not_binary_note);
/// The PLY reader (all three encodings); parses the header before returning.
ReaderResult make_ply_reader(std::unique_ptr<ByteSource> source, const MeshReadOptions& options);
/// The OBJ reader.
ReaderResult make_obj_reader(std::unique_ptr<ByteSource> source, const MeshReadOptions& options);
/// The reader of a body list file (mesh_reader.hpp).
Result<std::unique_ptr<MeshReader>> open_body_list_reader(const std::filesystem::path& path,
                                                          const MeshReadOptions& options);

}  // namespace grain::io::detail
