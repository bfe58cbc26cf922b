// The elements stage's files: DIR/tiles/elements.json, the shapes' height images and each tile's instances (binary,
// little-endian, with a hash of their bytes), and the lookup apply bakes them with.
#include <algorithm>
#include <cmath>
#include <cstring>

#include "element_internal.hpp"
#include "grain/streaming/checked_file.hpp"
#include "grain/streaming/manifest.hpp"
#include "grain/streaming/records.hpp"

namespace grain::streaming {

namespace {

using detail::ordered_json;
constexpr std::uint64_t kRecordVersion = 1;
constexpr char kShapesMagic[8] = {'G', 'R', 'A', 'I', 'N', 'E', 'L', 'S'};
constexpr char kTileMagic[8] = {'G', 'R', 'A', 'I', 'N', 'E', 'L', 'T'};
constexpr std::uint32_t kFileVersion = 1;
constexpr std::size_t kInstanceBytes = 4 + 4 + 8 + 8 + 4 + 4 + 6 * 4;

// Appends values as their little-endian bytes (the project's machines are little-endian, as the tile codec asserts).
class Bytes {
 public:
  template <class T>
  void put(const T& value) {
    const auto* p = reinterpret_cast<const std::byte*>(&value);
    bytes_.insert(bytes_.end(), p, p + sizeof(T));
  }
  void put_raw(std::span<const std::byte> raw) { bytes_.insert(bytes_.end(), raw.begin(), raw.end()); }
  std::vector<std::byte>& bytes() { return bytes_; }

 private:
  std::vector<std::byte> bytes_;
};

// Reads values back, every read checked against the end, every error naming the file and the offset.
class Reader {
 public:
  Reader(std::span<const std::byte> bytes, std::string file) : bytes_(bytes), file_(std::move(file)) {}
  template <class T>
  Result<T> get(const char* what) {
    if (bytes_.size() - at_ < sizeof(T)) return bad(std::string("ends inside ") + what);
    T value;
    std::memcpy(&value, bytes_.data() + at_, sizeof(T));
    at_ += sizeof(T);
    return value;
  }
  Error bad(const std::string& why) const {
    return error_in(ErrorCode::Malformed, file_, "at offset " + std::to_string(at_) + ": " + why);
  }
  void skip(std::size_t bytes) { at_ += std::min(bytes, left()); }
  std::size_t left() const { return bytes_.size() - at_; }

 private:
  std::span<const std::byte> bytes_;
  std::string file_;
  std::size_t at_ = 0;
};

// The file's bytes, hash, magic and version checked (checked_file.hpp).
Result<std::vector<std::byte>> read_checked(const std::filesystem::path& path, const char (&magic)[8]) {
  return detail::read_checked_file(path, magic, kFileVersion, "a grain elements file of its kind");
}

Status write_checked(const std::filesystem::path& path, Bytes& out) {
  return detail::write_checked_file(path, std::move(out.bytes()));
}

ordered_json parameters_json(const ElementsParameters& p) {
  return {{"swatch", p.swatch_path},
          {"swatch_hash", detail::hex64(p.swatch_hash)},
          {"scale", p.scale},
          {"patch_area_mm2", p.patch_area_mm2},
          {"max_area_distortion", p.max_area_distortion},
          {"draft_deg_per_mm", detail::optional_json(p.draft_deg_per_mm)},
          {"tolerance", p.tolerance},
          {"normal_weight", p.normal_weight},
          {"seed", p.seed},
          {"deform", p.deform},
          {"plan_hash", detail::hex64(p.plan_hash)}};
}

ordered_json figures_json(const ElementsFigures& f) {
  const ChartQuiltingReport& q = f.quilting;
  const double matched = static_cast<double>(std::max<std::uint64_t>(1, q.matched_steps));
  return {{"swatch_elements", f.swatch_elements},
          {"element_spacing_mm", f.element_spacing_mm},
          {"window_area_mm2", f.window_area_mm2},
          {"charts", f.charts},
          {"charts_with_elements", f.charts_with_elements},
          {"charts_skipped", f.charts_skipped},
          {"windows", q.windows},
          {"planar_elements", q.planar_elements},
          {"placed", q.placed},
          {"merged", q.merged},
          {"aligned", q.aligned},
          {"refused_outside", q.refused_outside},
          {"refused_distortion", q.refused_distortion},
          {"refused_draft", q.refused_draft},
          {"refused_uneven", q.refused_uneven},
          {"collided", q.collided},
          {"matched_steps", q.matched_steps},
          {"chosen_mismatch_mean", q.chosen_mismatch_sum / matched},
          {"random_mismatch_mean", q.random_mismatch_sum / matched},
          {"shapes", f.shapes},
          {"tile_entries", f.tile_entries},
          {"area_distortion_max", f.area_distortion_max},
          {"footprint_within_5pct", f.footprint_within_5pct},
          {"elements_per_second", f.elements_per_second}};
}

}  // namespace

namespace elements_detail {

std::filesystem::path shapes_path(const std::filesystem::path& work_dir) { return elements_dir(work_dir) / "shapes.bin"; }
std::filesystem::path tile_elements_path(const std::filesystem::path& work_dir, TileId id) {
  return elements_dir(work_dir) / (tile_number(id) + ".bin");
}

Status write_elements_record(const std::filesystem::path& work_dir, const ElementsRecord& r) {
  const ordered_json root = {{"version", kRecordVersion},
                             {"parameters", parameters_json(r.parameters)},
                             {"figures", figures_json(r.figures)},
                             {"seconds", r.seconds},
                             {"peak_rss_bytes", r.peak_rss_bytes}};
  return detail::write_json_record(elements_record_path(work_dir), root);
}

Status write_element_shapes(const std::filesystem::path& work_dir, std::span<const ElementHeightImage> shapes) {
  Bytes out;
  out.put_raw(std::as_bytes(std::span(kShapesMagic)));
  out.put(kFileVersion);
  out.put(static_cast<std::uint64_t>(shapes.size()));
  for (const ElementHeightImage& s : shapes) {
    out.put(s.origin.x);
    out.put(s.origin.y);
    out.put(s.step_mm);
    out.put(s.nx);
    out.put(s.ny);
    out.put_raw(std::as_bytes(std::span(s.heights)));
  }
  return write_checked(shapes_path(work_dir), out);
}

Status write_tile_elements(const std::filesystem::path& work_dir, TileId id, std::span<const ElementInstance> list) {
  Bytes out;
  out.put_raw(std::as_bytes(std::span(kTileMagic)));
  out.put(kFileVersion);
  out.put(id);
  out.put(static_cast<std::uint64_t>(list.size()));
  for (const ElementInstance& e : list) {
    out.put(e.chart);
    out.put(e.shape);
    out.put(e.tx);
    out.put(e.ty);
    out.put(e.depth_lo);
    out.put(e.depth_hi);
    for (const Vec3f& v : {e.box_min, e.box_max}) {
      out.put(v.x);
      out.put(v.y);
      out.put(v.z);
    }
  }
  return write_checked(tile_elements_path(work_dir, id), out);
}

}  // namespace elements_detail

Result<ElementsRecord> read_elements_record(const std::filesystem::path& work_dir) {
  const std::filesystem::path path = elements_record_path(work_dir);
  auto parsed = detail::read_versioned_record(path, "the elements record", kRecordVersion);
  GRAIN_TRY(parsed);
  const ordered_json& root = parsed.value();
  const detail::JsonReader in(path);
  ElementsRecord r;
  auto params = in.member(root, "", "parameters");
  GRAIN_TRY(params);
  const ordered_json& p = *params.value();
  ElementsParameters& q = r.parameters;
  auto swatch = in.text(p, "parameters", "swatch");
  GRAIN_TRY(swatch);
  q.swatch_path = swatch.value();
  auto swatch_hash = in.hash(p, "parameters", "swatch_hash");
  GRAIN_TRY(swatch_hash);
  q.swatch_hash = swatch_hash.value();
  auto plan_hash = in.hash(p, "parameters", "plan_hash");
  GRAIN_TRY(plan_hash);
  q.plan_hash = plan_hash.value();
  GRAIN_TRY(in.fields<double>(p, "parameters", {{"scale", &q.scale}, {"patch_area_mm2", &q.patch_area_mm2},
                                                {"max_area_distortion", &q.max_area_distortion},
                                                {"tolerance", &q.tolerance}, {"normal_weight", &q.normal_weight}}));
  GRAIN_TRY(in.fields<std::optional<double>>(p, "parameters", {{"draft_deg_per_mm", &q.draft_deg_per_mm}}));
  GRAIN_TRY(in.fields<std::uint64_t>(p, "parameters", {{"seed", &q.seed}}));
  GRAIN_TRY(in.fields<bool>(p, "parameters", {{"deform", &q.deform}}));
  auto figures = in.member(root, "", "figures");
  GRAIN_TRY(figures);
  const ordered_json& f = *figures.value();
  ElementsFigures& g = r.figures;
  ChartQuiltingReport& c = g.quilting;
  GRAIN_TRY(in.fields<std::uint64_t>(f, "figures", {
      {"swatch_elements", &g.swatch_elements}, {"charts", &g.charts}, {"charts_with_elements", &g.charts_with_elements},
      {"charts_skipped", &g.charts_skipped},
      {"windows", &c.windows}, {"planar_elements", &c.planar_elements}, {"placed", &c.placed}, {"merged", &c.merged}, {"aligned", &c.aligned},
      {"refused_outside", &c.refused_outside}, {"refused_distortion", &c.refused_distortion},
      {"refused_draft", &c.refused_draft}, {"refused_uneven", &c.refused_uneven}, {"collided", &c.collided},
      {"matched_steps", &c.matched_steps}, {"shapes", &g.shapes}, {"tile_entries", &g.tile_entries}}));
  double chosen = 0, random = 0;
  GRAIN_TRY(in.fields<double>(f, "figures", {
      {"element_spacing_mm", &g.element_spacing_mm}, {"window_area_mm2", &g.window_area_mm2},
      {"chosen_mismatch_mean", &chosen}, {"random_mismatch_mean", &random},
      {"area_distortion_max", &g.area_distortion_max}, {"footprint_within_5pct", &g.footprint_within_5pct},
      {"elements_per_second", &g.elements_per_second}}));
  c.chosen_mismatch_sum = chosen * static_cast<double>(c.matched_steps);
  c.random_mismatch_sum = random * static_cast<double>(c.matched_steps);
  GRAIN_TRY(in.fields<double>(root, "", {{"seconds", &r.seconds}}));
  GRAIN_TRY(in.fields<std::uint64_t>(root, "", {{"peak_rss_bytes", &r.peak_rss_bytes}}));
  return r;
}

Result<std::vector<ElementHeightImage>> read_element_shapes(const std::filesystem::path& work_dir) {
  const std::filesystem::path path = elements_detail::shapes_path(work_dir);
  auto bytes = read_checked(path, kShapesMagic);
  GRAIN_TRY(bytes);
  Reader in(bytes.value(), path.string());
  in.skip(8 + 4);  // the magic and version, checked by read_checked
  auto count = in.get<std::uint64_t>("the count");
  GRAIN_TRY(count);
  std::vector<ElementHeightImage> shapes;
  for (std::uint64_t k = 0; k < count.value(); ++k) {
    ElementHeightImage s;
    auto ox = in.get<double>("a shape's origin");
    GRAIN_TRY(ox);
    auto oy = in.get<double>("a shape's origin");
    GRAIN_TRY(oy);
    auto step = in.get<double>("a shape's step");
    GRAIN_TRY(step);
    auto nx = in.get<std::int32_t>("a shape's size");
    GRAIN_TRY(nx);
    auto ny = in.get<std::int32_t>("a shape's size");
    GRAIN_TRY(ny);
    if (!std::isfinite(ox.value()) || !std::isfinite(oy.value()) || !(step.value() > 0) || !std::isfinite(step.value())) {
      return in.bad("shape " + std::to_string(k) + " has a non-finite origin or a step that is not positive");
    }
    if (nx.value() < 2 || ny.value() < 2 || static_cast<std::uint64_t>(nx.value()) * static_cast<std::uint64_t>(ny.value()) > (1u << 22)) {
      return in.bad("shape " + std::to_string(k) + " has a size outside 2..2^22 samples");
    }
    const std::size_t samples = static_cast<std::size_t>(nx.value()) * static_cast<std::size_t>(ny.value());
    if (in.left() / sizeof(float) < samples) return in.bad("ends inside shape " + std::to_string(k) + "'s samples");
    s.origin = {ox.value(), oy.value()};
    s.step_mm = step.value();
    s.nx = nx.value();
    s.ny = ny.value();
    s.heights.resize(samples);
    for (float& h : s.heights) {
      auto v = in.get<float>("a sample");
      GRAIN_TRY(v);
      if (!(v.value() >= 0) || !std::isfinite(v.value())) return in.bad("a height that is negative or not finite");
      h = v.value();
    }
    shapes.push_back(std::move(s));
  }
  if (in.left() != 0) return in.bad("has bytes after the last shape");
  return shapes;
}

Result<std::vector<ElementInstance>> read_tile_elements(const std::filesystem::path& work_dir, TileId id) {
  const std::filesystem::path path = elements_detail::tile_elements_path(work_dir, id);
  auto bytes = read_checked(path, kTileMagic);
  GRAIN_TRY(bytes);
  Reader in(bytes.value(), path.string());
  in.skip(8 + 4);  // the magic and version, checked by read_checked
  auto tile = in.get<std::uint32_t>("the tile id");
  GRAIN_TRY(tile);
  if (tile.value() != id) return in.bad("holds tile " + std::to_string(tile.value()) + ", not " + std::to_string(id));
  auto count = in.get<std::uint64_t>("the count");
  GRAIN_TRY(count);
  if (count.value() != in.left() / kInstanceBytes || in.left() % kInstanceBytes != 0) {
    return in.bad("the count " + std::to_string(count.value()) + " does not match the " + std::to_string(in.left()) +
                  " bytes of instances");
  }
  std::vector<ElementInstance> list(count.value());
  for (ElementInstance& e : list) {
    auto chart = in.get<std::uint32_t>("an instance");
    auto shape = in.get<std::uint32_t>("an instance");
    auto tx = in.get<double>("an instance");
    auto ty = in.get<double>("an instance");
    auto lo = in.get<float>("an instance");
    auto hi = in.get<float>("an instance");
    std::array<float, 6> box{};
    for (float& b : box) b = in.get<float>("an instance").value();
    e = {chart.value(), shape.value(), tx.value(), ty.value(), lo.value(), hi.value(), {box[0], box[1], box[2]},
         {box[3], box[4], box[5]}};
    if (!std::isfinite(e.tx) || !std::isfinite(e.ty) || !(e.depth_lo <= e.depth_hi) ||
        !std::all_of(box.begin(), box.end(), [](float v) { return std::isfinite(v); })) {
      return in.bad("an instance with a non-finite position or an empty depth range");
    }
  }
  return list;
}

ElementLookup::ElementLookup(std::span<const PlannedRegion> charts, std::span<const ElementHeightImage> shapes,
                             std::vector<ElementInstance> instances)
    : charts_(charts), shapes_(shapes), instances_(std::move(instances)) {
  if (instances_.empty()) return;
  Vec2d lo{instances_[0].box_min.x, instances_[0].box_min.y}, hi = lo;
  double side = 0;
  for (const ElementInstance& e : instances_) {
    lo = {std::min(lo.x, double{e.box_min.x}), std::min(lo.y, double{e.box_min.y})};
    hi = {std::max(hi.x, double{e.box_max.x}), std::max(hi.y, double{e.box_max.y})};
    side = std::max({side, double{e.box_max.x} - e.box_min.x, double{e.box_max.y} - e.box_min.y});
  }
  // Cells as large as the largest box, at most 2^20 of them: each box meets at most four.
  cell_ = std::max({side, (hi.x - lo.x) / 1024, (hi.y - lo.y) / 1024, 1e-3});
  origin_ = lo;
  nx_ = static_cast<std::int64_t>((hi.x - lo.x) / cell_) + 1;
  ny_ = static_cast<std::int64_t>((hi.y - lo.y) / cell_) + 1;
  buckets_.resize(static_cast<std::size_t>(nx_ * ny_));
  const auto index = [&](double v, double o, std::int64_t n) {
    return std::clamp<std::int64_t>(static_cast<std::int64_t>((v - o) / cell_), 0, n - 1);
  };
  for (std::uint32_t k = 0; k < instances_.size(); ++k) {
    const ElementInstance& e = instances_[k];
    for (std::int64_t j = index(e.box_min.y, lo.y, ny_); j <= index(e.box_max.y, lo.y, ny_); ++j) {
      for (std::int64_t i = index(e.box_min.x, lo.x, nx_); i <= index(e.box_max.x, lo.x, nx_); ++i) {
        buckets_[static_cast<std::size_t>(j * nx_ + i)].push_back(k);
      }
    }
  }
}

double ElementLookup::height_at(Vec3f p, Vec3f normal) const {
  double best = 0;
  if (buckets_.empty()) return best;
  const auto fi = std::floor((p.x - origin_.x) / cell_), fj = std::floor((p.y - origin_.y) / cell_);
  if (!(fi >= 0) || !(fj >= 0) || fi >= static_cast<double>(nx_) || fj >= static_cast<double>(ny_)) return best;
  const Vec3d q = vec_cast<double>(p), n = normalized(vec_cast<double>(normal));
  for (const std::uint32_t k : buckets_[static_cast<std::size_t>(fj) * static_cast<std::size_t>(nx_) + static_cast<std::size_t>(fi)]) {
    const ElementInstance& e = instances_[k];
    if (p.x < e.box_min.x || p.y < e.box_min.y || p.z < e.box_min.z || p.x > e.box_max.x || p.y > e.box_max.y ||
        p.z > e.box_max.z) {
      continue;
    }
    const PlannedRegion& chart = charts_[e.chart];
    if (dot(n, chart.normal) < 0.5) continue;  // another side of the part
    const double depth = dot(q, chart.normal);
    if (depth < e.depth_lo || depth > e.depth_hi) continue;  // another sheet of surface
    best = std::max(best, shapes_[e.shape].height_at({dot(q, chart.u) - e.tx, dot(q, chart.v) - e.ty}));
  }
  return best;
}

}  // namespace grain::streaming
