// DIR/tiles/normals.json: what a finished normals stage did (passes, counts, times), read strictly.
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "grain/io/atomic_file.hpp"
#include "normals_internal.hpp"

namespace grain::streaming {

namespace {

constexpr std::uint32_t kRecordVersion = 1;
using ordered_json = nlohmann::ordered_json;

}  // namespace

std::filesystem::path normals_record_path(const std::filesystem::path& work_dir) {
  return work_dir / "tiles" / "normals.json";
}

namespace normals_detail {

Status write_normals_record(const std::filesystem::path& work_dir, const NormalsRecord& r) {
  ordered_json phases = ordered_json::array();
  for (const auto& [name, seconds] : r.phase_seconds) phases.push_back({{"phase", name}, {"seconds", seconds}});
  const ordered_json root = {{"version", kRecordVersion},
                             {"smoothing_passes", r.smoothing_passes},
                             {"counts",
                              {{"triangles", r.counts.triangles},
                               {"vertices", r.counts.vertices},
                               {"degenerate_triangles", r.counts.degenerate_triangles},
                               {"isolated_vertices", r.counts.isolated_vertices},
                               {"cancelled_vertices", r.counts.cancelled_vertices}}},
                             {"seconds", r.seconds},
                             {"peak_rss_bytes", r.peak_rss_bytes},
                             {"phases", phases}};
  const std::filesystem::path path = normals_record_path(work_dir);
  auto file = io::AtomicFile::create(path);
  GRAIN_TRY(file);
  GRAIN_TRY(file.value().write(root.dump(2) + "\n"));
  return file.value().commit();
}

}  // namespace normals_detail

Result<NormalsRecord> read_normals_record(const std::filesystem::path& work_dir) {
  const std::filesystem::path path = normals_record_path(work_dir);
  std::ifstream in(path, std::ios::binary);
  if (!in) return io_error(path, "cannot open the normals record", errno);
  std::ostringstream text;
  text << in.rdbuf();
  if (!in.good() && !in.eof()) return io_error(path, "cannot read the normals record", errno);
  const ordered_json root = ordered_json::parse(text.str(), nullptr, /*allow_exceptions=*/false);
  const auto bad = [&](const std::string& key, const std::string& why) {
    return error_in(ErrorCode::Malformed, path.string(), "'" + key + "' " + why);
  };
  if (root.is_discarded() || !root.is_object()) return error_in(ErrorCode::Malformed, path.string(), "not a JSON object");
  const auto u64 = [&](const ordered_json& j, const std::string& parent, const char* key) -> Result<std::uint64_t> {
    const std::string name = parent.empty() ? key : parent + "." + key;
    if (!j.is_object() || !j.contains(key)) return bad(name, "is missing");
    if (!j.at(key).is_number_unsigned()) return bad(name, "must be an unsigned integer");
    return j.at(key).get<std::uint64_t>();
  };
  auto version = u64(root, "", "version");
  GRAIN_TRY(version);
  if (version.value() != kRecordVersion) {
    return error_in(ErrorCode::Unsupported, path.string(), "normals record version " + std::to_string(version.value()));
  }
  NormalsRecord r;
  auto passes = u64(root, "", "smoothing_passes");
  GRAIN_TRY(passes);
  if (passes.value() > kMaxSmoothingPasses) return bad("smoothing_passes", "is out of range");
  r.smoothing_passes = static_cast<std::uint32_t>(passes.value());
  const ordered_json counts = root.contains("counts") ? root.at("counts") : ordered_json();
  const std::pair<const char*, std::uint64_t*> fields[] = {{"triangles", &r.counts.triangles},
                                                           {"vertices", &r.counts.vertices},
                                                           {"degenerate_triangles", &r.counts.degenerate_triangles},
                                                           {"isolated_vertices", &r.counts.isolated_vertices},
                                                           {"cancelled_vertices", &r.counts.cancelled_vertices}};
  for (const auto& [key, out] : fields) {
    auto value = u64(counts, "counts", key);
    GRAIN_TRY(value);
    *out = value.value();
  }
  auto rss = u64(root, "", "peak_rss_bytes");
  GRAIN_TRY(rss);
  r.peak_rss_bytes = rss.value();
  if (!root.contains("seconds") || !root.at("seconds").is_number()) return bad("seconds", "must be a number");
  r.seconds = root.at("seconds").get<double>();
  if (!root.contains("phases") || !root.at("phases").is_array()) return bad("phases", "must be an array");
  for (const ordered_json& p : root.at("phases")) {
    if (!p.is_object() || !p.contains("phase") || !p.at("phase").is_string() || !p.contains("seconds") ||
        !p.at("seconds").is_number()) {
      return bad("phases", "must hold {\"phase\": name, \"seconds\": number} objects");
    }
    r.phase_seconds.emplace_back(p.at("phase").get<std::string>(), p.at("seconds").get<double>());
  }
  return r;
}

}  // namespace grain::streaming
