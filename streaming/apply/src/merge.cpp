// merge_applied: the displaced tiles of a fully applied folder, checked to share one set of parameters, streamed in
// tile order through the mesh writer that export uses.
#include <chrono>

#include "apply_internal.hpp"
#include "grain/streaming/label.hpp"
#include "grain/streaming/merge.hpp"
#include "grain/streaming/stage_support.hpp"
#include "grain/streaming/tile_codec.hpp"
#include "grain/streaming/tile_mesh_writer.hpp"
#include "grain/streaming/tile_store.hpp"

namespace grain::streaming {

namespace {

// The records of every tile, which must all exist and agree with tile 0's parameters.
Status read_all_records(const TileStore& store, MergeReport& report) {
  const std::filesystem::path& dir = store.work_dir();
  for (TileId id = 0; id < store.tile_count(); ++id) {
    auto record = read_applied_record(dir, id);
    if (!record.ok()) {
      if (record.error().code != ErrorCode::Io) return record.error();
      return stage_missing_in(ErrorCode::InvalidArgument, applied_tile_path(dir, id).string(),
                              "tile " + std::to_string(id) + " is not applied: the apply stage has not run for it",
                              kApplyStage);
    }
    if (id == 0) {
      report.parameters = record.value().parameters;
    } else if (!(record.value().parameters == report.parameters)) {
      return error_in(ErrorCode::InvalidArgument, apply_detail::applied_record_path(dir, id).string(),
                      "tile " + std::to_string(id) + " was applied with other parameters (or another plan) than tile "
                      "0; apply again with one set");
    }
    report.figures.add(record.value().figures);
  }
  return {};
}

}  // namespace

Result<MergeReport> merge_applied(const MergeOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  if (options.format == ExportFormat::Stl && (options.height_attribute || options.region_attribute)) {
    return error_in(ErrorCode::InvalidArgument, options.output.string(),
                    std::string(options.height_attribute ? "`height_attribute`" : "`region_attribute`") +
                        " needs a .ply output (binary STL has no vertex or face properties)");
  }
  auto store = TileStore::open(options.work_dir, kMinApplyMemoryBytes);
  GRAIN_TRY(store);
  MergeReport report;
  GRAIN_TRY(read_all_records(store.value(), report));
  const std::filesystem::path dir = options.work_dir;
  detail::TileSource source;
  source.tile_count = store.value().tile_count();
  for (const TileRecord& t : store.value().manifest().tiles) source.owned_vertices.push_back(t.owned_vertices);
  source.triangles = store.value().manifest().counts.triangles;
  const WorkManifest& manifest = store.value().manifest();
  source.load = [dir, &manifest](TileId id) -> Result<std::shared_ptr<const Tile>> {
    auto tile = apply_detail::read_displaced_tile(dir, id, manifest.tiles[id]);
    GRAIN_TRY(tile);
    return std::shared_ptr<const Tile>(std::make_shared<Tile>(std::move(tile).value()));
  };
  source.describe = [dir](TileId id) { return applied_tile_path(dir, id).string(); };
  source.comment = "grained by grain from work folder " + dir.filename().string();
  const detail::MeshWriteOptions write{
      .output = options.output,
      .format = options.format,
      .normal_stream = nullptr,
      .height_stream = options.height_attribute ? kDisplacementStream.data() : nullptr,
      .region_stream = options.region_attribute ? kRegionStream.data() : nullptr,
      .on_tile = options.on_tile,
      .on_progress = options.on_progress,
      .is_cancelled = options.is_cancelled};
  auto written = detail::write_mesh(source, write);
  GRAIN_TRY(written);
  report.written = written.value();
  report.seconds = detail::seconds_since(start);
  return report;
}

namespace apply_detail {

Result<Tile> read_displaced_tile(const std::filesystem::path& work_dir, TileId id, const TileRecord& expected) {
  auto tile = read_tile_file(applied_tile_path(work_dir, id));
  GRAIN_TRY(tile);
  const Tile& t = tile.value();
  if (t.id != id || t.owned_count() != expected.owned_vertices || t.triangle_count() != expected.triangles) {
    return error_in(ErrorCode::Malformed, applied_tile_path(work_dir, id).string(),
                    "is not the displaced copy of tile " + std::to_string(id) + " (its id or counts differ)");
  }
  return tile;
}

}  // namespace apply_detail

}  // namespace grain::streaming
