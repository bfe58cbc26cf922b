// Reading stage records: the file, and the phases array every record has.
#include "grain/streaming/records.hpp"

#include <cerrno>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "grain/io/atomic_file.hpp"

namespace grain::streaming::detail {

std::string hex64(std::uint64_t value) {
  char text[17];
  std::snprintf(text, sizeof text, "%016llx", static_cast<unsigned long long>(value));
  return text;
}

Result<ordered_json> read_json_object(const std::filesystem::path& path, const char* what) {
  std::ifstream file(path, std::ios::binary);
  if (!file) return io_error(path, std::string("cannot open ") + what, errno);
  std::ostringstream text;
  text << file.rdbuf();
  if (!file.good() && !file.eof()) return io_error(path, std::string("cannot read ") + what, errno);
  ordered_json root;
  try {
    root = ordered_json::parse(text.str(), nullptr, /*allow_exceptions=*/false);
  } catch (const ordered_json::exception& e) {  // what the no-exceptions mode still throws (numbers out of range)
    return error_in(ErrorCode::Malformed, path.string(), std::string("invalid JSON: ") + e.what());
  }
  if (root.is_discarded()) {
    return error_in(ErrorCode::Malformed, path.string(), "invalid JSON (truncated, corrupt, or a number out of range)");
  }
  if (!root.is_object()) return error_in(ErrorCode::Malformed, path.string(), "not a JSON object");
  return root;
}

Status write_json_record(const std::filesystem::path& path, const ordered_json& root, int indent) {
  auto file = io::AtomicFile::create(path);
  GRAIN_TRY(file);
  GRAIN_TRY(file.value().write(root.dump(indent) + "\n"));
  return file.value().commit();
}

Result<ordered_json> read_versioned_record(const std::filesystem::path& path, const char* what, std::uint64_t version) {
  auto parsed = read_json_object(path, what);
  GRAIN_TRY(parsed);
  auto found = JsonReader(path).u64(parsed.value(), "", "version");
  GRAIN_TRY(found);
  if (found.value() != version) {
    return error_in(ErrorCode::Unsupported, path.string(), std::string(what) + " version " + std::to_string(found.value()));
  }
  return std::move(parsed).value();
}

Result<std::vector<std::pair<std::string, double>>> read_phase_seconds(const JsonReader& in, const ordered_json& root) {
  auto phases = in.member(root, "", "phases");
  GRAIN_TRY(phases);
  if (!phases.value()->is_array()) return in.bad("phases", "must be an array");
  std::vector<std::pair<std::string, double>> out;
  for (const ordered_json& p : *phases.value()) {
    if (!p.is_object() || !p.contains("phase") || !p.at("phase").is_string() || !p.contains("seconds") ||
        !p.at("seconds").is_number()) {
      return in.bad("phases", "must hold {\"phase\": name, \"seconds\": number} objects");
    }
    out.emplace_back(p.at("phase").get<std::string>(), p.at("seconds").get<double>());
  }
  return out;
}

ordered_json phase_seconds_json(const std::vector<std::pair<std::string, double>>& phases) {
  ordered_json out = ordered_json::array();
  for (const auto& [name, seconds] : phases) out.push_back({{"phase", name}, {"seconds", seconds}});
  return out;
}

}  // namespace grain::streaming::detail
