// X3P (ISO 25178-72, the openGPS XML format of surface metrology): a zip archive (libzip) holding main.xml
// (pugixml) and the points, in bindata/ or listed in the XML. Read as a height map: heights in mm normalised to
// [0, 1], the scan's true depth (its height range) and its lateral pitch kept in the info.
#include <md5.h>
#include <zip.h>

#include <pugixml.hpp>

#include <algorithm>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstring>
#include <deque>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "height_map_codecs.hpp"

namespace grain::io::detail {

namespace {

constexpr std::uint64_t kMaxXmlBytes = std::uint64_t{64} << 20;
constexpr const char* kMainXml = "main.xml";
constexpr const char* kChecksumFile = "md5checksum.hex";

struct ZipCloser {
  void operator()(zip_t* z) const { zip_discard(z); }
};
struct ZipFileCloser {
  void operator()(zip_file_t* f) const { zip_fclose(f); }
};
using Zip = std::unique_ptr<zip_t, ZipCloser>;

// Where in the archive an entry's local header starts (for messages): the first "PK\3\4" whose name is `entry`.
std::optional<std::size_t> entry_offset(std::span<const std::byte> bytes, std::string_view entry) {
  const auto* data = reinterpret_cast<const char*>(bytes.data());
  for (std::size_t at = 0; at + 30 + entry.size() <= bytes.size(); ++at) {
    if (std::memcmp(data + at, "PK\x03\x04", 4) != 0) continue;
    const std::size_t length = static_cast<unsigned char>(data[at + 26]) | static_cast<unsigned char>(data[at + 27]) << 8;
    if (length == entry.size() && std::memcmp(data + at + 30, entry.data(), entry.size()) == 0) return at;
  }
  return std::nullopt;
}

std::string md5_hex(std::string_view bytes) {
  MD5_CTX ctx;
  MD5Init(&ctx);
  MD5Update(&ctx, reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
  std::uint8_t digest[MD5_DIGEST_LENGTH];
  MD5Final(digest, &ctx);
  static constexpr char kHex[] = "0123456789abcdef";
  std::string hex;
  for (const std::uint8_t b : digest) hex += {kHex[b >> 4], kHex[b & 15]};
  return hex;
}

// The hex digest at the start of `text` (md5checksum.hex: "DIGEST *main.xml"), lowercased; empty when none.
std::string leading_digest(std::string_view text) {
  std::string hex;
  for (const char c : text.substr(0, 32)) hex += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return hex.size() == 32 && hex.find_first_not_of("0123456789abcdef") == std::string::npos ? hex : "";
}


class X3pReader {
 public:
  explicit X3pReader(const DecodeInput& input) : in_(input) {}

  Result<LoadedHeightMap> read() {
    GRAIN_TRY(open());
    auto xml = entry(kMainXml, kMaxXmlBytes);
    GRAIN_TRY(xml);
    GRAIN_TRY(check_main_xml_checksum(xml.value()));
    const pugi::xml_parse_result parsed = doc_.load_buffer(xml.value().data(), xml.value().size());
    if (!parsed) return xml_error(static_cast<std::size_t>(parsed.offset), parsed.description());
    GRAIN_TRY(read_header());
    auto points = read_points();
    GRAIN_TRY(points);
    return finish(std::move(points).value());
  }

 private:
  struct Axis {
    double increment = 1, offset = 0;
  };
  enum class Type { Int16, Int32, Float32, Float64 };

  Error error(ErrorCode code, const std::string& message) const { return error_in(code, in_.name, message); }
  Error xml_error(std::size_t offset, const std::string& message) const {
    return error(ErrorCode::Malformed, std::string(kMainXml) + ": byte " + std::to_string(offset) + ": " + message);
  }
  Error node_error(pugi::xml_node node, const std::string& path, const std::string& message) const {
    return xml_error(static_cast<std::size_t>(std::max<std::ptrdiff_t>(0, node.offset_debug())), path + " " + message);
  }

  Status open() {
    zip_error_t err;
    zip_error_init(&err);
    zip_source_t* source = zip_source_buffer_create(in_.bytes.data(), in_.bytes.size(), 0, &err);
    if (source == nullptr) return error(ErrorCode::TooLarge, "cannot open the archive in memory");
    zip_ = Zip(zip_open_from_source(source, ZIP_RDONLY | ZIP_CHECKCONS, &err));
    if (!zip_) {
      zip_source_free(source);
      std::string reason = zip_error_strerror(&err);
      zip_error_fini(&err);
      // Name where the archive breaks when it can be told: a zip ends with its central directory's end record.
      const std::size_t size = in_.bytes.size(), tail = std::min<std::size_t>(size, 65557);
      const std::string_view last(reinterpret_cast<const char*>(in_.bytes.data()) + size - tail, tail);
      const std::size_t end = last.rfind("PK\x05\x06");
      if (end == std::string_view::npos) {
        return error(ErrorCode::Malformed,
                     "byte " + std::to_string(size) + ": no end of the zip's central directory (truncated?)");
      }
      const std::size_t at = size - tail + end;
      if (at + 22 > size) {
        return error(ErrorCode::Malformed, "byte " + std::to_string(size) + ": ends inside the zip's end record");
      }
      return error(ErrorCode::Malformed, "byte " + std::to_string(at) +
                                             ": the zip's directory, which ends here, is not readable: " + reason);
    }
    zip_error_fini(&err);
    return {};
  }

  // The whole entry `name`, at most `limit` bytes. Errors name the entry and, where found, its offset.
  Result<std::string> entry(const std::string& name, std::uint64_t limit) const {
    const auto where = [&] {
      const auto at = entry_offset(in_.bytes, name);
      return at ? "byte " + std::to_string(*at) + " (" + name + ")" : name;
    };
    zip_stat_t st;
    zip_stat_init(&st);
    if (zip_stat(zip_.get(), name.c_str(), 0, &st) != 0 || (st.valid & ZIP_STAT_SIZE) == 0) {
      return error(name == kMainXml ? ErrorCode::Unsupported : ErrorCode::Malformed,
                   name == kMainXml ? "a zip without main.xml, not an X3P file" : "names " + name + ", not in the archive");
    }
    if (st.size > limit) {
      return error(ErrorCode::TooLarge, where() + ": " + std::to_string(st.size) + " bytes, more than the " +
                                             std::to_string(limit) + " expected");
    }
    std::unique_ptr<zip_file_t, ZipFileCloser> file(zip_fopen(zip_.get(), name.c_str(), 0));
    if (!file) return error(ErrorCode::Malformed, where() + ": cannot be opened: " + zip_strerror(zip_.get()));
    std::string out(st.size, '\0');
    std::uint64_t got = 0;
    while (got < st.size) {
      const zip_int64_t n = zip_fread(file.get(), out.data() + got, st.size - got);
      if (n < 0) return error(ErrorCode::Malformed, where() + ": " + zip_file_strerror(file.get()));
      if (n == 0) break;
      got += static_cast<std::uint64_t>(n);
    }
    char probe = 0;  // reading past the declared size checks the CRC and finds data beyond it
    const zip_int64_t more = got == st.size ? zip_fread(file.get(), &probe, 1) : 0;
    if (got < st.size || more != 0) {
      return error(ErrorCode::Malformed,
                   where() + (more < 0 ? ": " + std::string(zip_file_strerror(file.get()))
                                       : ": holds another size than its directory entry says (" +
                                             std::to_string(st.size) + " bytes)"));
    }
    return out;
  }

  Status check_main_xml_checksum(const std::string& xml) const {
    if (zip_name_locate(zip_.get(), kChecksumFile, 0) < 0) return {};  // the checksum file is optional to us
    auto text = entry(kChecksumFile, 4096);
    GRAIN_TRY(text);
    const std::string stored = leading_digest(text.value());
    if (stored.empty()) return error(ErrorCode::Malformed, std::string(kChecksumFile) + ": no MD5 digest at its start");
    if (stored != md5_hex(xml)) {
      return error(ErrorCode::Malformed, std::string(kMainXml) + ": its MD5 differs from " + kChecksumFile);
    }
    return {};
  }

  // The element at `path` ("Record1/Axes/CX") under the root, whose name may carry a namespace prefix.
  pugi::xml_node root() const {
    for (pugi::xml_node n : doc_.children()) {
      const std::string_view name = n.name();
      if (n.type() == pugi::node_element && (name == "ISO5436_2" || name.ends_with(":ISO5436_2"))) return n;
    }
    return {};
  }
  Result<pugi::xml_node> node(pugi::xml_node from, const std::string& path, bool required = true) const {
    pugi::xml_node n = from;
    std::size_t at = 0;
    while (n && at <= path.size()) {
      const std::size_t end = std::min(path.find('/', at), path.size());
      n = n.child(path.substr(at, end - at).c_str());
      at = end + 1;
    }
    if (!n && required) return node_error(from, path, "is missing");
    return n;
  }
  Result<std::string> text(pugi::xml_node from, const std::string& path) const {
    auto n = node(from, path);
    GRAIN_TRY(n);
    std::string_view t = n.value().child_value();
    while (!t.empty() && std::isspace(static_cast<unsigned char>(t.front()))) t.remove_prefix(1);
    while (!t.empty() && std::isspace(static_cast<unsigned char>(t.back()))) t.remove_suffix(1);
    return std::string(t);
  }
  static std::optional<double> parse_number(std::string_view t) {
    if (!t.empty() && t.front() == '+') t.remove_prefix(1);
    double v = 0;
    const auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
    if (ec != std::errc() || end != t.data() + t.size() || !std::isfinite(v)) return std::nullopt;
    return v;
  }
  Result<double> number(pugi::xml_node from, const std::string& path, std::optional<double> absent) const {
    auto n = node(from, path, !absent);
    GRAIN_TRY(n);
    if (!n.value()) return *absent;
    auto t = text(from, path);
    GRAIN_TRY(t);
    const auto v = parse_number(t.value());
    if (!v) return node_error(n.value(), path, "must be a finite number, not '" + t.value() + "'");
    return *v;
  }
  Result<std::uint64_t> count(pugi::xml_node from, const std::string& path) const {
    auto t = text(from, path);
    GRAIN_TRY(t);
    std::uint64_t v = 0;
    const auto [end, ec] = std::from_chars(t.value().data(), t.value().data() + t.value().size(), v);
    if (ec != std::errc() || end != t.value().data() + t.value().size()) {
      return node_error(node(from, path).value(), path, "must be a whole number, not '" + t.value() + "'");
    }
    return v;
  }

  Result<Axis> lateral_axis(pugi::xml_node axes, const char* name) const {
    const std::string at = std::string(name);
    auto type = text(axes, at + "/AxisType");
    GRAIN_TRY(type);
    if (type.value() != "I") {
      return error(ErrorCode::Unsupported, std::string(kMainXml) + ": Record1/Axes/" + at + "/AxisType is '" +
                                               type.value() + "': only incremental (I) axes, a regular grid, are read");
    }
    Axis a;
    auto increment = number(axes, at + "/Increment", std::nullopt);
    GRAIN_TRY(increment);
    auto offset = number(axes, at + "/Offset", 0.0);
    GRAIN_TRY(offset);
    a.increment = increment.value(), a.offset = offset.value();
    if (!(a.increment > 0)) {
      return node_error(node(axes, at + "/Increment").value(), "Record1/Axes/" + at + "/Increment",
                        "must be a spacing > 0 m");
    }
    return a;
  }

  Status read_header() {
    const pugi::xml_node r = root();
    if (!r) return xml_error(0, "no ISO5436_2 root element");
    auto feature = text(r, "Record1/FeatureType");
    GRAIN_TRY(feature);
    if (feature.value() != "SUR") {
      return error(ErrorCode::Unsupported, std::string(kMainXml) + ": Record1/FeatureType is '" + feature.value() +
                                               "': only areal surfaces (SUR) make a height map");
    }
    auto axes = node(r, "Record1/Axes");
    GRAIN_TRY(axes);
    auto cx = lateral_axis(axes.value(), "CX");
    GRAIN_TRY(cx);
    auto cy = lateral_axis(axes.value(), "CY");
    GRAIN_TRY(cy);
    if (std::abs(cx.value().increment - cy.value().increment) > 1e-9 * cx.value().increment) {
      return error(ErrorCode::Unsupported, std::string(kMainXml) + ": the X and Y spacings differ (" +
                                               std::to_string(cx.value().increment) + " and " +
                                               std::to_string(cy.value().increment) + " m): square pixels only");
    }
    pitch_mm_ = cx.value().increment * 1000;
    auto type = text(axes.value(), "CZ/DataType");
    GRAIN_TRY(type);
    const std::string& t = type.value();
    if (t == "I") type_ = Type::Int16;
    else if (t == "L") type_ = Type::Int32;
    else if (t == "F") type_ = Type::Float32;
    else if (t == "D") type_ = Type::Float64;
    else return node_error(node(axes.value(), "CZ/DataType").value(), "Record1/Axes/CZ/DataType",
                           "must be I, L, F or D, not '" + t + "'");
    auto increment = number(axes.value(), "CZ/Increment", 1.0);
    GRAIN_TRY(increment);
    auto offset = number(axes.value(), "CZ/Offset", 0.0);
    GRAIN_TRY(offset);
    if (!(increment.value() > 0)) {
      return xml_error(0, "Record1/Axes/CZ/Increment must be > 0");
    }
    z_ = {increment.value(), offset.value()};
    auto sx = count(r, "Record3/MatrixDimension/SizeX");
    GRAIN_TRY(sx);
    auto sy = count(r, "Record3/MatrixDimension/SizeY");
    GRAIN_TRY(sy);
    auto sz = count(r, "Record3/MatrixDimension/SizeZ");
    GRAIN_TRY(sz);
    if (sz.value() != 1) {
      return error(ErrorCode::Unsupported, std::string(kMainXml) + ": Record3/MatrixDimension/SizeZ is " +
                                               std::to_string(sz.value()) + ": one layer only");
    }
    if (sx.value() > INT32_MAX || sy.value() > INT32_MAX) {
      return error(ErrorCode::TooLarge, "a scan of " + std::to_string(sx.value()) + " x " + std::to_string(sy.value()) +
                                            " points");
    }
    GRAIN_TRY(check_image_size(in_.name, static_cast<std::int64_t>(sx.value()), static_cast<std::int64_t>(sy.value()),
                               in_.options));
    width_ = static_cast<std::int32_t>(sx.value()), height_ = static_cast<std::int32_t>(sy.value());
    return {};
  }

  std::size_t point_bytes() const {
    return type_ == Type::Int16 ? 2 : (type_ == Type::Int32 || type_ == Type::Float32) ? 4 : 8;
  }
  std::size_t points() const { return static_cast<std::size_t>(width_) * static_cast<std::size_t>(height_); }

  // Raw little-endian point k of `data` as a double (NaN stays NaN: an invalid point).
  double raw(const std::string& data, std::size_t k) const {
    const char* p = data.data() + k * point_bytes();
    switch (type_) {
      case Type::Int16: { std::int16_t v; std::memcpy(&v, p, 2); return v; }
      case Type::Int32: { std::int32_t v; std::memcpy(&v, p, 4); return v; }
      case Type::Float32: { float v; std::memcpy(&v, p, 4); return v; }
      case Type::Float64: { double v; std::memcpy(&v, p, 8); return v; }
    }
    return 0;
  }

  // Heights in mm, NaN where a point is invalid.
  Result<std::vector<double>> read_points() const {
    const pugi::xml_node r = root();
    auto link = node(r, "Record3/DataLink", false);
    GRAIN_TRY(link);
    std::vector<double> mm(points());
    const double scale = z_.increment * 1000, shift = z_.offset * 1000;
    if (!link.value()) {
      auto list = node(r, "Record3/DataList");
      GRAIN_TRY(list);
      std::size_t k = 0;
      for (pugi::xml_node d = list.value().child("Datum"); d; d = d.next_sibling("Datum"), ++k) {
        if (k == mm.size()) return node_error(d, "Record3/DataList", "holds more points than SizeX x SizeY");
        const std::string_view t = d.child_value();
        if (t.empty()) {
          mm[k] = std::numeric_limits<double>::quiet_NaN();
          continue;
        }
        const auto v = parse_number(t);
        if (!v) return node_error(d, "Record3/DataList/Datum", "must be a number, not '" + std::string(t) + "'");
        mm[k] = shift + scale * *v;
      }
      if (k != mm.size()) return node_error(list.value(), "Record3/DataList", "holds fewer points than SizeX x SizeY");
      return mm;
    }
    auto path = text(link.value(), "PointDataLink");
    GRAIN_TRY(path);
    auto data = entry(path.value(), points() * point_bytes());
    GRAIN_TRY(data);
    if (data.value().size() != points() * point_bytes()) {
      return error(ErrorCode::Malformed, path.value() + ": byte " + std::to_string(data.value().size()) +
                                             ": ends before its " + std::to_string(points()) + " points of " +
                                             std::to_string(point_bytes()) + " bytes");
    }
    auto md5 = node(link.value(), "MD5ChecksumPointData", false);
    GRAIN_TRY(md5);
    if (md5.value() && leading_digest(md5.value().child_value()) != md5_hex(data.value())) {
      return error(ErrorCode::Malformed, path.value() + ": its MD5 differs from Record3/DataLink/MD5ChecksumPointData");
    }
    std::string valid;
    auto valid_link = node(link.value(), "ValidPointsLink", false);
    GRAIN_TRY(valid_link);
    if (valid_link.value()) {
      auto bits = entry(std::string(valid_link.value().child_value()), (points() + 7) / 8);
      GRAIN_TRY(bits);
      if (bits.value().size() != (points() + 7) / 8) {
        return error(ErrorCode::Malformed, std::string(valid_link.value().child_value()) + ": byte " +
                                               std::to_string(bits.value().size()) + ": ends before a bit per point");
      }
      valid = std::move(bits).value();
    }
    for (std::size_t k = 0; k < mm.size(); ++k) {
      const bool is_valid = valid.empty() || ((static_cast<unsigned char>(valid[k / 8]) >> (k % 8)) & 1) != 0;
      const double v = raw(data.value(), k);
      if (!is_valid || std::isnan(v)) {
        mm[k] = std::numeric_limits<double>::quiet_NaN();
      } else if (!std::isfinite(v)) {
        return error(ErrorCode::Malformed, path.value() + ": byte " + std::to_string(k * point_bytes()) +
                                               ": an infinite height");
      } else {
        mm[k] = shift + scale * v;
      }
    }
    return mm;
  }

  // Invalid points take the mean of their valid neighbours, nearest first (breadth-first from the valid ones).
  std::uint64_t fill_invalid(std::vector<double>& mm) const {
    std::vector<std::uint8_t> known(mm.size());
    std::deque<std::size_t> front;
    std::uint64_t filled = 0;
    for (std::size_t k = 0; k < mm.size(); ++k) known[k] = std::isnan(mm[k]) ? 0 : 1;
    const auto neighbours = [&](std::size_t k, auto&& visit) {
      const std::size_t x = k % static_cast<std::size_t>(width_), y = k / static_cast<std::size_t>(width_);
      if (x > 0) visit(k - 1);
      if (x + 1 < static_cast<std::size_t>(width_)) visit(k + 1);
      if (y > 0) visit(k - static_cast<std::size_t>(width_));
      if (y + 1 < static_cast<std::size_t>(height_)) visit(k + static_cast<std::size_t>(width_));
    };
    for (std::size_t k = 0; k < mm.size(); ++k) {
      if (known[k] == 0) continue;
      bool borders_a_hole = false;
      neighbours(k, [&](std::size_t n) { borders_a_hole = borders_a_hole || known[n] == 0; });
      if (borders_a_hole) front.push_back(k);
    }
    while (!front.empty()) {
      const std::size_t k = front.front();
      front.pop_front();
      neighbours(k, [&](std::size_t n) {
        if (known[n] != 0) return;
        double sum = 0;
        int count = 0;
        neighbours(n, [&](std::size_t m) {
          if (known[m] != 0) sum += mm[m], ++count;
        });
        mm[n] = sum / count;
        known[n] = 1;
        ++filled;
        front.push_back(n);
      });
    }
    return filled;
  }

  Result<LoadedHeightMap> finish(std::vector<double> mm) const {
    if (std::all_of(mm.begin(), mm.end(), [](double v) { return std::isnan(v); })) {
      return error(ErrorCode::Malformed, "no valid point in the scan");
    }
    LoadedHeightMap out;
    out.info.filled_points = fill_invalid(mm);
    const auto [lo, hi] = std::minmax_element(mm.begin(), mm.end());
    const double low = *lo, range = *hi - *lo;
    auto map = allocate_map(in_.name, width_, height_);
    GRAIN_TRY(map);
    out.map = std::move(map).value();
    std::span<float> s = out.map.samples();
    for (std::size_t k = 0; k < mm.size(); ++k) s[k] = range > 0 ? static_cast<float>((mm[k] - low) / range) : 0.0f;
    out.map.set_pixel_pitch_mm(pitch_mm_);
    out.info.format = ImageFormat::X3p;
    out.info.channel = "z";
    out.info.bits_per_sample = static_cast<int>(point_bytes() * 8);
    out.info.sample_type = type_ == Type::Int16 || type_ == Type::Int32 ? SampleType::SignedInt : SampleType::Float;
    out.info.pitch_from_file = true;
    out.info.depth_mm = range;
    return out;
  }

  const DecodeInput& in_;
  Zip zip_;
  pugi::xml_document doc_;
  double pitch_mm_ = 0;
  Type type_ = Type::Float64;
  Axis z_;
  std::int32_t width_ = 0, height_ = 0;
};

// A zip of `entries` (name, bytes), deflated, in memory.
Result<std::vector<std::byte>> zip_entries(const std::vector<std::pair<std::string, std::string>>& entries) {
  zip_error_t err;
  zip_error_init(&err);
  zip_source_t* buffer = zip_source_buffer_create(nullptr, 0, 0, &err);
  if (buffer == nullptr) return error_in(ErrorCode::Internal, "x3p", "cannot make a zip in memory");
  zip_source_keep(buffer);
  zip_t* archive = zip_open_from_source(buffer, ZIP_TRUNCATE, &err);
  const auto fail = [&](const std::string& what) {
    if (archive != nullptr) zip_discard(archive);
    zip_source_free(buffer);
    zip_error_fini(&err);
    return error_in(ErrorCode::Internal, "x3p", what);
  };
  if (archive == nullptr) return fail("cannot start a zip");
  for (const auto& [name, bytes] : entries) {
    zip_source_t* s = zip_source_buffer(archive, bytes.data(), bytes.size(), 0);
    if (s == nullptr || zip_file_add(archive, name.c_str(), s, ZIP_FL_ENC_UTF_8) < 0) {
      if (s != nullptr) zip_source_free(s);
      return fail("cannot add " + name);
    }
  }
  if (zip_close(archive) != 0) return fail("cannot finish the zip");
  archive = nullptr;
  std::vector<std::byte> out;
  if (zip_source_open(buffer) != 0) return fail("cannot read the zip back");
  std::byte chunk[65536];
  for (zip_int64_t n; (n = zip_source_read(buffer, chunk, sizeof chunk)) > 0;) out.insert(out.end(), chunk, chunk + n);
  zip_source_close(buffer);
  zip_source_free(buffer);
  zip_error_fini(&err);
  return out;
}

std::string exact(double v) {
  char text[40];
  const auto [end, ec] = std::to_chars(text, text + sizeof text, v);
  return std::string(text, ec == std::errc() ? end : text);
}

}  // namespace

Result<LoadedHeightMap> decode_x3p(const DecodeInput& input) { return X3pReader(input).read(); }

Result<std::vector<std::byte>> encode_x3p(const HeightMap& map, double height_scale_mm) {
  std::string data(map.pixel_count() * 8, '\0');
  std::size_t k = 0;
  for (const float s : map.samples()) {
    const double mm = static_cast<double>(s) * height_scale_mm;  // stored in mm units: CZ's increment is 1e-3 m
    std::memcpy(data.data() + 8 * k++, &mm, 8);
  }
  const double pitch_m = map.pixel_pitch_mm() / 1000;
  const auto axis = [&](const char* name, const char* type, const char* data_type, double increment) {
    return std::string("<") + name + "><AxisType>" + type + "</AxisType><DataType>" + data_type +
           "</DataType><Increment>" + exact(increment) + "</Increment><Offset>0</Offset></" + name + ">";
  };
  std::string xml =
      "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
      "<p:ISO5436_2 xmlns:p=\"http://www.opengps.eu/2008/ISO5436_2\">\n"
      "<Record1><Revision>ISO5436 - 2000</Revision><FeatureType>SUR</FeatureType><Axes>" +
      axis("CX", "I", "D", pitch_m) + axis("CY", "I", "D", pitch_m) + axis("CZ", "A", "D", 1e-3) +
      "</Axes></Record1>\n"
      "<Record2><Date>1970-01-01T00:00:00.0+00:00</Date><Creator>grain</Creator><Instrument><Manufacturer>grain"
      "</Manufacturer><Model>grain</Model><Serial>0</Serial><Version>1</Version></Instrument>"
      "<CalibrationDate>1970-01-01T00:00:00.0+00:00</CalibrationDate><ProbingSystem><Type>Software</Type>"
      "<Identification>grain</Identification></ProbingSystem><Comment>written by grain</Comment></Record2>\n"
      "<Record3><MatrixDimension><SizeX>" +
      std::to_string(map.width()) + "</SizeX><SizeY>" + std::to_string(map.height()) +
      "</SizeY><SizeZ>1</SizeZ></MatrixDimension><DataLink><PointDataLink>bindata/data.bin</PointDataLink>"
      "<MD5ChecksumPointData>" +
      md5_hex(data) + "</MD5ChecksumPointData></DataLink></Record3>\n"
      "<Record4><ChecksumFile>md5checksum.hex</ChecksumFile></Record4>\n"
      "</p:ISO5436_2>\n";
  const std::string checksum = md5_hex(xml) + " *main.xml\n";
  return zip_entries({{kMainXml, xml}, {"bindata/data.bin", data}, {kChecksumFile, checksum}});
}

}  // namespace grain::io::detail
