// OBJ reader: `v` positions kept in memory, `f` polygons fan-triangulated as they are read, each in the group the
// last `g` or `usemtl` named; other statements skipped.
#include <array>
#include <optional>
#include <vector>

#include "mesh_reader_impl.hpp"
#include "text_scanner.hpp"

namespace grain::io::detail {

namespace {

// Statements that carry nothing a triangle soup needs: normals, texture coordinates, grouping, materials, lines,
// points and display attributes.
constexpr std::array<std::string_view, 19> kSkipped = {
    "vn", "vt", "vp", "o", "s", "mtllib", "l", "p", "mg", "lod", "usemap", "maplib",
    "shadow_obj", "trace_obj", "bevel", "c_interp", "d_interp"};
// Free-form geometry: skipping it would silently lose surfaces.
constexpr std::array<std::string_view, 4> kFreeForm = {"cstype", "curv", "curv2", "surf"};

template <std::size_t N>
bool is_one_of(std::string_view token, const std::array<std::string_view, N>& list) {
  for (std::string_view entry : list) {
    if (token == entry) return true;
  }
  return false;
}

class ObjReader final : public StickyMeshReader {
 public:
  ObjReader(std::unique_ptr<ByteSource> source, const MeshReadOptions& options)
      : StickyMeshReader(MeshFormat::Obj, source->name()),
        source_(std::move(source)),
        scanner_(*source_, true),
        scale_(millimetres_per(options.unit)),
        drop_nonfinite_(options.drop_nonfinite) {}

  std::optional<std::uint64_t> declared_triangles() const override { return std::nullopt; }
  std::uint64_t bytes_consumed() const override { return scanner_.position(); }

 protected:
  Result<std::size_t> read_chunk(std::span<Triangle> out) override {
    std::size_t filled = 0;
    while (filled < out.size()) {
      if (in_face_) {
        GRAIN_TRY(continue_face(out, filled));
        continue;
      }
      const std::string_view keyword = scanner_.next_token();
      if (scanner_.failed()) return scanner_.status().error();
      if (keyword.empty()) return filled;
      GRAIN_TRY(statement(keyword));
    }
    return filled;
  }

 private:
  Error fail(const std::string& reason) const { return malformed_at_line(source_name(), scanner_.line(), reason); }

  Status statement(std::string_view keyword) {
    if (keyword == "v") return vertex();
    if (keyword == "f") {
      in_face_ = true;
      corners_ = 0;
      return {};
    }
    if (keyword == "g" || keyword == "usemtl") {
      std::string name;
      for (std::string_view part = scanner_.next_token_on_line(); !part.empty() && part[0] != '#';
           part = scanner_.next_token_on_line()) {
        name.append(name.empty() ? "" : " ").append(part);
      }
      if (scanner_.failed()) return scanner_.status();
      scanner_.skip_line();
      group_name_ = std::move(name);
      group_.reset();
      return {};
    }
    if (keyword[0] == '#' || is_one_of(keyword, kSkipped)) {
      scanner_.skip_line();
      return {};
    }
    if (is_one_of(keyword, kFreeForm)) {
      return Error{ErrorCode::Unsupported,
                   malformed_at_line(source_name(), scanner_.line(),
                                     "free-form geometry (" + std::string(keyword) + ") is not supported")
                       .message};
    }
    return fail("unknown OBJ statement " + shown_token(keyword));
  }

  // v x y z [w] or v x y z r g b (the vertex-colour extension); only x y z are kept.
  Status vertex() {
    Vec3f position;
    for (int axis = 0; axis < 3; ++axis) {
      const std::string_view token = scanner_.next_token_on_line();
      if (scanner_.failed()) return scanner_.status();
      if (!parse_coordinate(token, scale_, position[axis])) {
        return fail(token.empty() ? "vertex with fewer than 3 coordinates"
                                  : "malformed vertex coordinate " + shown_token(token));
      }
      if (is_nonfinite(position[axis]) && !drop_nonfinite_) {
        return fail("vertex coordinate " + shown_token(token) + " is not finite" + std::string(kNonfiniteHint));
      }
    }
    GRAIN_TRY(check_vertex_extras());
    positions_.push_back(position);
    stats_.vertices = positions_.size();
    return {};
  }

  Status check_vertex_extras() {
    int extras = 0;
    for (;;) {
      const std::string_view token = scanner_.next_token_on_line();
      if (scanner_.failed()) return scanner_.status();
      if (token.empty() || token[0] == '#') break;
      double value = 0;
      if (!parse_double(token, value)) return fail("malformed number " + shown_token(token) + " in a vertex");
      if (++extras > 3) break;
    }
    if (extras != 0 && extras != 1 && extras != 3) {
      return fail("a vertex has 3 + " + std::to_string(extras) + " numbers (expected x y z, x y z w or x y z r g b)");
    }
    scanner_.skip_line();
    return {};
  }

  Status continue_face(std::span<Triangle> out, std::size_t& filled) {
    while (filled < out.size()) {
      const std::string_view token = scanner_.next_token_on_line();
      if (scanner_.failed()) return scanner_.status();
      if (token.empty() || token[0] == '#') return end_face();
      auto index = corner_index(token);
      if (!index.ok()) return index.error();
      add_corner(index.value(), out, filled);
    }
    return {};
  }

  Status end_face() {
    if (corners_ < 3) return fail("a face with " + std::to_string(corners_) + " vertices (at least 3 needed)");
    if (corners_ > 3) ++stats_.polygons_triangulated;
    in_face_ = false;
    scanner_.skip_line();
    return {};
  }

  // "v", "v/t", "v//n" or "v/t/n": the position index, 1-based, or negative (relative to the vertices so far).
  Result<std::size_t> corner_index(std::string_view token) {
    const std::size_t slash = token.find('/');
    std::int64_t index = 0;
    if (!parse_integer(token.substr(0, slash), index)) return fail("malformed face corner " + shown_token(token));
    if (slash != std::string_view::npos) GRAIN_TRY(check_corner_tail(token, token.substr(slash + 1)));
    const auto count = static_cast<std::int64_t>(positions_.size());
    if (index == 0) return fail("vertex index 0 in a face (OBJ indices start at 1)");
    const std::int64_t resolved = index > 0 ? index - 1 : count + index;
    if (resolved < 0 || resolved >= count) {
      return fail("face refers to vertex " + std::to_string(index) + " but " + std::to_string(count) +
                  " vertices are defined before it (vertices must precede the faces that use them)");
    }
    return static_cast<std::size_t>(resolved);
  }

  // The texture and normal parts: each empty or an integer, at most two of them.
  Status check_corner_tail(std::string_view token, std::string_view tail) {
    const std::size_t slash = tail.find('/');
    const std::string_view texture = tail.substr(0, slash);
    const std::string_view normal = slash == std::string_view::npos ? std::string_view{} : tail.substr(slash + 1);
    std::int64_t ignored = 0;
    const bool texture_ok = texture.empty() ? slash != std::string_view::npos : parse_integer(texture, ignored);
    const bool normal_ok = normal.empty() ? slash == std::string_view::npos : parse_integer(normal, ignored);
    if (texture_ok && normal_ok) return {};
    return fail("malformed face corner " + shown_token(token));
  }

  void add_corner(std::size_t v, std::span<Triangle> out, std::size_t& filled) {
    if (corners_ == 0) first_ = v;
    if (corners_ >= 2) {
      const Triangle t{{positions_[first_], positions_[previous_], positions_[v]}};
      if (drop_nonfinite_ && first_nonfinite(t) >= 0) {
        ++stats_.nonfinite_dropped;
      } else {
        out[filled++] = t;
        if (!group_) group_ = group_id(group_name_);  // a group is named when a face is in it
        last_groups_.push_back(*group_);
      }
    }
    previous_ = v;
    ++corners_;
  }

  std::unique_ptr<ByteSource> source_;
  TextScanner scanner_;
  std::string group_name_;
  std::optional<std::uint32_t> group_;
  double scale_;
  bool drop_nonfinite_;
  std::vector<Vec3f> positions_;
  bool in_face_ = false;
  std::uint64_t corners_ = 0;
  std::size_t first_ = 0;
  std::size_t previous_ = 0;
};

}  // namespace

ReaderResult make_obj_reader(std::unique_ptr<ByteSource> source, const MeshReadOptions& options) {
  return std::unique_ptr<MeshReader>(new ObjReader(std::move(source), options));
}

}  // namespace grain::io::detail
