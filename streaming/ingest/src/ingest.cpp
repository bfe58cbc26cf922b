// ingest_mesh: options, the work folder's state (resume, refuse, clean), then the passes in order and the manifest.
#include "grain/streaming/ingest.hpp"

#include <chrono>
#include <cmath>
#include <fstream>
#include <future>
#include <string>
#include <system_error>

#include "ingest_internal.hpp"
#include "grain/streaming/stage_support.hpp"

namespace grain::streaming {

namespace {

using Clock = std::chrono::steady_clock;

using detail::peak_rss_bytes;
using detail::seconds_since;

IngestParameters parameters_of(const IngestOptions& o) {
  return {o.edge_length_mm, o.units, o.weld_tolerance_mm, o.tile_triangles, o.drop_nonfinite};
}

Status check_options(const IngestOptions& o) {
  if (o.units != "mm" && o.units != "in" && o.units != "m") {
    return error_in(ErrorCode::InvalidArgument, "`units`", "must be mm, in or m, not " + o.units);
  }
  if (!(o.weld_tolerance_mm == 0.0 || (o.weld_tolerance_mm >= 1e-9 && o.weld_tolerance_mm <= 1e3))) {
    return error_in(ErrorCode::InvalidArgument, "`weld_tolerance_mm`", "must be 0 (exact) or in [1e-9, 1000] mm");
  }
  if (o.tile_triangles < kMinTileTriangles || o.tile_triangles > kMaxTileTriangles) {
    return error_in(ErrorCode::InvalidArgument, "`tile_triangles`",
                    "must be in [" + std::to_string(kMinTileTriangles) + ", " + std::to_string(kMaxTileTriangles) +
                        "], not " + std::to_string(o.tile_triangles));
  }
  if (o.memory_budget_bytes < kMinIngestMemoryBytes) {
    return error_in(ErrorCode::InvalidArgument, "`memory_budget_bytes`", "must be at least 64 MiB");
  }
  if (o.edge_length_mm && !(std::isfinite(*o.edge_length_mm) && *o.edge_length_mm > 0.0)) {
    return error_in(ErrorCode::InvalidArgument, "`edge_length_mm`", "must be a positive length in mm");
  }
  return {};
}

// A work folder holds manifest.json, tiles/, tmp/ and AtomicFile's temporaries of the manifest; anything else means
// the user pointed work_dir at a folder of their own, which ingest must not clean.
Status check_folder_is_ours(const std::filesystem::path& dir) {
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator(dir, ec)) {
    const std::string name = entry.path().filename().string();
    // inputs/: files a job brings along (grain run's built-in texture); ingest leaves them alone.
    if (name == "manifest.json" || name == "tiles" || name == "tmp" || name == "inputs" ||
        name.rfind(".manifest.json.tmp.", 0) == 0) {
      continue;
    }
    return error_in(ErrorCode::InvalidArgument, dir.string(),
                    "holds '" + name +
                        "', which is not part of a grain work folder; use an empty or new `work_dir` folder");
  }
  if (ec) return io_error(dir, "cannot list work folder", ec.value());
  return {};
}

Status clean_folder(const std::filesystem::path& dir) {
  std::error_code ec;
  for (const std::filesystem::path& sub : {tiles_dir(dir), detail::tmp_dir(dir)}) {
    std::filesystem::remove_all(sub, ec);
    if (ec) return io_error(sub, "cannot remove the files of an unfinished ingest", ec.value());
  }
  std::filesystem::remove(manifest_path(dir), ec);
  if (ec) return io_error(manifest_path(dir), "cannot remove", ec.value());
  for (const std::filesystem::path& sub : {tiles_dir(dir), detail::tmp_dir(dir)}) {
    std::filesystem::create_directories(sub, ec);
    if (ec) return io_error(sub, "cannot create folder", ec.value());
  }
  return {};
}

std::string differing_parameters(const IngestParameters& a, const IngestParameters& b) {
  std::string names;
  const auto add = [&](bool differs, const char* name) {
    if (!differs) return;
    if (!names.empty()) names += ", ";
    names += name;
  };
  add(a.edge_length_mm != b.edge_length_mm, "`edge_length_mm`");
  add(a.units != b.units, "`units`");
  add(a.weld_tolerance_mm != b.weld_tolerance_mm, "`weld_tolerance_mm`");
  add(a.tile_triangles != b.tile_triangles, "`tile_triangles`");
  add(a.drop_nonfinite != b.drop_nonfinite, "`drop_nonfinite`");
  return names;
}

// A finished ingest of the same input and parameters: done. Of another: refused, saying what differs.
Result<IngestReport> check_finished(const IngestOptions& o, WorkManifest manifest, const InputRecord& input) {
  const std::string dir = o.work_dir.string();
  if (manifest.input.size_bytes != input.size_bytes || manifest.input.content_hash != input.content_hash) {
    return Error{ErrorCode::InvalidArgument, "work folder " + dir + " was made from another input (" +
                                                 manifest.input.path +
                                                 ": size/hash differ); use a new `work_dir` folder or delete it"};
  }
  const std::string differs = differing_parameters(manifest.parameters, parameters_of(o));
  if (!differs.empty()) {
    return Error{ErrorCode::InvalidArgument, "work folder " + dir + " was made with other parameters (" + differs +
                                                 " differ); use a new `work_dir` folder or delete it"};
  }
  return IngestReport{.already_done = true, .manifest = std::move(manifest), .pass_seconds = {}};
}

Box3f enlarged(const Box3f& box) {
  // A margin of a millionth of the extent (at least 1e-6 mm), so no vertex lies on the root box's faces.
  float extent = 0.0f;
  for (int a = 0; a < 3; ++a) extent = std::max(extent, box.max[a] - box.min[a]);
  const float pad = std::max(extent * 1e-6f, 1e-6f);
  Box3f out = box;
  for (int a = 0; a < 3; ++a) {
    out.min[a] = box.min[a] - std::max(pad, std::abs(box.min[a]) * 1e-6f);
    out.max[a] = box.max[a] + std::max(pad, std::abs(box.max[a]) * 1e-6f);
  }
  return out;
}

class PassTimer {
 public:
  explicit PassTimer(const IngestOptions& o, IngestReport& report) : options_(o), report_(report) {}
  void done(std::string_view name, double seconds) {
    report_.pass_seconds.emplace_back(std::string(name), seconds);
    if (options_.on_pass_done) options_.on_pass_done(name, seconds);
  }

 private:
  const IngestOptions& options_;
  IngestReport& report_;
};

Result<IngestReport> run_passes(const IngestOptions& o, std::future<Result<std::uint64_t>>& hash, Clock::time_point start) {
  IngestReport report;
  PassTimer timer(o, report);
  auto t = Clock::now();
  auto scan = detail::scan_input(o);
  GRAIN_TRY(scan);
  timer.done("scan", seconds_since(t));

  WorkManifest& m = report.manifest;
  auto content_hash = hash.get();
  GRAIN_TRY(content_hash);
  auto size = input_size_bytes(o.input);
  GRAIN_TRY(size);
  m.input = {o.input.string(), size.value(), content_hash.value()};
  m.parameters = parameters_of(o);
  m.bbox = scan.value().bbox;

  t = Clock::now();
  const std::uint64_t count = scan.value().counts.triangles;
  const std::uint64_t leaves = std::max<std::uint64_t>(1, (count + o.tile_triangles - 1) / o.tile_triangles);
  // One tile in flight must fit half the budget (the other half: bucket buffers, caches, the reader).
  const std::uint64_t tile_size = std::min<std::uint64_t>(o.tile_triangles, count);
  if (detail::tile_work_bytes(tile_size) > o.memory_budget_bytes / 2) {
    return error_in(ErrorCode::InvalidArgument, "`memory_budget_bytes`",
                    "tiles of " + std::to_string(tile_size) + " triangles need about " +
                        std::to_string(detail::tile_work_bytes(tile_size) >> 20) +
                        " MiB each, more than half the budget; raise `memory_budget_bytes` or lower `tile_triangles`");
  }
  if (leaves > kMaxPartitionLeaves) {
    return Error{ErrorCode::TooLarge,
                 o.input.string() + ": " + std::to_string(count) +
                     " triangles need more tiles than a work folder holds; raise `tile_triangles`"};
  }
  auto partition = KdPartition::build(scan.value().samples, enlarged(m.bbox), static_cast<std::uint32_t>(leaves));
  GRAIN_TRY(partition);
  m.partition = std::move(partition).value();
  scan.value().samples = {};
  timer.done("partition", seconds_since(t));

  t = Clock::now();
  auto buckets = detail::distribute_triangles(o, m.partition);
  GRAIN_TRY(buckets);
  timer.done("distribute", seconds_since(t));

  auto records = detail::weld_and_encode_tiles(o, m.partition, buckets.value(),
                                               [&](std::string_view name, double s) { timer.done(name, s); });
  GRAIN_TRY(records);
  m.tiles = std::move(records).value();

  const detail::StreamCounts& c = buckets.value().stream;
  m.counts = {.input_triangles = c.input_triangles, .triangles = c.triangles, .vertices = 0, .merged_corners = 0,
              .collapsed_dropped = c.collapsed_dropped, .nonfinite_dropped = c.nonfinite_dropped};
  for (const TileRecord& r : m.tiles) m.counts.vertices += r.owned_vertices;
  m.counts.merged_corners = 3 * m.counts.triangles - m.counts.vertices;

  std::error_code ec;
  std::filesystem::remove_all(detail::tmp_dir(o.work_dir), ec);
  if (ec) return io_error(detail::tmp_dir(o.work_dir), "cannot remove the bucket files", ec.value());
  m.stages["ingest"] = {.done = true, .seconds = seconds_since(start), .peak_rss_bytes = peak_rss_bytes()};
  GRAIN_TRY(write_manifest(o.work_dir, m));
  return report;
}

}  // namespace

Result<IngestReport> ingest_mesh(const IngestOptions& options) {
  const auto start = Clock::now();
  GRAIN_TRY(check_options(options));
  std::error_code ec;
  if (!std::filesystem::is_regular_file(options.input, ec)) {
    return error_in(ErrorCode::Io, options.input.string(), "is not a readable file");
  }
  std::filesystem::create_directories(options.work_dir, ec);
  if (ec) return io_error(options.work_dir, "cannot create work folder", ec.value());
  GRAIN_TRY(check_folder_is_ours(options.work_dir));

  // The hash reads the whole input once; on a fresh ingest it runs beside the scan.
  auto hash = std::async(std::launch::async, [path = options.input] { return hash_input_contents(path); });
  if (std::filesystem::exists(manifest_path(options.work_dir), ec)) {
    auto manifest = read_manifest(options.work_dir);
    GRAIN_TRY(manifest);
    if (manifest.value().is_stage_done("ingest")) {
      auto content_hash = hash.get();
      GRAIN_TRY(content_hash);
      auto size = input_size_bytes(options.input);
      GRAIN_TRY(size);
      const InputRecord input{options.input.string(), size.value(), content_hash.value()};
      return check_finished(options, std::move(manifest).value(), input);
    }
  }
  if (Status s = clean_folder(options.work_dir); !s.ok()) {
    hash.wait();
    return s.error();
  }
  Result<IngestReport> report = run_passes(options, hash, start);
  if (hash.valid()) hash.wait();  // a pass failed before the scan finished
  if (!report.ok()) {
    // A stopped or failed ingest starts over: its bucket files are of no use, and may hold the disk's room.
    std::filesystem::remove_all(detail::tmp_dir(options.work_dir), ec);
  }
  return report;
}

}  // namespace grain::streaming
