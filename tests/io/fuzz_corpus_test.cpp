// The malformed corpus: damaged variants of small valid files of every format. Each must be rejected (or, for the
// few damages that leave a valid file, read) without a crash, with an error that names the file. With
// GRAIN_WRITE_CORPUS=DIR the files are also written to DIR/{stl,ply,obj,image,x3p,body_list}/ as seeds for the fuzz
// targets.
#include <gtest/gtest.h>

#include <cstdlib>
#include <string>
#include <vector>

#include "grain/core/procedural_grain.hpp"
#include "grain/io/height_map_io.hpp"
#include "support/mesh_files.hpp"
#include "support/test_paths.hpp"
#include "support/zip_archive.hpp"

namespace grain::test {
namespace {

struct CorpusFile {
  std::string name;  // also the name the reader reports
  std::string bytes;
};

// Prefixes at a few lengths, single flipped bytes, and the valid file itself.
std::vector<CorpusFile> damaged_variants(const std::string& stem, const std::string& ext, const std::string& valid) {
  std::vector<CorpusFile> files{{stem + "-valid" + ext, valid}};
  const std::size_t n = valid.size();
  for (const std::size_t cut : {std::size_t{0}, std::size_t{1}, n / 7, n / 3, n / 2, n - 1}) {
    if (cut < n) files.push_back({stem + "-cut" + std::to_string(cut) + ext, valid.substr(0, cut)});
  }
  for (const std::size_t at : {std::size_t{0}, std::size_t{5}, n / 5, n / 2, n - 2}) {
    if (at >= n) continue;
    std::string flipped = valid;
    flipped[at] = static_cast<char>(flipped[at] ^ 0x5A);
    files.push_back({stem + "-flip" + std::to_string(at) + ext, flipped});
  }
  return files;
}

std::vector<CorpusFile> mesh_corpus(io::MeshFormat format, const std::string& ext) {
  const auto box = box_triangles({0, 0, 0}, {1, 2, 3});
  auto files = damaged_variants(std::string(io::mesh_format_name(format)), ext, encode_triangles(box, format));
  files.push_back({"count-overflow" + ext, std::string(80, ' ') + std::string("\xff\xff\xff\xff", 4)});
  return files;
}

std::vector<CorpusFile> image_corpus(const ScratchDir& dir) {
  auto map = make_procedural_grain({.kind = ProceduralGrainKind::Cells, .size_px = 24, .pixel_pitch_mm = 0.1});
  EXPECT_TRUE(map.ok());
  std::vector<CorpusFile> files;
  for (const std::string ext : {".exr", ".png", ".x3p"}) {
    const auto path = dir / ("grain" + ext);
    EXPECT_TRUE((ext == ".x3p" ? io::write_height_map_x3p(path, map.value(), 0.05)
                               : io::write_height_map(path, map.value()))
                    .ok());
    const auto variants = damaged_variants("grain", ext, read_bytes(path));
    files.insert(files.end(), variants.begin(), variants.end());
  }
  return files;
}

void maybe_write_seeds(const std::string& kind, const std::vector<CorpusFile>& files) {
  const char* dir = std::getenv("GRAIN_WRITE_CORPUS");
  if (dir == nullptr) return;
  const std::filesystem::path folder = std::filesystem::path(dir) / kind;
  std::filesystem::create_directories(folder);
  for (const CorpusFile& f : files) write_bytes(folder / f.name, f.bytes);
}

void expect_rejected_by_name_or_read(const CorpusFile& f, const Status& status) {
  if (f.name.find("-valid") != std::string::npos) {
    EXPECT_TRUE(status.ok()) << f.name << ": " << status.error().message;
    return;
  }
  if (!status.ok()) {
    EXPECT_NE(status.error().message.find(f.name), std::string::npos) << status.error().message;
  }
}

TEST(FuzzCorpus, DamagedMeshesAreRejectedNamingTheFile) {
  const std::vector<std::pair<std::string, std::vector<io::MeshFormat>>> kinds = {
      {"stl", {io::MeshFormat::StlBinary, io::MeshFormat::StlAscii}},
      {"ply", {io::MeshFormat::PlyAscii, io::MeshFormat::PlyBinaryLittleEndian, io::MeshFormat::PlyBinaryBigEndian}},
      {"obj", {io::MeshFormat::Obj}}};
  for (const auto& [kind, formats] : kinds) {
    std::vector<CorpusFile> files;
    for (const io::MeshFormat format : formats) {
      const auto variants = mesh_corpus(format, "." + kind);
      files.insert(files.end(), variants.begin(), variants.end());
    }
    std::size_t rejected = 0;
    for (const CorpusFile& f : files) {
      const auto read = read_all_triangles(f.bytes, f.name);
      expect_rejected_by_name_or_read(f, read.status());
      rejected += read.ok() ? 0 : 1;
    }
    EXPECT_GT(rejected, files.size() / 2) << kind;
    maybe_write_seeds(kind, files);
  }
}

// Body lists: a valid one and damaged ones, each refused naming the list and its line.
TEST(FuzzCorpus, DamagedBodyListsAreRejectedNamingTheFileAndLine) {
  const std::vector<CorpusFile> files = {
      {"list-valid.bodies", "# two bodies\ntrim = trim.stl\n\ninsert=parts/insert.obj\n"},
      {"no-equals.bodies", "trim trim.stl\n"},
      {"no-name.bodies", "=trim.stl\n"},
      {"no-path.bodies", "trim=\n"},
      {"twice.bodies", "a=a.stl\na=b.stl\n"},
      {"nul.bodies", std::string("a=a\0.stl\n", 9)},
      {"empty.bodies", "# nothing\n\n"}};
  for (const CorpusFile& f : files) {
    auto parsed = io::parse_body_list(f.bytes, f.name, "/parts");
    expect_rejected_by_name_or_read(f, parsed.status());
    if (f.name.find("-valid") == std::string::npos) {
      ASSERT_FALSE(parsed.ok()) << f.name;
      if (f.name != "empty.bodies") {
        EXPECT_NE(parsed.error().message.find(": line "), std::string::npos) << f.name;
      }
    }
  }
  auto valid = io::parse_body_list(files[0].bytes, files[0].name, "/parts");
  ASSERT_TRUE(valid.ok());
  ASSERT_EQ(valid.value().size(), 2u);
  EXPECT_EQ(valid.value()[1].name, "insert");
  EXPECT_EQ(valid.value()[1].path, std::filesystem::path("/parts/parts/insert.obj"));
  maybe_write_seeds("body_list", files);
}

TEST(FuzzCorpus, DamagedImagesAreRejectedNamingTheFile) {
  ScratchDir dir;
  const auto files = image_corpus(dir);
  std::size_t rejected = 0;
  for (const CorpusFile& f : files) {
    const auto read = io::read_height_map(byte_span(f.bytes), f.name);
    expect_rejected_by_name_or_read(f, read.status());
    rejected += read.ok() ? 0 : 1;
  }
  EXPECT_GT(rejected, files.size() / 2);
  maybe_write_seeds("image", files);
}

// The X3P fuzz target reads its input as main.xml in an archive of 8 x 8 points: an X3P of that size's main.xml,
// and its damaged variants, seed it; the valid one must read.
TEST(FuzzCorpus, DamagedX3pMainXmlIsRejectedNamingTheFile) {
  ScratchDir dir;
  auto map = HeightMap::create(8, 8, 0.01);
  ASSERT_TRUE(map.ok());
  ASSERT_TRUE(io::write_height_map_x3p(dir / "s.x3p", map.value(), 1.0).ok());
  std::string xml = zip_entry(read_bytes(dir / "s.x3p"), "main.xml");
  // The wrapper's points are not the written ones: their digest goes.
  const std::size_t md5 = xml.find("<MD5ChecksumPointData>");
  ASSERT_NE(md5, std::string::npos);
  xml.erase(md5, xml.find("</MD5ChecksumPointData>") + 23 - md5);
  const auto files = damaged_variants("main", ".xml", xml);
  std::size_t rejected = 0;
  for (const CorpusFile& f : files) {
    const auto read = io::read_height_map(byte_span(x3p_around(f.bytes)), f.name);
    expect_rejected_by_name_or_read(f, read.status());
    rejected += read.ok() ? 0 : 1;
  }
  EXPECT_GT(rejected, files.size() / 2);
  maybe_write_seeds("x3p", files);
}

}  // namespace
}  // namespace grain::test
