// ASCII STL reader: one or more `solid` blocks of facets, keywords in any case, a facet parsed whole per step.
#include <optional>

#include "mesh_reader_impl.hpp"
#include "text_scanner.hpp"

namespace grain::io::detail {

namespace {

class StlAsciiReader final : public StickyMeshReader {
 public:
  StlAsciiReader(std::unique_ptr<ByteSource> source, const MeshReadOptions& options, std::string not_binary_note)
      : StickyMeshReader(MeshFormat::StlAscii, source->name()),
        source_(std::move(source)),
        scanner_(*source_, false),
        scale_(millimetres_per(options.unit)),
        drop_nonfinite_(options.drop_nonfinite),
        not_binary_note_(std::move(not_binary_note)) {}

  std::optional<std::uint64_t> declared_triangles() const override { return std::nullopt; }
  std::uint64_t bytes_consumed() const override { return scanner_.position(); }

 protected:
  Result<std::size_t> read_chunk(std::span<Triangle> out) override {
    std::size_t filled = 0;
    while (filled < out.size()) {
      const std::string_view token = scanner_.next_token();
      if (scanner_.failed()) return scanner_.status().error();
      if (!in_solid_) {
        if (token.empty()) return filled;
        GRAIN_TRY(begin_solid(token));
      } else if (keyword_is(token, "facet")) {
        GRAIN_TRY(read_facet(out[filled]));
        if (!is_dropped(out[filled])) {
          ++filled;
          if (!group_) group_ = group_id(trimmed(solid_name_));  // a group is named when a facet is in it
          last_groups_.push_back(*group_);
        }
      } else if (keyword_is(token, "endsolid")) {
        (void)scanner_.rest_of_line();  // the name after endsolid is optional and not checked against solid's
        in_solid_ = false;
      } else if (token.empty()) {
        return fail("the file ends inside solid " + shown_token(solid_name_) + ": 'endsolid' is missing");
      } else {
        return fail("expected 'facet' or 'endsolid', found " + shown_token(token));
      }
    }
    return filled;
  }

 private:
  Error fail(const std::string& reason) const {
    std::string message = reason;
    if (facets_ == 0 && !not_binary_note_.empty()) message += "; it is not a binary STL either: " + not_binary_note_;
    return malformed_at_line(source_name(), scanner_.line(), message);
  }

  Status begin_solid(std::string_view token) {
    if (!keyword_is(token, "solid")) {
      return fail(solids_ == 0 ? "expected 'solid', found " + shown_token(token)
                               : "unexpected " + shown_token(token) + " after 'endsolid' (expected 'solid' or the end)");
    }
    solid_name_ = std::string(scanner_.rest_of_line());
    group_.reset();
    if (scanner_.failed()) return scanner_.status();
    in_solid_ = true;
    ++solids_;
    return {};
  }

  Status expect(std::string_view keyword) {
    const std::string_view token = scanner_.next_token();
    if (scanner_.failed()) return scanner_.status();
    if (keyword_is(token, keyword)) return {};
    return fail("facet " + std::to_string(facets_) + ": expected '" + std::string(keyword) + "', found " +
                (token.empty() ? std::string("the end of the file") : shown_token(token)));
  }

  Status read_number(double& value) {
    const std::string_view token = scanner_.next_token();
    if (scanner_.failed()) return scanner_.status();
    if (parse_double(token, value)) return {};
    return fail("facet " + std::to_string(facets_) + ": expected a number, found " +
                (token.empty() ? std::string("the end of the file") : shown_token(token)));
  }

  Status read_coordinate(float& value) {
    const std::string_view token = scanner_.next_token();
    if (scanner_.failed()) return scanner_.status();
    if (!parse_coordinate(token, scale_, value)) {
      return fail("facet " + std::to_string(facets_) + ": expected a vertex coordinate, found " +
                  (token.empty() ? std::string("the end of the file") : shown_token(token)));
    }
    if (is_nonfinite(value) && !drop_nonfinite_) {
      return fail("facet " + std::to_string(facets_) + ": vertex coordinate " + shown_token(token) + " is not finite" +
                  std::string(kNonfiniteHint));
    }
    return {};
  }

  Status read_corners(Triangle& t) {
    for (std::size_t corner = 0; corner < 3; ++corner) {
      const std::string_view token = scanner_.next_token();
      if (scanner_.failed()) return scanner_.status();
      if (!keyword_is(token, "vertex")) {
        return fail("facet " + std::to_string(facets_) + " has " + std::to_string(corner) +
                    " vertices, expected 3 (found " +
                    (token.empty() ? std::string("the end of the file") : shown_token(token)) + ")");
      }
      for (int axis = 0; axis < 3; ++axis) GRAIN_TRY(read_coordinate(t.v[corner][axis]));
    }
    return {};
  }

  // facet normal n n n / outer loop / vertex x y z (x3) / endloop / endfacet; the normal is checked, not used.
  Status read_facet(Triangle& t) {
    GRAIN_TRY(expect("normal"));
    double normal = 0;
    for (int axis = 0; axis < 3; ++axis) GRAIN_TRY(read_number(normal));
    GRAIN_TRY(expect("outer"));
    GRAIN_TRY(expect("loop"));
    GRAIN_TRY(read_corners(t));
    const std::string_view token = scanner_.next_token();
    if (keyword_is(token, "vertex")) {
      return fail("facet " + std::to_string(facets_) + " has more than 3 vertices");
    }
    if (!keyword_is(token, "endloop")) {
      return fail("facet " + std::to_string(facets_) + ": expected 'endloop', found " +
                  (token.empty() ? std::string("the end of the file") : shown_token(token)));
    }
    GRAIN_TRY(expect("endfacet"));
    ++facets_;
    return {};
  }

  bool is_dropped(const Triangle& t) {
    if (first_nonfinite(t) < 0) return false;
    ++stats_.nonfinite_dropped;
    return true;
  }

  std::unique_ptr<ByteSource> source_;
  TextScanner scanner_;
  double scale_;
  bool drop_nonfinite_;
  std::string not_binary_note_;
  std::string solid_name_;
  std::optional<std::uint32_t> group_;
  bool in_solid_ = false;
  std::uint64_t solids_ = 0;
  std::uint64_t facets_ = 0;
};

}  // namespace

ReaderResult make_stl_ascii_reader(std::unique_ptr<ByteSource> source, const MeshReadOptions& options,
                                   std::string not_binary_note) {
  auto reader = std::make_unique<StlAsciiReader>(std::move(source), options, std::move(not_binary_note));
  return std::unique_ptr<MeshReader>(std::move(reader));
}

}  // namespace grain::io::detail
