// export_mesh: tiles streamed in order into StlWriter or PlyWriter; global PLY indices from prefix sums of owned counts.
#include "grain/streaming/export.hpp"

#include <algorithm>
#include <cctype>
#include <string>
#include <vector>

#include "grain/io/ply_writer.hpp"
#include "grain/io/stl_writer.hpp"
#include "stage_support.hpp"

namespace grain::streaming {

namespace {

constexpr std::size_t kStlChunk = std::size_t{1} << 14;

Result<ExportReport> export_stl(TileStore& store, const ExportOptions& options) {
  if (store.manifest().counts.triangles > io::StlWriter::kMaxTriangles) {
    return error_in(ErrorCode::TooLarge, options.output.string(),
                    std::to_string(store.manifest().counts.triangles) + " triangles do not fit a binary STL");
  }
  auto writer = io::StlWriter::create(options.output);
  GRAIN_TRY(writer);
  std::vector<Triangle> chunk;
  chunk.reserve(kStlChunk);
  detail::PhaseProgress progress(options.on_progress, "write", store.tile_count(), "tiles");
  for (TileId id = 0; id < store.tile_count(); ++id) {
    auto tile = store.tile(id);
    GRAIN_TRY(tile);
    const Tile& t = *tile.value();
    for (const auto& refs : t.triangles) {
      chunk.push_back({{t.position(refs[0]), t.position(refs[1]), t.position(refs[2])}});
      if (chunk.size() == kStlChunk) {
        GRAIN_TRY(writer.value().write(chunk));
        chunk.clear();
      }
    }
    progress.advance();
  }
  GRAIN_TRY(writer.value().write(chunk));
  GRAIN_TRY(writer.value().finish());
  progress.finish();
  return ExportReport{.triangles = writer.value().triangles_written(), .vertices = 0, .normal_stream = nullptr};
}

// The normal stream every tile must carry: smoothed_normal when the first tile has it, else normal.
Result<const char*> choose_normal_stream(TileStore& store) {
  auto first = store.tile(0);
  GRAIN_TRY(first);
  for (const char* name : {"smoothed_normal", "normal"}) {
    if (first.value()->vertex_attribute<Vec3f>(name)) return name;
  }
  return error_in(ErrorCode::InvalidArgument, store.work_dir().string(),
                  "--normals: the tiles carry no 'smoothed_normal' or 'normal' vertex stream (run grain normals first)");
}

Status write_ply_vertices(TileStore& store, io::PlyWriter& writer, const char* normal_stream,
                          const ProgressCallback& on_progress) {
  detail::PhaseProgress progress(on_progress, "vertices", store.tile_count(), "tiles");
  for (TileId id = 0; id < store.tile_count(); ++id) {
    auto tile = store.tile(id);
    GRAIN_TRY(tile);
    const Tile& t = *tile.value();
    std::optional<std::span<const Vec3f>> normals;
    if (normal_stream != nullptr) {
      normals = t.vertex_attribute<Vec3f>(normal_stream);
      if (!normals) {
        return error_in(ErrorCode::InvalidArgument, store.tile_path(id).string(),
                        std::string("has no '") + normal_stream + "' vertex stream, which tile 0 has");
      }
    }
    for (std::uint32_t v = 0; v < t.owned_count(); ++v) {
      if (normals) {
        const Vec3f n = (*normals)[v];
        const io::PlyValue values[3] = {n.x, n.y, n.z};
        GRAIN_TRY(writer.write_vertex(t.owned_positions[v], values));
      } else {
        GRAIN_TRY(writer.write_vertex(t.owned_positions[v]));
      }
    }
    progress.advance();
  }
  progress.finish();
  return {};
}

// The faces, then the file's finish (flush, sync, rename) within the same phase.
Status write_ply_faces(TileStore& store, io::PlyWriter& writer, const std::vector<std::uint64_t>& first_index,
                       const ProgressCallback& on_progress) {
  detail::PhaseProgress progress(on_progress, "faces", store.tile_count(), "tiles");
  for (TileId id = 0; id < store.tile_count(); ++id) {
    auto tile = store.tile(id);
    GRAIN_TRY(tile);
    const Tile& t = *tile.value();
    const auto global = [&](std::uint32_t ref) {
      const GlobalVertexId g = t.global_id(ref);
      return static_cast<std::uint32_t>(first_index[g.tile()] + g.local());
    };
    for (const auto& refs : t.triangles) GRAIN_TRY(writer.write_face({global(refs[0]), global(refs[1]), global(refs[2])}));
    progress.advance();
  }
  GRAIN_TRY(writer.finish());
  progress.finish();
  return {};
}

Result<ExportReport> export_ply(TileStore& store, const ExportOptions& options) {
  const WorkManifest& m = store.manifest();
  std::vector<std::uint64_t> first_index(m.tiles.size() + 1, 0);
  for (std::size_t i = 0; i < m.tiles.size(); ++i) first_index[i + 1] = first_index[i] + m.tiles[i].owned_vertices;
  const char* normal_stream = nullptr;
  if (options.normals) {
    auto chosen = choose_normal_stream(store);
    GRAIN_TRY(chosen);
    normal_stream = chosen.value();
  }
  io::PlyWriteOptions ply{.vertex_count = first_index.back(), .face_count = m.counts.triangles,
                          .vertex_properties = {}, .face_properties = {}, .comments = {}};
  if (normal_stream != nullptr) {
    ply.vertex_properties = {{"nx", io::PlyValueType::Float32}, {"ny", io::PlyValueType::Float32},
                             {"nz", io::PlyValueType::Float32}};
  }
  ply.comments.push_back("exported from work folder " + store.work_dir().filename().string());
  auto writer = io::PlyWriter::create(options.output, std::move(ply));
  GRAIN_TRY(writer);
  GRAIN_TRY(write_ply_vertices(store, writer.value(), normal_stream, options.on_progress));
  GRAIN_TRY(write_ply_faces(store, writer.value(), first_index, options.on_progress));
  return ExportReport{.triangles = writer.value().faces_written(), .vertices = writer.value().vertices_written(),
                      .normal_stream = normal_stream};
}

}  // namespace

Result<ExportFormat> export_format_for(const std::filesystem::path& output) {
  std::string ext = output.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (ext == ".stl") return ExportFormat::Stl;
  if (ext == ".ply") return ExportFormat::Ply;
  return error_in(ErrorCode::InvalidArgument, output.string(), "output must end in .stl or .ply");
}

Result<ExportReport> export_mesh(TileStore& store, const ExportOptions& options) {
  if (options.format == ExportFormat::Stl) {
    if (options.normals) {
      return error_in(ErrorCode::InvalidArgument, options.output.string(),
                      "--normals needs a .ply output (binary STL has no vertex normals)");
    }
    return export_stl(store, options);
  }
  return export_ply(store, options);
}

}  // namespace grain::streaming
