// DIR/tiles/normals.json: what a finished normals stage did (passes, counts, times), read strictly.
#include <string>

#include "grain/streaming/records.hpp"
#include "normals_internal.hpp"

namespace grain::streaming {

namespace {

constexpr std::uint32_t kRecordVersion = 1;
using detail::ordered_json;

}  // namespace

namespace normals_detail {

Status write_normals_record(const std::filesystem::path& work_dir, const NormalsRecord& r) {
  const ordered_json phases = detail::phase_seconds_json(r.phase_seconds);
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
  return detail::write_json_record(path, root, 2);
}

}  // namespace normals_detail

Result<NormalsRecord> read_normals_record(const std::filesystem::path& work_dir) {
  const std::filesystem::path path = normals_record_path(work_dir);
  auto parsed = detail::read_versioned_record(path, "the normals record", kRecordVersion);
  GRAIN_TRY(parsed);
  const ordered_json& root = parsed.value();
  const detail::JsonReader in(path);
  NormalsRecord r;
  auto passes = in.u64(root, "", "smoothing_passes");
  GRAIN_TRY(passes);
  if (passes.value() > kMaxSmoothingPasses) return in.bad("smoothing_passes", "is out of range");
  r.smoothing_passes = static_cast<std::uint32_t>(passes.value());
  auto counts = in.member(root, "", "counts");
  GRAIN_TRY(counts);
  GRAIN_TRY(in.fields<std::uint64_t>(*counts.value(), "counts", {
      {"triangles", &r.counts.triangles}, {"vertices", &r.counts.vertices},
      {"degenerate_triangles", &r.counts.degenerate_triangles}, {"isolated_vertices", &r.counts.isolated_vertices},
      {"cancelled_vertices", &r.counts.cancelled_vertices}}));
  auto rss = in.u64(root, "", "peak_rss_bytes");
  GRAIN_TRY(rss);
  r.peak_rss_bytes = rss.value();
  auto seconds = in.number(root, "", "seconds");
  GRAIN_TRY(seconds);
  r.seconds = seconds.value();
  auto phases = detail::read_phase_seconds(in, root);
  GRAIN_TRY(phases);
  r.phase_seconds = std::move(phases).value();
  return r;
}

}  // namespace grain::streaming
