// X3P metrology scans (ISO 25178-72): what grain writes reads back exactly; truncated, corrupted and malformed
// archives, bad main.xml and sizes beyond the limit are refused naming the file and, where known, the byte.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <string>

#include "grain/io/height_map_io.hpp"
#include "support/mesh_files.hpp"
#include "support/test_paths.hpp"
#include "support/zip_archive.hpp"

namespace grain::test {
namespace {

HeightMap ramp_map(int w, int h, double pitch_mm) {
  auto map = HeightMap::create(w, h, pitch_mm);
  EXPECT_TRUE(map.ok());
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) map.value().at(x, y) = static_cast<float>(std::sin(0.3 * x) * std::cos(0.2 * y) + 0.01 * x);
  }
  return std::move(map).value();
}

std::string written(const ScratchDir& dir, const HeightMap& map, double scale_mm) {
  const auto path = dir / "scan.x3p";
  const Status s = io::write_height_map_x3p(path, map, scale_mm);
  EXPECT_TRUE(s.ok()) << s.error().message;
  return read_bytes(path);
}

Result<io::LoadedHeightMap> read(const std::string& bytes, const std::string& name = "scan.x3p") {
  return io::read_height_map(byte_span(bytes), name);
}

// main.xml of a W x H float64 scan of 10 µm spacing, its points in bindata/data.bin; `record3` replaces Record3.
std::string main_xml(int w, int h, const std::string& feature = "SUR", const std::string& cx_type = "I",
                     const std::string& record3 = "") {
  const std::string r3 = record3.empty() ? "<Record3><MatrixDimension><SizeX>" + std::to_string(w) + "</SizeX><SizeY>" +
                                               std::to_string(h) +
                                               "</SizeY><SizeZ>1</SizeZ></MatrixDimension><DataLink><PointDataLink>"
                                               "bindata/data.bin</PointDataLink></DataLink></Record3>"
                                         : record3;
  return "<?xml version=\"1.0\"?><p:ISO5436_2 xmlns:p=\"http://www.opengps.eu/2008/ISO5436_2\"><Record1>"
         "<Revision>ISO5436 - 2000</Revision><FeatureType>" + feature + "</FeatureType><Axes><CX><AxisType>" +
         cx_type + "</AxisType><DataType>D</DataType><Increment>1e-5</Increment><Offset>0</Offset></CX><CY><AxisType>I"
         "</AxisType><DataType>D</DataType><Increment>1e-5</Increment><Offset>0</Offset></CY><CZ><AxisType>A"
         "</AxisType><DataType>D</DataType><Increment>1</Increment><Offset>0</Offset></CZ></Axes></Record1>" +
         r3 + "</p:ISO5436_2>";
}

std::string points(const std::vector<double>& metres) {
  std::string out(metres.size() * 8, '\0');
  for (std::size_t k = 0; k < metres.size(); ++k) std::memcpy(out.data() + 8 * k, &metres[k], 8);
  return out;
}

TEST(X3p, WhatGrainWritesReadsBackExactlyWithItsPitchAndDepth) {
  const ScratchDir dir;
  const HeightMap map = ramp_map(37, 23, 0.05);
  const double scale = 0.08;  // an 80 µm deep grain
  auto loaded = read(written(dir, map, scale));
  ASSERT_TRUE(loaded.ok()) << loaded.error().message;
  const io::LoadedHeightMap& l = loaded.value();
  ASSERT_EQ(l.map.width(), 37);
  ASSERT_EQ(l.map.height(), 23);
  EXPECT_DOUBLE_EQ(l.map.pixel_pitch_mm(), 0.05);
  EXPECT_EQ(l.info.format, io::ImageFormat::X3p);
  EXPECT_TRUE(l.info.pitch_from_file);
  EXPECT_EQ(l.info.bits_per_sample, 64);
  EXPECT_EQ(l.info.filled_points, 0u);
  double lo = INFINITY, hi = -INFINITY;
  for (const float s : map.samples()) lo = std::min(lo, s * scale), hi = std::max(hi, s * scale);
  EXPECT_EQ(l.info.depth_mm, hi - lo);
  for (std::size_t k = 0; k < map.pixel_count(); ++k) {
    ASSERT_EQ(l.map.samples()[k], static_cast<float>((map.samples()[k] * scale - lo) / (hi - lo))) << k;
  }
}

TEST(X3p, TruncatedAndCorruptedArchivesAreRefusedWithTheFileAndByte) {
  const ScratchDir dir;
  const std::string good = written(dir, ramp_map(16, 16, 0.02), 0.05);
  for (const std::size_t cut : {std::size_t{4}, std::size_t{100}, good.size() / 2, good.size() - 1}) {
    auto r = read(good.substr(0, cut), "cut.x3p");
    ASSERT_FALSE(r.ok()) << cut;
    EXPECT_EQ(r.error().code, ErrorCode::Malformed) << r.error().message;
    EXPECT_NE(r.error().message.find("cut.x3p: byte "), std::string::npos) << r.error().message;
  }
  // A byte of the points' compressed data: the entry's CRC fails, named with the entry's offset.
  const std::size_t data_at = good.find("bindata/data.bin");
  ASSERT_NE(data_at, std::string::npos);
  std::string flipped = good;
  flipped[data_at + 40] = static_cast<char>(flipped[data_at + 40] ^ 0x5A);
  auto r = read(flipped, "flip.x3p");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::Malformed) << r.error().message;
  EXPECT_NE(r.error().message.find("flip.x3p: byte " + std::to_string(data_at - 30) + " (bindata/data.bin)"),
            std::string::npos)
      << r.error().message;
}

TEST(X3p, BadXmlIsRefusedWithItsByteAndWhatIsWrongNamed) {
  const std::string data = points(std::vector<double>(16, 1e-6));
  const auto archive = [&](const std::string& xml) {
    return zip_archive({{"main.xml", xml}, {"bindata/data.bin", data}});
  };
  struct Case {
    std::string xml, expected;
    ErrorCode code;
  };
  const std::string unclosed = main_xml(4, 4).substr(0, 150);
  const Case cases[] = {
      {unclosed, "main.xml: byte ", ErrorCode::Malformed},
      {main_xml(4, 4, "PRF"), "only areal surfaces (SUR)", ErrorCode::Unsupported},
      {main_xml(4, 4, "SUR", "A"), "Record1/Axes/CX/AxisType is 'A'", ErrorCode::Unsupported},
      {main_xml(4, 3), "bindata/data.bin", ErrorCode::TooLarge},  // 16 points where 12 belong
      {main_xml(4, 5), "bindata/data.bin: byte 128: ends before its 20 points", ErrorCode::Malformed},
      {main_xml(100000, 100000), "", ErrorCode::TooLarge},  // refused from the header, before any allocation
      {main_xml(4, 4, "SUR", "I", "<Record3/>"), "main.xml: byte 22: Record3/MatrixDimension/SizeX is missing",
       ErrorCode::Malformed},
  };
  for (const Case& c : cases) {
    auto r = read(archive(c.xml), "bad.x3p");
    ASSERT_FALSE(r.ok()) << c.expected;
    EXPECT_EQ(r.error().code, c.code) << r.error().message;
    EXPECT_EQ(r.error().message.rfind("bad.x3p: ", 0), 0u) << r.error().message;
    EXPECT_NE(r.error().message.find(c.expected), std::string::npos) << r.error().message;
  }
  auto no_main = read(zip_archive({{"other.xml", "<x/>"}}), "plain.zip");
  ASSERT_FALSE(no_main.ok());
  EXPECT_EQ(no_main.error().code, ErrorCode::Unsupported);
  EXPECT_NE(no_main.error().message.find("plain.zip: a zip without main.xml"), std::string::npos);
  // A checksum file that does not match main.xml.
  auto bad_md5 = read(zip_archive({{"main.xml", main_xml(4, 4)}, {"bindata/data.bin", data},
                                   {"md5checksum.hex", std::string(32, 'a') + " *main.xml\n"}}),
                      "md5.x3p");
  ASSERT_FALSE(bad_md5.ok());
  EXPECT_NE(bad_md5.error().message.find("md5.x3p: main.xml: its MD5 differs"), std::string::npos);
}

TEST(X3p, InvalidPointsAreFilledFromTheirNeighboursAndAListedScanReads) {
  std::vector<double> m(16, 2e-6);
  m[5] = std::numeric_limits<double>::quiet_NaN();  // (1, 1)
  m[15] = 6e-6;
  auto r = read(zip_archive({{"main.xml", main_xml(4, 4)}, {"bindata/data.bin", points(m)}}));
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r.value().info.filled_points, 1u);
  EXPECT_EQ(r.value().map.at(1, 1), 0.0f);  // the mean of four neighbours at the scan's lowest
  EXPECT_EQ(r.value().map.at(3, 3), 1.0f);
  EXPECT_NEAR(r.value().info.depth_mm, 0.004, 1e-12);
  EXPECT_DOUBLE_EQ(r.value().map.pixel_pitch_mm(), 0.01);

  std::string list = "<Record3><MatrixDimension><SizeX>2</SizeX><SizeY>2</SizeY><SizeZ>1</SizeZ></MatrixDimension>"
                     "<DataList><Datum>0</Datum><Datum>1e-6</Datum><Datum></Datum><Datum>3e-6</Datum></DataList>"
                     "</Record3>";
  auto listed = read(zip_archive({{"main.xml", main_xml(2, 2, "SUR", "I", list)}}));
  ASSERT_TRUE(listed.ok()) << listed.error().message;
  EXPECT_EQ(listed.value().info.filled_points, 1u);
  EXPECT_FLOAT_EQ(listed.value().map.at(1, 0), 1.0f / 3);
  EXPECT_FLOAT_EQ(listed.value().map.at(0, 1), 0.5f);  // the empty Datum: the mean of 0 and 3 µm, its neighbours
}

}  // namespace
}  // namespace grain::test
