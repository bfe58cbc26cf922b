// The work folder's manifest as JSON (nlohmann::json): writing through io::AtomicFile, strict reading with messages
// that name the file and the key.
#include "grain/streaming/manifest.hpp"

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "grain/io/atomic_file.hpp"

namespace grain::streaming {

namespace {

using nlohmann::ordered_json;

constexpr const char* kFormatName = "grain work folder";

ordered_json vec_json(Vec3f v) {
  return ordered_json::array({static_cast<double>(v.x), static_cast<double>(v.y), static_cast<double>(v.z)});
}
ordered_json box_json(const Box3f& box) { return {{"min", vec_json(box.min)}, {"max", vec_json(box.max)}}; }

std::string hex64(std::uint64_t v) {
  char text[17];
  std::snprintf(text, sizeof text, "%016llx", static_cast<unsigned long long>(v));
  return text;
}

ordered_json manifest_json(const WorkManifest& m) {
  ordered_json splits = ordered_json::array();
  for (const KdSplit& s : m.partition.splits()) splits.push_back({s.axis, static_cast<double>(s.value)});
  ordered_json tiles = ordered_json::array();
  for (const TileRecord& t : m.tiles) {
    tiles.push_back({{"id", t.id},
                     {"bounds", box_json(t.bounds)},
                     {"triangles", t.triangles},
                     {"owned_vertices", t.owned_vertices},
                     {"ghosts", t.ghosts},
                     {"bytes", t.bytes}});
  }
  ordered_json stages = ordered_json::object();
  for (const auto& [name, s] : m.stages) {
    stages[name] = {{"done", s.done}, {"seconds", s.seconds}, {"peak_rss_bytes", s.peak_rss_bytes}};
  }
  const IngestParameters& p = m.parameters;
  return {{"format", kFormatName},
          {"version", kManifestVersion},
          {"input", {{"path", m.input.path}, {"size", m.input.size_bytes}, {"content_hash", hex64(m.input.content_hash)}}},
          {"parameters",
           {{"edge_mm", p.edge_length_mm ? ordered_json(*p.edge_length_mm) : ordered_json(nullptr)},
            {"units", p.units},
            {"weld_tolerance_mm", p.weld_tolerance_mm},
            {"tile_triangles", p.tile_triangles},
            {"drop_nonfinite", p.drop_nonfinite}}},
          {"bbox", box_json(m.bbox)},
          {"partition",
           {{"leaf_count", m.partition.leaf_count()}, {"root", box_json(m.partition.root_box())}, {"splits", splits}}},
          {"tiles", tiles},
          {"counts",
           {{"input_triangles", m.counts.input_triangles},
            {"triangles", m.counts.triangles},
            {"vertices", m.counts.vertices},
            {"merged_corners", m.counts.merged_corners},
            {"collapsed_dropped", m.counts.collapsed_dropped},
            {"nonfinite_dropped", m.counts.nonfinite_dropped}}},
          {"stages", stages}};
}

// Strict field access: every failure names the file and the key's full path ("tiles[3].bytes").
class Fields {
 public:
  explicit Fields(std::string source) : source_(std::move(source)) {}

  Error bad(const std::string& key, const std::string& what) const {
    return error_in(ErrorCode::Malformed, source_, "'" + key + "' " + what);
  }

  Result<const ordered_json*> member(const ordered_json& object, const std::string& context, const char* key) const {
    const std::string name = context.empty() ? key : context + "." + key;
    if (!object.is_object()) return bad(context, "must be an object");
    const auto it = object.find(key);
    if (it == object.end()) return error_in(ErrorCode::Malformed, source_, "missing key '" + name + "'");
    return &*it;
  }

  Result<std::uint64_t> u64(const ordered_json& object, const std::string& context, const char* key) const {
    auto v = member(object, context, key);
    GRAIN_TRY(v);
    if (!v.value()->is_number_unsigned()) return bad(join(context, key), "must be an unsigned integer");
    return v.value()->get<std::uint64_t>();
  }

  Result<std::uint32_t> u32(const ordered_json& object, const std::string& context, const char* key) const {
    auto v = u64(object, context, key);
    GRAIN_TRY(v);
    if (v.value() > 0xFFFFFFFFull) return bad(join(context, key), "is above 2^32 - 1");
    return static_cast<std::uint32_t>(v.value());
  }

  Result<double> number(const ordered_json& object, const std::string& context, const char* key) const {
    auto v = member(object, context, key);
    GRAIN_TRY(v);
    if (!v.value()->is_number()) return bad(join(context, key), "must be a number");
    return v.value()->get<double>();
  }

  Result<bool> boolean(const ordered_json& object, const std::string& context, const char* key) const {
    auto v = member(object, context, key);
    GRAIN_TRY(v);
    if (!v.value()->is_boolean()) return bad(join(context, key), "must be true or false");
    return v.value()->get<bool>();
  }

  Result<std::string> string(const ordered_json& object, const std::string& context, const char* key) const {
    auto v = member(object, context, key);
    GRAIN_TRY(v);
    if (!v.value()->is_string()) return bad(join(context, key), "must be a string");
    return v.value()->get<std::string>();
  }

  // A float stored as a JSON number must come back bit for bit: its decimal must be exactly a float.
  Result<float> exact_float(const ordered_json& value, const std::string& key) const {
    if (!value.is_number()) return bad(key, "must be a number");
    const double d = value.get<double>();
    const auto f = static_cast<float>(d);
    if (!std::isfinite(d) || static_cast<double>(f) != d) return bad(key, "is not exactly a finite float");
    return f;
  }

  Result<Vec3f> vec3(const ordered_json& object, const std::string& context, const char* key) const {
    auto v = member(object, context, key);
    GRAIN_TRY(v);
    const std::string name = join(context, key);
    if (!v.value()->is_array() || v.value()->size() != 3) return bad(name, "must be an array of 3 numbers");
    Vec3f out;
    for (int a = 0; a < 3; ++a) {
      auto c = exact_float((*v.value())[static_cast<std::size_t>(a)], name + "[" + std::to_string(a) + "]");
      GRAIN_TRY(c);
      out[a] = c.value();
    }
    return out;
  }

  Result<Box3f> box(const ordered_json& object, const std::string& context, const char* key) const {
    auto v = member(object, context, key);
    GRAIN_TRY(v);
    const std::string name = join(context, key);
    auto lo = vec3(*v.value(), name, "min");
    GRAIN_TRY(lo);
    auto hi = vec3(*v.value(), name, "max");
    GRAIN_TRY(hi);
    return Box3f{lo.value(), hi.value()};
  }

  static std::string join(const std::string& context, const char* key) {
    return context.empty() ? std::string(key) : context + "." + key;
  }
  const std::string& source() const { return source_; }

 private:
  std::string source_;
};

Status read_input(const Fields& f, const ordered_json& root, InputRecord& out) {
  auto input = f.member(root, "", "input");
  GRAIN_TRY(input);
  const ordered_json& j = *input.value();
  auto path = f.string(j, "input", "path");
  GRAIN_TRY(path);
  auto size = f.u64(j, "input", "size");
  GRAIN_TRY(size);
  auto hash = f.string(j, "input", "content_hash");
  GRAIN_TRY(hash);
  const std::string& h = hash.value();
  if (h.size() != 16 || h.find_first_not_of("0123456789abcdef") != std::string::npos) {
    return f.bad("input.content_hash", "must be 16 lowercase hex digits");
  }
  out = {path.value(), size.value(), std::stoull(h, nullptr, 16)};
  return {};
}

Status read_parameters(const Fields& f, const ordered_json& root, IngestParameters& out) {
  auto params = f.member(root, "", "parameters");
  GRAIN_TRY(params);
  const ordered_json& j = *params.value();
  auto edge = f.member(j, "parameters", "edge_mm");
  GRAIN_TRY(edge);
  if (edge.value()->is_null()) {
    out.edge_length_mm.reset();
  } else {
    auto e = f.number(j, "parameters", "edge_mm");
    GRAIN_TRY(e);
    out.edge_length_mm = e.value();
  }
  auto units = f.string(j, "parameters", "units");
  GRAIN_TRY(units);
  auto tolerance = f.number(j, "parameters", "weld_tolerance_mm");
  GRAIN_TRY(tolerance);
  auto tile_triangles = f.u32(j, "parameters", "tile_triangles");
  GRAIN_TRY(tile_triangles);
  auto drop = f.boolean(j, "parameters", "drop_nonfinite");
  GRAIN_TRY(drop);
  out.units = units.value();
  out.weld_tolerance_mm = tolerance.value();
  out.tile_triangles = tile_triangles.value();
  out.drop_nonfinite = drop.value();
  return {};
}

Result<KdPartition> read_partition(const Fields& f, const ordered_json& root) {
  auto part = f.member(root, "", "partition");
  GRAIN_TRY(part);
  const ordered_json& j = *part.value();
  auto leaves = f.u32(j, "partition", "leaf_count");
  GRAIN_TRY(leaves);
  auto box = f.box(j, "partition", "root");
  GRAIN_TRY(box);
  auto list = f.member(j, "partition", "splits");
  GRAIN_TRY(list);
  if (!list.value()->is_array()) return f.bad("partition.splits", "must be an array");
  std::vector<KdSplit> splits;
  splits.reserve(list.value()->size());
  for (std::size_t i = 0; i < list.value()->size(); ++i) {
    const ordered_json& s = (*list.value())[i];
    const std::string name = "partition.splits[" + std::to_string(i) + "]";
    if (!s.is_array() || s.size() != 2 || !s[0].is_number_unsigned() || s[0].get<std::uint64_t>() > 2) {
      return f.bad(name, "must be [axis 0..2, value]");
    }
    auto value = f.exact_float(s[1], name + "[1]");
    GRAIN_TRY(value);
    splits.push_back({static_cast<std::uint8_t>(s[0].get<std::uint64_t>()), value.value()});
  }
  auto partition = KdPartition::from_splits(box.value(), leaves.value(), std::move(splits));
  if (!partition.ok()) return error_in(ErrorCode::Malformed, f.source(), partition.error().message);
  return partition;
}

Status read_tiles(const Fields& f, const ordered_json& root, WorkManifest& m) {
  auto list = f.member(root, "", "tiles");
  GRAIN_TRY(list);
  if (!list.value()->is_array()) return f.bad("tiles", "must be an array");
  if (list.value()->size() != m.partition.leaf_count()) {
    return f.bad("tiles", "lists " + std::to_string(list.value()->size()) + " tiles for a partition of " +
                              std::to_string(m.partition.leaf_count()) + " leaves");
  }
  m.tiles.resize(list.value()->size());
  for (std::size_t i = 0; i < m.tiles.size(); ++i) {
    const ordered_json& j = (*list.value())[i];
    const std::string ctx = "tiles[" + std::to_string(i) + "]";
    TileRecord& t = m.tiles[i];
    auto id = f.u32(j, ctx, "id");
    GRAIN_TRY(id);
    if (id.value() != i) return f.bad(ctx + ".id", "is " + std::to_string(id.value()) + ", expected " + std::to_string(i));
    auto bounds = f.box(j, ctx, "bounds");
    GRAIN_TRY(bounds);
    if (!(bounds.value() == m.partition.leaf_box(id.value()))) return f.bad(ctx + ".bounds", "differ from the partition's leaf box");
    auto triangles = f.u32(j, ctx, "triangles");
    GRAIN_TRY(triangles);
    auto owned = f.u32(j, ctx, "owned_vertices");
    GRAIN_TRY(owned);
    auto ghosts = f.u32(j, ctx, "ghosts");
    GRAIN_TRY(ghosts);
    auto bytes = f.u64(j, ctx, "bytes");
    GRAIN_TRY(bytes);
    t = {id.value(), bounds.value(), triangles.value(), owned.value(), ghosts.value(), bytes.value()};
  }
  return {};
}

Status read_counts(const Fields& f, const ordered_json& root, WorkManifest& m) {
  auto counts = f.member(root, "", "counts");
  GRAIN_TRY(counts);
  const ordered_json& j = *counts.value();
  IngestCounts& c = m.counts;
  const std::pair<const char*, std::uint64_t*> fields[] = {
      {"input_triangles", &c.input_triangles}, {"triangles", &c.triangles},
      {"vertices", &c.vertices},               {"merged_corners", &c.merged_corners},
      {"collapsed_dropped", &c.collapsed_dropped}, {"nonfinite_dropped", &c.nonfinite_dropped}};
  for (const auto& [key, target] : fields) {
    auto v = f.u64(j, "counts", key);
    GRAIN_TRY(v);
    *target = v.value();
  }
  std::uint64_t triangles = 0, vertices = 0;
  for (const TileRecord& t : m.tiles) {
    triangles += t.triangles;
    vertices += t.owned_vertices;
  }
  if (triangles != c.triangles) return f.bad("counts.triangles", "differs from the sum over the tiles");
  if (vertices != c.vertices) return f.bad("counts.vertices", "differs from the sum over the tiles");
  if (c.merged_corners != 3 * c.triangles - c.vertices || c.vertices > 3 * c.triangles) {
    return f.bad("counts.merged_corners", "is not 3 * triangles - vertices");
  }
  return {};
}

Status read_stages(const Fields& f, const ordered_json& root, WorkManifest& m) {
  auto stages = f.member(root, "", "stages");
  GRAIN_TRY(stages);
  if (!stages.value()->is_object()) return f.bad("stages", "must be an object");
  for (const auto& [name, j] : stages.value()->items()) {
    const std::string ctx = "stages." + name;
    auto done = f.boolean(j, ctx, "done");
    GRAIN_TRY(done);
    auto seconds = f.number(j, ctx, "seconds");
    GRAIN_TRY(seconds);
    auto rss = f.u64(j, ctx, "peak_rss_bytes");
    GRAIN_TRY(rss);
    m.stages[name] = {done.value(), seconds.value(), rss.value()};
  }
  return {};
}

Result<std::string> read_text(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return io_error(path, "cannot open manifest", errno);
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) return io_error(path, "cannot read manifest", errno);
  return text.str();
}

}  // namespace


Status write_manifest(const std::filesystem::path& work_dir, const WorkManifest& manifest) {
  const std::string text = manifest_json(manifest).dump(1) + "\n";
  auto file = io::AtomicFile::create(manifest_path(work_dir));
  GRAIN_TRY(file);
  GRAIN_TRY(file.value().write(text));
  return file.value().commit();
}

Result<WorkManifest> read_manifest(const std::filesystem::path& work_dir) {
  const std::filesystem::path path = manifest_path(work_dir);
  auto text = read_text(path);
  GRAIN_TRY(text);
  ordered_json root;
  try {
    root = ordered_json::parse(text.value());
  } catch (const ordered_json::parse_error& e) {
    return malformed_at_byte(path.string(), e.byte, "invalid JSON (truncated or corrupt manifest)");
  } catch (const ordered_json::exception& e) {  // a number out of range, say (found by record_reader_fuzz)
    return error_in(ErrorCode::Malformed, path.string(), std::string("invalid JSON: ") + e.what());
  }
  const Fields f(path.string());
  if (!root.is_object()) return error_in(ErrorCode::Malformed, path.string(), "manifest is not a JSON object");
  auto format = f.string(root, "", "format");
  GRAIN_TRY(format);
  if (format.value() != kFormatName) return f.bad("format", "must be \"" + std::string(kFormatName) + "\"");
  auto version = f.u64(root, "", "version");
  GRAIN_TRY(version);
  if (version.value() != kManifestVersion) {
    return error_in(ErrorCode::Unsupported, path.string(),
                    "manifest version " + std::to_string(version.value()) + ", this grain reads version " +
                        std::to_string(kManifestVersion));
  }
  WorkManifest m;
  GRAIN_TRY(read_input(f, root, m.input));
  GRAIN_TRY(read_parameters(f, root, m.parameters));
  auto bbox = f.box(root, "", "bbox");
  GRAIN_TRY(bbox);
  m.bbox = bbox.value();
  auto partition = read_partition(f, root);
  GRAIN_TRY(partition);
  m.partition = std::move(partition).value();
  GRAIN_TRY(read_tiles(f, root, m));
  GRAIN_TRY(read_counts(f, root, m));
  GRAIN_TRY(read_stages(f, root, m));
  return m;
}

}  // namespace grain::streaming
