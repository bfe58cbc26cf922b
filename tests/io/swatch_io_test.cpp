// Swatches on disk: write_swatch then read_swatch round trips, the base rectangle (recorded or the projection's
// bounds), strict refusals of a bad base comment, empty and oversized files, every truncation, and the malformed
// corpus (seeds for swatch_reader_fuzz with GRAIN_WRITE_CORPUS=DIR, in DIR/swatch/).
#include "grain/io/swatch_io.hpp"

#include <gtest/gtest.h>

#include <array>
#include <bit>
#include <cstdint>
#include <cstdlib>
#include <initializer_list>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "grain/core/swatch.hpp"
#include "support/mesh_files.hpp"
#include "support/named_meshes.hpp"
#include "support/test_paths.hpp"

namespace grain::io {
namespace {

// A closed tetrahedron at `at`, of edge `edge`, its positions listed in the order its triangles first use them
// (the order read_swatch() gives back).
SwatchElement tetrahedron_element(Vec3f at, float edge) {
  SwatchElement e;
  e.positions = {at, {at.x + edge, at.y, at.z}, {at.x, at.y, at.z + edge}, {at.x, at.y + edge, at.z}};
  e.triangles = {{0, 1, 2}, {0, 3, 1}, {0, 2, 3}, {1, 3, 2}};
  return e;
}

// Two elements with coordinates that are not short decimals, over a base that does not start at 0.
Swatch two_element_swatch() {
  Swatch s;
  s.elements = {tetrahedron_element({0.1f, 0.2f, 0}, 0.7f), tetrahedron_element({2.3f, 1.9f, 0}, 1.0f / 3.0f)};
  s.origin = {-1.5, 0.25};
  s.size = {6.0, 2.5};
  return s;
}

bool same_bits(Vec3f a, Vec3f b) {
  return std::bit_cast<std::uint32_t>(a.x) == std::bit_cast<std::uint32_t>(b.x) &&
         std::bit_cast<std::uint32_t>(a.y) == std::bit_cast<std::uint32_t>(b.y) &&
         std::bit_cast<std::uint32_t>(a.z) == std::bit_cast<std::uint32_t>(b.z);
}

// The element as read_swatch() numbers it: corners with the same position are one vertex, vertices in the order the
// triangles first use them. The triangles and their corner positions are unchanged.
SwatchElement in_first_use_order(const SwatchElement& e) {
  SwatchElement out;
  std::map<std::array<std::uint32_t, 3>, std::uint32_t> id_of;
  for (const TriangleIds& t : e.triangles) {
    TriangleIds ids{};
    for (std::size_t k = 0; k < 3; ++k) {
      const Vec3f p = e.positions[t[k]];
      const std::array<std::uint32_t, 3> key{std::bit_cast<std::uint32_t>(p.x), std::bit_cast<std::uint32_t>(p.y),
                                             std::bit_cast<std::uint32_t>(p.z)};
      const auto [at, added] = id_of.try_emplace(key, static_cast<std::uint32_t>(out.positions.size()));
      if (added) out.positions.push_back(p);
      ids[k] = at->second;
    }
    out.triangles.push_back(ids);
  }
  return out;
}

// The same base and elements: the same vertex positions bit for bit and the same triangles.
void expect_same_swatch(const Swatch& got, const Swatch& want) {
  EXPECT_EQ(got.origin, want.origin);
  EXPECT_EQ(got.size, want.size);
  ASSERT_EQ(got.elements.size(), want.elements.size());
  for (std::size_t k = 0; k < want.elements.size(); ++k) {
    const SwatchElement& g = got.elements[k];
    const SwatchElement& w = want.elements[k];
    ASSERT_EQ(g.positions.size(), w.positions.size()) << "element " << k;
    for (std::size_t i = 0; i < w.positions.size(); ++i) {
      EXPECT_TRUE(same_bits(g.positions[i], w.positions[i])) << "element " << k << " vertex " << i;
    }
    EXPECT_EQ(g.triangles, w.triangles) << "element " << k;
  }
}

std::uint64_t triangle_count(const Swatch& s) {
  std::uint64_t n = 0;
  for (const SwatchElement& e : s.elements) n += e.triangles.size();
  return n;
}

// The bytes write_swatch() gives for `swatch`.
std::string written_bytes(const Swatch& swatch) {
  test::ScratchDir dir;
  const auto path = dir / "s.ply";
  const Status written = write_swatch(path, swatch);
  EXPECT_TRUE(written.ok()) << written.error().message;
  return test::read_bytes(path);
}

// An ASCII PLY of one triangle whose header holds `comments` (each a whole line without "comment ") after the
// format line, so the first comment is line 3.
std::string ascii_ply_with_comments(const std::vector<std::string>& comments) {
  std::string text = "ply\nformat ascii 1.0\n";
  for (const std::string& c : comments) text += "comment " + c + "\n";
  text +=
      "element vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
      "element face 1\nproperty list uchar int vertex_indices\nend_header\n"
      "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
  return text;
}

void expect_refused(const Result<Swatch>& read, ErrorCode code, std::initializer_list<std::string_view> fragments) {
  ASSERT_FALSE(read.ok()) << "read " << read.value().elements.size() << " elements from a bad file";
  EXPECT_EQ(read.error().code, code) << read.error().message;
  for (std::string_view fragment : fragments) {
    EXPECT_NE(read.error().message.find(fragment), std::string::npos)
        << "'" << fragment << "' missing from: " << read.error().message;
  }
}

TEST(SwatchIo, RoundtripsAGeneratedSwatchBitForBit) {
  auto made = make_swatch({.kind = SwatchKind::Domes, .pitch_mm = 2.0, .size = {8, 8}});
  ASSERT_TRUE(made.ok()) << made.error().message;
  ASSERT_GT(made.value().elements.size(), 1u);
  test::ScratchDir dir;
  const auto path = dir / "domes.ply";
  ASSERT_TRUE(write_swatch(path, made.value(), {"a comment after the base"}).ok());
  auto read = read_swatch(path);
  ASSERT_TRUE(read.ok()) << read.error().message;
  // The generator numbers vertices its own way; the file keeps the triangles, the reader numbers by first use.
  Swatch want = made.value();
  for (SwatchElement& e : want.elements) e = in_first_use_order(e);
  expect_same_swatch(read.value(), want);
}

TEST(SwatchIo, RoundtripsAHandMadeTwoElementSwatchFromAFileAndFromBytes) {
  const Swatch swatch = two_element_swatch();
  test::ScratchDir dir;
  const auto path = dir / "two.ply";
  ASSERT_TRUE(write_swatch(path, swatch).ok());
  // Its vertices are numbered in first-use order already, so it reads back exactly as made.
  auto from_file = read_swatch(path);
  ASSERT_TRUE(from_file.ok()) << from_file.error().message;
  expect_same_swatch(from_file.value(), swatch);
  const std::string bytes = test::read_bytes(path);
  auto from_bytes = read_swatch(test::byte_span(bytes), "two.ply");
  ASSERT_TRUE(from_bytes.ok()) << from_bytes.error().message;
  expect_same_swatch(from_bytes.value(), swatch);
}

TEST(SwatchIo, WithoutABaseCommentTheBaseIsTheBoundingRectangleOfTheProjection) {
  // Two unit tetrahedra at x = 0 and x = 10 (z up to 1, which the rectangle ignores).
  const std::string stl = test::encode_triangles(test::two_disjoint_tetrahedra(), MeshFormat::StlAscii);
  test::ScratchDir dir;
  test::write_bytes(dir / "two.stl", stl);
  for (const auto& read : {read_swatch(dir / "two.stl"), read_swatch(test::byte_span(stl), "two.stl")}) {
    ASSERT_TRUE(read.ok()) << read.error().message;
    EXPECT_EQ(read.value().elements.size(), 2u);
    EXPECT_EQ(triangle_count(read.value()), 8u);
    EXPECT_EQ(read.value().origin, (Vec2d{0, 0}));
    EXPECT_EQ(read.value().size, (Vec2d{11, 1}));
  }
  // A PLY with other comments but not the base comment (one that only begins like it is another comment).
  const std::string ply = ascii_ply_with_comments({"made by hand", "grain swatch baseline 0 0 9 9"});
  auto read = read_swatch(test::byte_span(ply), "plain.ply");
  ASSERT_TRUE(read.ok()) << read.error().message;
  EXPECT_EQ(read.value().origin, (Vec2d{0, 0}));
  EXPECT_EQ(read.value().size, (Vec2d{1, 1}));
}

TEST(SwatchIo, ReadsABaseCommentWithExponentsSignsAndCrlfLines) {
  std::string ply = ascii_ply_with_comments({"grain swatch base -2.5e-1 +0  1E1\t4 "});
  for (std::size_t at = ply.find('\n'); at != std::string::npos; at = ply.find('\n', at + 2)) ply.insert(at, "\r");
  auto read = read_swatch(test::byte_span(ply), "crlf.ply");
  ASSERT_TRUE(read.ok()) << read.error().message;
  EXPECT_EQ(read.value().origin, (Vec2d{-0.25, 0}));
  EXPECT_EQ(read.value().size, (Vec2d{10.25, 4}));
}

TEST(SwatchIo, RefusesAMalformedBaseCommentNamingTheFileAndItsLine) {
  for (const std::string numbers : {"1 2 3", "3 0 1 1", "0 2 1 1", "0 0 0 1", "nan 0 1 1", "0 0 inf 1",
                                    "0 0 1e999 1", "0 0 1 1 extra", "0 0 1 1 5", "0 0 1 1mm", "", "0,0,1,1"}) {
    const std::string ply = ascii_ply_with_comments({"made by hand", "grain swatch base " + numbers});
    expect_refused(read_swatch(test::byte_span(ply), "bad.ply"), ErrorCode::Malformed,
                   {"bad.ply: ", "line 4", "swatch base"});
  }
  test::ScratchDir dir;
  test::write_bytes(dir / "bad.ply", ascii_ply_with_comments({"grain swatch base 0 0 1"}));
  const std::string path = (dir / "bad.ply").string();
  expect_refused(read_swatch(dir / "bad.ply"), ErrorCode::Malformed, {path + ": ", "line 3"});
}

TEST(SwatchIo, RefusesAFileWithoutTrianglesNamingIt) {
  const std::string ply =
      "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\n"
      "element face 0\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n";
  expect_refused(read_swatch(test::byte_span(ply), "empty.ply"), ErrorCode::InvalidArgument,
                 {"empty.ply", "no triangles"});
  expect_refused(read_swatch(test::byte_span(std::string("solid x\nendsolid x\n")), "empty.stl"),
                 ErrorCode::InvalidArgument, {"empty.stl", "no triangles"});
}

TEST(SwatchIo, RefusesMoreTrianglesThanMaxTriangles) {
  const std::string bytes = written_bytes(two_element_swatch());  // 8 triangles
  expect_refused(read_swatch(test::byte_span(bytes), "big.ply", {.max_triangles = 7}), ErrorCode::TooLarge,
                 {"big.ply", "more than 7 triangles"});
  auto at_limit = read_swatch(test::byte_span(bytes), "big.ply", {.max_triangles = 8});
  ASSERT_TRUE(at_limit.ok()) << at_limit.error().message;
}

TEST(SwatchIo, EveryTruncationIsRefusedNamingTheFileOrReadsNoMoreTriangles) {
  const Swatch swatch = two_element_swatch();
  const std::string bytes = written_bytes(swatch);
  ASSERT_GT(bytes.size(), 200u);
  std::size_t accepted = 0;
  for (std::size_t length = 0; length <= bytes.size(); ++length) {
    auto read = read_swatch(test::byte_span(std::string_view(bytes).substr(0, length)), "t.ply");
    if (!read.ok()) {
      EXPECT_EQ(read.error().message.rfind("t.ply: ", 0), 0u) << length << ": " << read.error().message;
      continue;
    }
    ++accepted;
    EXPECT_LE(triangle_count(read.value()), triangle_count(swatch)) << length;
  }
  // A binary PLY declares its counts: only the whole file is complete.
  EXPECT_EQ(accepted, 1u);
}

TEST(SwatchIo, RecordsSwatchBaseOnlyForAFileThatRecordsOne) {
  test::ScratchDir dir;
  ASSERT_TRUE(write_swatch(dir / "s.ply", two_element_swatch()).ok());
  test::write_mesh(dir / "plain.stl", test::two_disjoint_tetrahedra(), MeshFormat::StlBinary);
  test::write_bytes(dir / "plain.ply", ascii_ply_with_comments({"made by hand"}));
  test::write_bytes(dir / "bad.ply", ascii_ply_with_comments({"grain swatch base 1 1 0 0"}));
  EXPECT_TRUE(records_swatch_base(dir / "s.ply"));
  EXPECT_TRUE(records_swatch_base(dir / "bad.ply"));  // meant as a swatch, so read_swatch() reports the comment
  EXPECT_FALSE(records_swatch_base(dir / "plain.stl"));
  EXPECT_FALSE(records_swatch_base(dir / "plain.ply"));
  EXPECT_FALSE(records_swatch_base(dir / "missing.ply"));
}

// The malformed corpus: prefixes, flipped bytes and bad base comments of a small swatch. Each is refused naming
// the file or read; the valid ones are read.
TEST(SwatchIo, DamagedCorpusFilesAreRefusedNamingTheFile) {
  struct CorpusFile {
    std::string name;
    std::string bytes;
  };
  const std::string valid = written_bytes(two_element_swatch());
  const std::size_t n = valid.size();
  std::vector<CorpusFile> files{{"swatch-valid.ply", valid},
                                {"swatch-ascii-valid.ply", ascii_ply_with_comments({"grain swatch base 0 0 1 1"})}};
  for (const std::size_t cut : {std::size_t{0}, std::size_t{4}, n / 7, n / 3, n / 2, n - 1}) {
    files.push_back({"swatch-cut" + std::to_string(cut) + ".ply", valid.substr(0, cut)});
  }
  for (const std::size_t at : {std::size_t{0}, std::size_t{5}, n / 5, n / 2, n - 2}) {
    std::string flipped = valid;
    flipped[at] = static_cast<char>(flipped[at] ^ 0x5A);
    files.push_back({"swatch-flip" + std::to_string(at) + ".ply", flipped});
  }
  for (const std::string numbers : {"0 0 1", "1 1 0 0", "nan 0 1 1", "0 0 1 1 x"}) {
    files.push_back({"swatch-base-" + std::to_string(files.size()) + ".ply",
                     ascii_ply_with_comments({"grain swatch base " + numbers})});
  }
  std::size_t refused = 0;
  for (const CorpusFile& f : files) {
    auto read = read_swatch(test::byte_span(f.bytes), f.name);
    if (f.name.find("-valid") != std::string::npos) {
      EXPECT_TRUE(read.ok()) << f.name << ": " << read.error().message;
      continue;
    }
    if (read.ok()) continue;
    ++refused;
    EXPECT_NE(read.error().message.find(f.name), std::string::npos) << read.error().message;
  }
  EXPECT_GT(refused, files.size() / 2);
  if (const char* seeds = std::getenv("GRAIN_WRITE_CORPUS")) {
    const std::filesystem::path folder = std::filesystem::path(seeds) / "swatch";
    std::filesystem::create_directories(folder);
    for (const CorpusFile& f : files) test::write_bytes(folder / f.name, f.bytes);
  }
}

}  // namespace
}  // namespace grain::io
