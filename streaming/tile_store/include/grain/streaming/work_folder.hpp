// Where everything lives in a work folder: the manifest, the tiles and each stage's record and outputs. One table of
// paths, so a stage that must drop another stage's output (a new labelling drops the plan) needs no stage's code.
#pragma once

#include <filesystem>
#include <string>

#include "grain/streaming/tile.hpp"

namespace grain::streaming {

/// DIR/manifest.json.
std::filesystem::path manifest_path(const std::filesystem::path& work_dir);
/// DIR/tiles: the tiles and the records that describe them, so a new ingest, which replaces the folder, drops all.
std::filesystem::path tiles_dir(const std::filesystem::path& work_dir);
/// A tile's number in file names: the id as six digits or more ("000042").
std::string tile_number(TileId id);
/// DIR/tiles/NNNNNN.tile: tile `id`.
std::filesystem::path tile_file_path(const std::filesystem::path& work_dir, TileId id);
/// DIR/tiles/normals.json: the normals stage's record.
std::filesystem::path normals_record_path(const std::filesystem::path& work_dir);
/// DIR/tiles/regions.json: the label stage's region table.
std::filesystem::path regions_path(const std::filesystem::path& work_dir);
/// DIR/tiles/plan.json: the plan stage's record.
std::filesystem::path plan_path(const std::filesystem::path& work_dir);
/// DIR/tiles/elements: the elements stage's shapes (shapes.bin) and each tile's instances (NNNNNN.bin).
std::filesystem::path elements_dir(const std::filesystem::path& work_dir);
/// DIR/tiles/elements.json: the elements stage's record.
std::filesystem::path elements_record_path(const std::filesystem::path& work_dir);
/// DIR/tiles/applied: the displaced tiles (NNNNNN.tile, the tile codec) and their records (NNNNNN.json). Inside
/// DIR/tiles, so a new ingest drops them; a new plan makes them stale (the plan's hash is in every record).
std::filesystem::path applied_dir(const std::filesystem::path& work_dir);
/// DIR/tiles/creases.bin: the input's crease field that apply's seam measure uses, found once per folder (it
/// depends on the geometry alone, which ingest fixes), so each apply task of a split run reads it instead.
std::filesystem::path crease_field_path(const std::filesystem::path& work_dir);
/// DIR/tiles/applied/NNNNNN.tile: displaced tile `id` (read it with read_tile_file()).
std::filesystem::path applied_tile_path(const std::filesystem::path& work_dir, TileId id);

}  // namespace grain::streaming
