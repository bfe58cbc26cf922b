// write_mesh: tiles streamed in order into StlWriter or PlyWriter; global PLY indices from prefix sums of owned
// counts. export_mesh feeds it the store's tiles.
#include "grain/streaming/export.hpp"

#include <algorithm>
#include <cctype>
#include <future>
#include <string>
#include <vector>

#include "grain/streaming/tile_mesh_writer.hpp"
#include "grain/io/ply_writer.hpp"
#include "grain/io/stl_writer.hpp"
#include "grain/streaming/normals.hpp"
#include "grain/streaming/stage_support.hpp"

namespace grain::streaming {

namespace detail {

namespace {

constexpr std::size_t kStlChunk = std::size_t{1} << 14;

// A source's tiles in id order, each read and decoded on a thread of its own while the one before it is written.
// Two tiles are held at a time.
class TilesInOrder {
 public:
  explicit TilesInOrder(const TileSource& source) : source_(source) {
    if (source_.tile_count > 0) start(0);
  }
  /// Tile `id`; ids must come 0, 1, 2, ...
  Result<std::shared_ptr<const Tile>> get(TileId id) {
    Result<std::shared_ptr<const Tile>> tile = next_.get();
    if (tile.ok() && id + 1 < source_.tile_count) start(id + 1);
    return tile;
  }

 private:
  void start(TileId id) {
    next_ = std::async(std::launch::async, [&source = source_, id] { return source.load(id); });
  }
  const TileSource& source_;
  std::future<Result<std::shared_ptr<const Tile>>> next_;
};

Status check_cancelled(const MeshWriteOptions& options) {
  if (options.is_cancelled && options.is_cancelled()) return Error{ErrorCode::Cancelled, "writing the mesh cancelled"};
  return {};
}

Result<ExportReport> write_stl(const TileSource& source, const MeshWriteOptions& options) {
  if (source.triangles > io::StlWriter::kMaxTriangles) {
    return error_in(ErrorCode::TooLarge, options.output.string(),
                    std::to_string(source.triangles) + " triangles do not fit a binary STL");
  }
  auto writer = io::StlWriter::create(options.output);
  GRAIN_TRY(writer);
  std::vector<Triangle> chunk;
  chunk.reserve(kStlChunk);
  PhaseProgress progress(options.on_progress, "write", source.tile_count, "tiles");
  TilesInOrder tiles(source);
  for (TileId id = 0; id < source.tile_count; ++id) {
    GRAIN_TRY(check_cancelled(options));
    auto tile = tiles.get(id);
    GRAIN_TRY(tile);
    const Tile& t = *tile.value();
    for (const auto& refs : t.triangles) {
      chunk.push_back({{t.position(refs[0]), t.position(refs[1]), t.position(refs[2])}});
      if (chunk.size() == kStlChunk) {
        GRAIN_TRY(writer.value().write(chunk));
        chunk.clear();
      }
    }
    if (options.on_tile) options.on_tile(t);
    progress.advance();
  }
  GRAIN_TRY(writer.value().write(chunk));
  GRAIN_TRY(writer.value().finish());
  progress.finish();
  return ExportReport{.triangles = writer.value().triangles_written(), .vertices = 0, .normal_stream = nullptr};
}

Error missing_stream(const TileSource& source, TileId id, const char* name, const char* domain) {
  std::string message("has no '");
  message.append(name).append("' ").append(domain).append(" stream");
  return error_in(ErrorCode::InvalidArgument, source.describe(id), message);
}

Status write_ply_vertices(const TileSource& source, const MeshWriteOptions& options, io::PlyWriter& writer) {
  std::vector<io::PlyValue> values;
  PhaseProgress progress(options.on_progress, "vertices", source.tile_count, "tiles");
  TilesInOrder tiles(source);
  for (TileId id = 0; id < source.tile_count; ++id) {
    GRAIN_TRY(check_cancelled(options));
    auto tile = tiles.get(id);
    GRAIN_TRY(tile);
    const Tile& t = *tile.value();
    std::optional<std::span<const Vec3f>> normals;
    std::optional<std::span<const float>> heights;
    if (options.normal_stream != nullptr) {
      normals = t.vertex_attribute<Vec3f>(options.normal_stream);
      if (!normals) return missing_stream(source, id, options.normal_stream, "vertex");
    }
    if (options.height_stream != nullptr) {
      heights = t.vertex_attribute<float>(options.height_stream);
      if (!heights) return missing_stream(source, id, options.height_stream, "vertex");
    }
    for (std::uint32_t v = 0; v < t.owned_count(); ++v) {
      values.clear();
      if (normals) values.insert(values.end(), {(*normals)[v].x, (*normals)[v].y, (*normals)[v].z});
      if (heights) values.emplace_back((*heights)[v]);
      GRAIN_TRY(writer.write_vertex(t.owned_positions[v], values));
    }
    progress.advance();
  }
  progress.finish();
  return {};
}

// The faces, then the file's finish (flush, sync, rename) within the same phase.
Status write_ply_faces(const TileSource& source, const MeshWriteOptions& options, io::PlyWriter& writer,
                       const std::vector<std::uint64_t>& first_index) {
  PhaseProgress progress(options.on_progress, "faces", source.tile_count, "tiles");
  TilesInOrder tiles(source);
  for (TileId id = 0; id < source.tile_count; ++id) {
    GRAIN_TRY(check_cancelled(options));
    auto tile = tiles.get(id);
    GRAIN_TRY(tile);
    const Tile& t = *tile.value();
    std::optional<std::span<const std::int32_t>> regions;
    if (options.region_stream != nullptr) {
      regions = t.triangle_attribute<std::int32_t>(options.region_stream);
      if (!regions) return missing_stream(source, id, options.region_stream, "triangle");
    }
    const auto global = [&](std::uint32_t ref) {
      const GlobalVertexId g = t.global_id(ref);
      return static_cast<std::uint32_t>(first_index[g.tile()] + g.local());
    };
    for (std::size_t i = 0; i < t.triangles.size(); ++i) {
      const auto& refs = t.triangles[i];
      const io::PlyValue region[1] = {regions ? (*regions)[i] : 0};
      GRAIN_TRY(writer.write_face({global(refs[0]), global(refs[1]), global(refs[2])},
                                  regions ? std::span<const io::PlyValue>(region) : std::span<const io::PlyValue>()));
    }
    if (options.on_tile) options.on_tile(t);
    progress.advance();
  }
  GRAIN_TRY(writer.finish());
  progress.finish();
  return {};
}

io::PlyWriteOptions ply_layout(const TileSource& source, const MeshWriteOptions& options, std::uint64_t vertices) {
  io::PlyWriteOptions ply{.vertex_count = vertices,
                          .face_count = source.triangles,
                          .vertex_properties = {},
                          .face_properties = {},
                          .comments = {}};
  if (options.normal_stream != nullptr) {
    ply.vertex_properties = {
        {"nx", io::PlyValueType::Float32}, {"ny", io::PlyValueType::Float32}, {"nz", io::PlyValueType::Float32}};
  }
  if (options.height_stream != nullptr) ply.vertex_properties.push_back({"height", io::PlyValueType::Float32});
  if (options.region_stream != nullptr) ply.face_properties.push_back({"region", io::PlyValueType::Int32});
  if (!source.comment.empty()) ply.comments.push_back(source.comment);
  return ply;
}

Result<ExportReport> write_ply(const TileSource& source, const MeshWriteOptions& options) {
  std::vector<std::uint64_t> first_index(source.tile_count + std::size_t{1}, 0);
  for (std::size_t i = 0; i < source.tile_count; ++i) first_index[i + 1] = first_index[i] + source.owned_vertices[i];
  if (first_index.back() > std::uint64_t{0xffffffffu}) {
    return error_in(ErrorCode::TooLarge, options.output.string(),
                    std::to_string(first_index.back()) + " vertices do not fit 32-bit PLY indices");
  }
  auto writer = io::PlyWriter::create(options.output, ply_layout(source, options, first_index.back()));
  GRAIN_TRY(writer);
  GRAIN_TRY(write_ply_vertices(source, options, writer.value()));
  GRAIN_TRY(write_ply_faces(source, options, writer.value(), first_index));
  return ExportReport{.triangles = writer.value().faces_written(),
                      .vertices = writer.value().vertices_written(),
                      .normal_stream = options.normal_stream};
}

}  // namespace

Result<ExportReport> write_mesh(const TileSource& source, const MeshWriteOptions& options) {
  if (options.format == ExportFormat::Stl) return write_stl(source, options);
  return write_ply(source, options);
}

}  // namespace detail

namespace {

// The normal stream every tile must carry: smoothed_normal when the first tile has it, else normal.
Result<const char*> choose_normal_stream(TileStore& store) {
  auto first = store.tile(0);
  GRAIN_TRY(first);
  for (const char* name : {"smoothed_normal", "normal"}) {
    if (first.value()->vertex_attribute<Vec3f>(name)) return name;
  }
  return stage_missing_in(
      ErrorCode::InvalidArgument, store.work_dir().string(),
      "`normals`: the tiles carry no 'smoothed_normal' or 'normal' vertex stream (made by the normals stage)",
      kNormalsStage);
}

detail::TileSource store_source(TileStore& store) {
  const WorkManifest& m = store.manifest();
  detail::TileSource source;
  source.tile_count = store.tile_count();
  for (const TileRecord& t : m.tiles) source.owned_vertices.push_back(t.owned_vertices);
  source.triangles = m.counts.triangles;
  source.load = [&store](TileId id) { return store.tile(id); };
  source.describe = [&store](TileId id) { return store.tile_path(id).string(); };
  source.comment = "exported from work folder " + store.work_dir().filename().string();
  return source;
}

}  // namespace

Result<ExportFormat> export_format_for(const std::filesystem::path& output) {
  std::string ext = output.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (ext == ".stl") return ExportFormat::Stl;
  if (ext == ".ply") return ExportFormat::Ply;
  return error_in(ErrorCode::InvalidArgument, output.string(), "output must end in .stl or .ply");
}

Result<ExportReport> export_mesh(TileStore& store, const ExportOptions& options) {
  detail::MeshWriteOptions write;
  write.output = options.output;
  write.format = options.format;
  write.on_progress = options.on_progress;
  write.is_cancelled = options.is_cancelled;
  if (options.normals) {
    if (options.format == ExportFormat::Stl) {
      return error_in(ErrorCode::InvalidArgument, options.output.string(),
                      "`normals` needs a .ply output (binary STL has no vertex normals)");
    }
    auto chosen = choose_normal_stream(store);
    GRAIN_TRY(chosen);
    write.normal_stream = chosen.value();
  }
  return detail::write_mesh(store_source(store), write);
}

}  // namespace grain::streaming
