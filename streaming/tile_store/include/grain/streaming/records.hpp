// What the stage records (DIR/tiles/*.json) share: reading a JSON file and strict typed access to its keys, every
// error naming the file and the key ("regions[3].normal").
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <initializer_list>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "grain/core/geometry.hpp"
#include "grain/core/status.hpp"

namespace grain::streaming::detail {

using ordered_json = nlohmann::ordered_json;

inline ordered_json vec_json(const Vec3d& v) { return ordered_json::array({v.x, v.y, v.z}); }
inline ordered_json optional_json(const std::optional<double>& x) {
  return x ? ordered_json(*x) : ordered_json(nullptr);
}
/// A hash as the records write it: 16 lowercase hex digits.
std::string hex64(std::uint64_t value);

/// The parsed object in `path`. Errors: Io (cannot open or read, naming `what`), Malformed (not a JSON object).
Result<ordered_json> read_json_object(const std::filesystem::path& path, const char* what);

/// Writes `root` to `path` atomically (indented by `indent`). Errors: those of io::AtomicFile, naming the path.
Status write_json_record(const std::filesystem::path& path, const ordered_json& root, int indent = 1);

/// A pair of numbers in a record (a box corner, an extent, an offset), for JsonReader::fields.
using TwoNumbers = std::array<double, 2>;

/// Strict typed access to a parsed record.
class JsonReader {
 public:
  explicit JsonReader(std::filesystem::path path) : path_(std::move(path)) {}

  Error bad(const std::string& key, const std::string& why) const {
    return error_in(ErrorCode::Malformed, path_.string(), "'" + key + "' " + why);
  }
  static std::string name(const std::string& parent, const char* key) {
    return parent.empty() ? key : parent + "." + key;
  }
  Result<const ordered_json*> member(const ordered_json& j, const std::string& parent, const char* key) const {
    if (!j.is_object() || !j.contains(key)) return bad(name(parent, key), "is missing");
    return &j.at(key);
  }
  Result<std::uint64_t> u64(const ordered_json& j, const std::string& parent, const char* key) const {
    auto m = member(j, parent, key);
    GRAIN_TRY(m);
    if (!m.value()->is_number_unsigned()) return bad(name(parent, key), "must be an unsigned integer");
    return m.value()->get<std::uint64_t>();
  }
  Result<std::int64_t> i64(const ordered_json& j, const std::string& parent, const char* key) const {
    auto m = member(j, parent, key);
    GRAIN_TRY(m);
    if (!m.value()->is_number_integer()) return bad(name(parent, key), "must be an integer");
    return m.value()->get<std::int64_t>();
  }
  Result<bool> boolean(const ordered_json& j, const std::string& parent, const char* key) const {
    auto m = member(j, parent, key);
    GRAIN_TRY(m);
    if (!m.value()->is_boolean()) return bad(name(parent, key), "must be true or false");
    return m.value()->get<bool>();
  }
  Result<double> number(const ordered_json& j, const std::string& parent, const char* key) const {
    auto m = member(j, parent, key);
    GRAIN_TRY(m);
    if (!m.value()->is_number()) return bad(name(parent, key), "must be a number");
    return m.value()->get<double>();
  }
  Result<std::optional<double>> optional_number(const ordered_json& j, const std::string& parent,
                                                const char* key) const {
    auto m = member(j, parent, key);
    GRAIN_TRY(m);
    if (m.value()->is_null()) return std::optional<double>();
    if (!m.value()->is_number()) return bad(name(parent, key), "must be a number or null");
    return std::optional<double>(m.value()->get<double>());
  }
  Result<std::string> text(const ordered_json& j, const std::string& parent, const char* key) const {
    auto m = member(j, parent, key);
    GRAIN_TRY(m);
    if (!m.value()->is_string()) return bad(name(parent, key), "must be a string");
    return m.value()->get<std::string>();
  }
  Result<Vec3d> vec(const ordered_json& j, const std::string& parent, const char* key) const {
    auto a = numbers<3>(j, parent, key);
    GRAIN_TRY(a);
    return Vec3d{a.value()[0], a.value()[1], a.value()[2]};
  }
  /// A hash written by hex64().
  Result<std::uint64_t> hash(const ordered_json& j, const std::string& parent, const char* key) const {
    auto t = text(j, parent, key);
    GRAIN_TRY(t);
    if (t.value().size() != 16 || t.value().find_first_not_of("0123456789abcdef") != std::string::npos) {
      return bad(name(parent, key), "must be 16 lowercase hex digits");
    }
    return static_cast<std::uint64_t>(std::stoull(t.value(), nullptr, 16));
  }
  /// An array of strings.
  Result<std::vector<std::string>> strings(const ordered_json& j, const std::string& parent, const char* key) const {
    auto m = member(j, parent, key);
    GRAIN_TRY(m);
    std::vector<std::string> out;
    if (!m.value()->is_array()) return bad(name(parent, key), "must be an array of strings");
    for (const ordered_json& e : *m.value()) {
      if (!e.is_string()) return bad(name(parent, key), "must be an array of strings");
      out.push_back(e.get<std::string>());
    }
    return out;
  }
  /// An array of hashes written by hex64().
  Result<std::vector<std::uint64_t>> hashes(const ordered_json& j, const std::string& parent, const char* key) const {
    auto texts = strings(j, parent, key);
    GRAIN_TRY(texts);
    std::vector<std::uint64_t> out;
    for (const std::string& t : texts.value()) {
      auto h = hash(ordered_json{{key, t}}, parent, key);  // each element as hash() reads one
      GRAIN_TRY(h);
      out.push_back(h.value());
    }
    return out;
  }
  /// Reads every (key, target) of `fields` from the object j into its target: T = double (a number),
  /// std::uint64_t (an unsigned integer), std::uint32_t (one that fits), std::optional<double> (a number or null),
  /// bool, Vec3d (an array of 3 numbers) or TwoNumbers.
  template <class T>
  Status fields(const ordered_json& j, const std::string& parent,
                std::initializer_list<std::pair<const char*, T*>> fields) const {
    for (const auto& [key, target] : fields) {
      auto value = field<T>(j, parent, key);
      GRAIN_TRY(value);
      *target = value.value();
    }
    return {};
  }
  template <class T>
  Result<T> field(const ordered_json& j, const std::string& parent, const char* key) const {
    if constexpr (std::is_same_v<T, double>) {
      return number(j, parent, key);
    } else if constexpr (std::is_same_v<T, std::uint64_t>) {
      return u64(j, parent, key);
    } else if constexpr (std::is_same_v<T, std::uint32_t>) {
      auto v = u64(j, parent, key);
      GRAIN_TRY(v);
      if (v.value() > UINT32_MAX) return bad(name(parent, key), "is out of range");
      return static_cast<std::uint32_t>(v.value());
    } else if constexpr (std::is_same_v<T, std::optional<double>>) {
      return optional_number(j, parent, key);
    } else if constexpr (std::is_same_v<T, Vec3d>) {
      return vec(j, parent, key);
    } else if constexpr (std::is_same_v<T, TwoNumbers>) {
      return numbers<2>(j, parent, key);
    } else {
      static_assert(std::is_same_v<T, bool>, "fields() reads the types its comment lists");
      return boolean(j, parent, key);
    }
  }
  template <std::size_t N>
  Result<std::array<double, N>> numbers(const ordered_json& j, const std::string& parent, const char* key) const {
    auto m = member(j, parent, key);
    GRAIN_TRY(m);
    const ordered_json& a = *m.value();
    std::array<double, N> out{};
    if (!a.is_array() || a.size() != N) return bad(name(parent, key), "must be an array of " + std::to_string(N) + " numbers");
    for (std::size_t i = 0; i < N; ++i) {
      if (!a[i].is_number()) return bad(name(parent, key), "must be an array of " + std::to_string(N) + " numbers");
      out[i] = a[i].get<double>();
    }
    return out;
  }

 private:
  std::filesystem::path path_;
};

/// The parsed object in `path` whose "version" is `version`. Errors: those of read_json_object, Malformed (no
/// version), Unsupported ("<what> version N").
Result<ordered_json> read_versioned_record(const std::filesystem::path& path, const char* what, std::uint64_t version);

/// The `phases` array of a record: [{"phase": name, "seconds": number}, ...].
Result<std::vector<std::pair<std::string, double>>> read_phase_seconds(const JsonReader& in, const ordered_json& root);
ordered_json phase_seconds_json(const std::vector<std::pair<std::string, double>>& phases);

}  // namespace grain::streaming::detail
