// Tests of the height-map image readers and writers. Test images of every supported variant are made here with
// libpng, libjpeg, libtiff and OpenEXR directly, so the readers are checked against the libraries' own encoders.
#include "grain/io/height_map_io.hpp"

#include <gtest/gtest.h>

#include <Imath/half.h>
#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfOutputFile.h>
#include <OpenEXR/ImfTiledOutputFile.h>
#include <png.h>
#include <tiffio.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <csetjmp>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <functional>
#include <iterator>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <jpeglib.h>

#include "support/test_paths.hpp"

namespace grain::io {
namespace {

namespace fs = std::filesystem;
using Bytes = std::vector<std::byte>;

Bytes read_file(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::vector<char> chars((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  Bytes bytes(chars.size());
  std::memcpy(bytes.data(), chars.data(), chars.size());
  return bytes;
}

void write_file(const fs::path& path, const Bytes& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
}

HeightMap ramp_map(int w, int h, double pitch) {
  HeightMap map = HeightMap::create(w, h, pitch).value();
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) map.at(x, y) = static_cast<float>(x) * 0.37f - static_cast<float>(y * y) * 0.011f;
  }
  return map;
}

Result<LoadedHeightMap> read_bytes(const Bytes& bytes, const std::string& name, const HeightMapReadOptions& o = {}) {
  return read_height_map(std::span<const std::byte>(bytes), name, o);
}

// --- test image encoders ---------------------------------------------------------------------------------------

// PNG from per-pixel channel values (0 .. 2^depth - 1), packed as libpng expects. setjmp lives in png_encode_rows
// which holds no C++ objects.
struct PngSpec {
  int width = 4;
  int height = 3;
  int color_type = PNG_COLOR_TYPE_GRAY;
  int bit_depth = 8;
  bool interlaced = false;
  std::vector<png_color> palette;
};

void append_png(png_structp png, png_bytep data, std::size_t n) {
  auto* out = static_cast<Bytes*>(png_get_io_ptr(png));
  const auto* p = reinterpret_cast<const std::byte*>(data);
  out->insert(out->end(), p, p + n);
}

bool png_encode_rows(png_structp png, png_infop info, const PngSpec* spec, png_bytepp rows) {
  if (setjmp(png_jmpbuf(png))) return false;
  png_set_IHDR(png, info, static_cast<png_uint_32>(spec->width), static_cast<png_uint_32>(spec->height),
               spec->bit_depth, spec->color_type, spec->interlaced ? PNG_INTERLACE_ADAM7 : PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  if (!spec->palette.empty()) {
    png_set_PLTE(png, info, spec->palette.data(), static_cast<int>(spec->palette.size()));
  }
  png_write_info(png, info);
  png_write_image(png, rows);
  png_write_end(png, info);
  return true;
}

int png_channels(int color_type) {
  switch (color_type) {
    case PNG_COLOR_TYPE_GRAY_ALPHA: return 2;
    case PNG_COLOR_TYPE_RGB: return 3;
    case PNG_COLOR_TYPE_RGB_ALPHA: return 4;
    default: return 1;
  }
}

// value(x, y, channel) gives the stored integer sample.
Bytes encode_png(const PngSpec& spec, const std::function<unsigned(int, int, int)>& value) {
  const int channels = png_channels(spec.color_type);
  const std::size_t row_bytes = (static_cast<std::size_t>(spec.width) * channels * spec.bit_depth + 7) / 8;
  std::vector<unsigned char> data(row_bytes * static_cast<std::size_t>(spec.height), 0);
  for (int y = 0; y < spec.height; ++y) {
    unsigned char* row = data.data() + row_bytes * static_cast<std::size_t>(y);
    for (int x = 0; x < spec.width; ++x) {
      for (int c = 0; c < channels; ++c) {
        const unsigned v = value(x, y, c);
        const std::size_t k = static_cast<std::size_t>(x) * channels + c;
        if (spec.bit_depth == 16) {
          row[2 * k] = static_cast<unsigned char>(v >> 8);
          row[2 * k + 1] = static_cast<unsigned char>(v & 0xff);
        } else if (spec.bit_depth == 8) {
          row[k] = static_cast<unsigned char>(v);
        } else {
          const std::size_t bit = k * static_cast<std::size_t>(spec.bit_depth);
          const int shift = 8 - spec.bit_depth - static_cast<int>(bit % 8);
          row[bit / 8] = static_cast<unsigned char>(row[bit / 8] | (v << shift));
        }
      }
    }
  }
  std::vector<png_bytep> rows(static_cast<std::size_t>(spec.height));
  for (int y = 0; y < spec.height; ++y) rows[static_cast<std::size_t>(y)] = data.data() + row_bytes * y;
  Bytes out;
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png_create_info_struct(png);
  png_set_write_fn(png, &out, append_png, nullptr);
  const bool ok = png_encode_rows(png, info, &spec, rows.data());
  png_destroy_write_struct(&png, &info);
  EXPECT_TRUE(ok);
  return out;
}

struct ExrChannelSpec {
  std::string name;
  Imf::PixelType type = Imf::FLOAT;
};

// value(x, y, channel index) for each channel, written as HALF/FLOAT/UINT.
void write_exr(const fs::path& path, int w, int h, const std::vector<ExrChannelSpec>& channels, bool tiled,
               const std::function<float(int, int, int)>& value, Imf::Compression compression = Imf::ZIP_COMPRESSION) {
  Imf::Header header(w, h);
  header.compression() = compression;
  for (const auto& c : channels) header.channels().insert(c.name, Imf::Channel(c.type));
  std::vector<std::vector<char>> buffers;
  Imf::FrameBuffer frame;
  for (std::size_t k = 0; k < channels.size(); ++k) {
    const std::size_t size = channels[k].type == Imf::HALF ? 2 : 4;
    std::vector<char> data(size * static_cast<std::size_t>(w * h));
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) {
        const float v = value(x, y, static_cast<int>(k));
        char* at = data.data() + size * static_cast<std::size_t>(y * w + x);
        if (channels[k].type == Imf::HALF) {
          const Imath::half hv(v);
          std::memcpy(at, &hv, 2);
        } else if (channels[k].type == Imf::FLOAT) {
          std::memcpy(at, &v, 4);
        } else {
          const auto u = static_cast<std::uint32_t>(v);
          std::memcpy(at, &u, 4);
        }
      }
    }
    buffers.push_back(std::move(data));
    frame.insert(channels[k].name, Imf::Slice(channels[k].type, buffers.back().data(), size, size * w));
  }
  if (tiled) {
    header.setTileDescription(Imf::TileDescription(8, 8, Imf::ONE_LEVEL));
    Imf::TiledOutputFile out(path.c_str(), header);
    out.setFrameBuffer(frame);
    out.writeTiles(0, out.numXTiles() - 1, 0, out.numYTiles() - 1);
  } else {
    Imf::OutputFile out(path.c_str(), header);
    out.setFrameBuffer(frame);
    out.writePixels(h);
  }
}

struct TiffSpec {
  int width = 5;
  int height = 4;
  int bits = 8;
  int samples = 1;
  int format = SAMPLEFORMAT_UINT;
  int photometric = PHOTOMETRIC_MINISBLACK;
  int compression = COMPRESSION_NONE;
  bool tiled = false;
};

// value(x, y, sample) stored as uint8/uint16 or float.
void write_tiff(const fs::path& path, const TiffSpec& s, const std::function<double(int, int, int)>& value) {
  TIFF* t = TIFFOpen(path.c_str(), "w");
  ASSERT_NE(t, nullptr);
  TIFFSetField(t, TIFFTAG_IMAGEWIDTH, static_cast<std::uint32_t>(s.width));
  TIFFSetField(t, TIFFTAG_IMAGELENGTH, static_cast<std::uint32_t>(s.height));
  TIFFSetField(t, TIFFTAG_BITSPERSAMPLE, static_cast<std::uint16_t>(s.bits));
  TIFFSetField(t, TIFFTAG_SAMPLESPERPIXEL, static_cast<std::uint16_t>(s.samples));
  TIFFSetField(t, TIFFTAG_SAMPLEFORMAT, static_cast<std::uint16_t>(s.format));
  TIFFSetField(t, TIFFTAG_PHOTOMETRIC, static_cast<std::uint16_t>(s.photometric));
  TIFFSetField(t, TIFFTAG_PLANARCONFIG, static_cast<std::uint16_t>(PLANARCONFIG_CONTIG));
  TIFFSetField(t, TIFFTAG_COMPRESSION, static_cast<std::uint16_t>(s.compression));
  const std::size_t bytes = static_cast<std::size_t>(s.bits / 8);
  const auto pack = [&](int x, int y, unsigned char* out) {
    for (int c = 0; c < s.samples; ++c) {
      const double v = value(x, y, c);
      unsigned char* at = out + bytes * static_cast<std::size_t>(c);
      if (s.bits == 8) *at = static_cast<unsigned char>(v);
      if (s.bits == 16) {
        const auto u = static_cast<std::uint16_t>(v);
        std::memcpy(at, &u, 2);
      }
      if (s.bits == 32) {
        const auto f = static_cast<float>(v);
        std::memcpy(at, &f, 4);
      }
    }
  };
  const std::size_t pixel = bytes * static_cast<std::size_t>(s.samples);
  if (s.tiled) {
    const int tile = 16;
    TIFFSetField(t, TIFFTAG_TILEWIDTH, static_cast<std::uint32_t>(tile));
    TIFFSetField(t, TIFFTAG_TILELENGTH, static_cast<std::uint32_t>(tile));
    std::vector<unsigned char> buf(pixel * tile * tile);
    for (int ty = 0; ty < s.height; ty += tile) {
      for (int tx = 0; tx < s.width; tx += tile) {
        std::fill(buf.begin(), buf.end(), 0);
        for (int y = ty; y < std::min(ty + tile, s.height); ++y) {
          for (int x = tx; x < std::min(tx + tile, s.width); ++x) {
            pack(x, y, buf.data() + pixel * static_cast<std::size_t>((y - ty) * tile + (x - tx)));
          }
        }
        ASSERT_GE(TIFFWriteTile(t, buf.data(), static_cast<std::uint32_t>(tx), static_cast<std::uint32_t>(ty), 0, 0),
                  0);
      }
    }
  } else {
    TIFFSetField(t, TIFFTAG_ROWSPERSTRIP, static_cast<std::uint32_t>(2));
    std::vector<unsigned char> row(pixel * static_cast<std::size_t>(s.width));
    for (int y = 0; y < s.height; ++y) {
      for (int x = 0; x < s.width; ++x) pack(x, y, row.data() + pixel * static_cast<std::size_t>(x));
      ASSERT_EQ(TIFFWriteScanline(t, row.data(), static_cast<std::uint32_t>(y), 0), 1);
    }
  }
  TIFFClose(t);
}

// A JPEG (quality 98) of gray or RGB pixels value(x, y, channel) in 0..255.
Bytes encode_jpeg(int w, int h, bool colour, bool progressive, const std::function<int(int, int, int)>& value) {
  jpeg_compress_struct c{};
  jpeg_error_mgr e{};
  c.err = jpeg_std_error(&e);
  jpeg_create_compress(&c);
  unsigned char* buffer = nullptr;
  unsigned long size = 0;
  jpeg_mem_dest(&c, &buffer, &size);
  c.image_width = static_cast<JDIMENSION>(w);
  c.image_height = static_cast<JDIMENSION>(h);
  c.input_components = colour ? 3 : 1;
  c.in_color_space = colour ? JCS_RGB : JCS_GRAYSCALE;
  jpeg_set_defaults(&c);
  jpeg_set_quality(&c, 98, TRUE);
  if (progressive) jpeg_simple_progression(&c);
  jpeg_start_compress(&c, TRUE);
  const int channels = colour ? 3 : 1;
  std::vector<unsigned char> row(static_cast<std::size_t>(w * channels));
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      for (int k = 0; k < channels; ++k) row[static_cast<std::size_t>(x * channels + k)] = static_cast<unsigned char>(value(x, y, k));
    }
    JSAMPROW rows[1] = {row.data()};
    jpeg_write_scanlines(&c, rows, 1);
  }
  jpeg_finish_compress(&c);
  Bytes out(size);
  std::memcpy(out.data(), buffer, size);
  std::free(buffer);
  jpeg_destroy_compress(&c);
  return out;
}

std::uint32_t crc32(const unsigned char* data, std::size_t n) {
  std::uint32_t crc = 0xffffffffU;
  for (std::size_t i = 0; i < n; ++i) {
    crc ^= data[i];
    for (int k = 0; k < 8; ++k) crc = (crc >> 1) ^ (0xedb88320U & (0U - (crc & 1U)));
  }
  return ~crc;
}

void put_be32(Bytes& b, std::size_t at, std::uint32_t v) {
  for (int k = 0; k < 4; ++k) b[at + static_cast<std::size_t>(k)] = static_cast<std::byte>(v >> (24 - 8 * k));
}

Bytes small_png() {
  PngSpec spec;
  spec.width = 6;
  spec.height = 5;
  return encode_png(spec, [](int x, int y, int) { return static_cast<unsigned>(x * 40 + y * 3); });
}

// Expects failure whose message names `name`.
void expect_rejected(const Result<LoadedHeightMap>& r, const std::string& name, std::size_t length) {
  ASSERT_FALSE(r.ok()) << "prefix of " << length << " bytes was accepted";
  EXPECT_NE(r.error().message.find(name), std::string::npos) << r.error().message;
}

// --- writers and round trips ----------------------------------------------------------------------------------

TEST(HeightMapIo, RoundtripsExrFloatBitExact) {
  test::ScratchDir dir;
  const HeightMap map = ramp_map(37, 21, 0.05);
  for (ExrCompression c : {ExrCompression::Zip, ExrCompression::Piz, ExrCompression::None}) {
    const fs::path path = dir / "map.exr";
    ASSERT_TRUE(write_height_map_exr(path, map, c).ok());
    const Result<LoadedHeightMap> back = read_height_map(path);
    ASSERT_TRUE(back.ok()) << back.error().message;
    const LoadedHeightMap& loaded = back.value();
    ASSERT_EQ(loaded.map.width(), 37);
    ASSERT_EQ(loaded.map.height(), 21);
    EXPECT_EQ(std::memcmp(loaded.map.samples().data(), map.samples().data(), map.pixel_count() * 4), 0);
    EXPECT_EQ(loaded.map.pixel_pitch_mm(), 0.05);
    EXPECT_TRUE(loaded.info.pitch_from_file);
    EXPECT_EQ(loaded.info.format, ImageFormat::Exr);
    EXPECT_EQ(loaded.info.channel, "Y");
    EXPECT_EQ(loaded.info.sample_type, SampleType::Float);
    EXPECT_EQ(loaded.info.bits_per_sample, 32);
  }
}

TEST(HeightMapIo, RoundtripsPng16WithinOneStep) {
  test::ScratchDir dir;
  HeightMap map = ramp_map(40, 30, 0.025);
  normalize_to_unit_range(map);
  const fs::path path = dir / "map.png";
  ASSERT_TRUE(write_height_map_png16(path, map, 0.0f, 1.0f).ok());
  const Result<LoadedHeightMap> back = read_height_map(path);
  ASSERT_TRUE(back.ok()) << back.error().message;
  const LoadedHeightMap& loaded = back.value();
  ASSERT_EQ(loaded.map.width(), 40);
  ASSERT_EQ(loaded.map.height(), 30);
  for (std::size_t i = 0; i < map.pixel_count(); ++i) {
    ASSERT_NEAR(loaded.map.samples()[i], map.samples()[i], 0.5f / 65535.0f + 1e-7f);
  }
  EXPECT_EQ(loaded.map.pixel_pitch_mm(), 0.025);
  EXPECT_TRUE(loaded.info.pitch_from_file);
  EXPECT_EQ(loaded.info.bits_per_sample, 16);
  EXPECT_EQ(loaded.info.channel, "gray");
}

TEST(HeightMapIo, Png16ClampsOutsideTheRange) {
  test::ScratchDir dir;
  HeightMap map = HeightMap::create(3, 1, 0.0).value();
  map.at(0, 0) = -5.0f;
  map.at(1, 0) = 0.5f;
  map.at(2, 0) = 9.0f;
  ASSERT_TRUE(write_height_map_png16(dir / "c.png", map, 0.0f, 1.0f).ok());
  const LoadedHeightMap back = read_height_map(dir / "c.png").value();
  EXPECT_EQ(back.map.at(0, 0), 0.0f);
  EXPECT_NEAR(back.map.at(1, 0), 0.5f, 1e-5f);
  EXPECT_EQ(back.map.at(2, 0), 1.0f);
  EXPECT_FALSE(back.info.pitch_from_file);
  EXPECT_EQ(back.map.pixel_pitch_mm(), 0.0);
}

TEST(HeightMapIo, WriteChoosesFormatByExtension) {
  test::ScratchDir dir;
  const HeightMap map = ramp_map(8, 8, 0.1);
  ASSERT_TRUE(write_height_map(dir / "a.exr", map).ok());
  ASSERT_TRUE(write_height_map(dir / "b.PNG", map).ok());
  EXPECT_EQ(read_height_map(dir / "a.exr").value().info.format, ImageFormat::Exr);
  const LoadedHeightMap png = read_height_map(dir / "b.PNG").value();
  EXPECT_EQ(png.info.format, ImageFormat::Png);
  EXPECT_EQ(png.map.min(), 0.0f);  // [min, max] of the map spans 0..65535
  EXPECT_EQ(png.map.max(), 1.0f);
  const Status bad = write_height_map(dir / "c.tif", map);
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.error().code, ErrorCode::InvalidArgument);
  EXPECT_NE(bad.error().message.find("c.tif"), std::string::npos);
  EXPECT_FALSE(fs::exists(dir / "c.tif"));
}

TEST(HeightMapIo, WritersRejectBadArguments) {
  test::ScratchDir dir;
  EXPECT_EQ(write_height_map_exr(dir / "e.exr", HeightMap()).error().code, ErrorCode::InvalidArgument);
  const HeightMap map = ramp_map(2, 2, 0.0);
  EXPECT_EQ(write_height_map_png16(dir / "p.png", map, 1.0f, 1.0f).error().code, ErrorCode::InvalidArgument);
  EXPECT_FALSE(fs::exists(dir / "p.png"));
  const Status missing_dir = write_height_map(dir / "no" / "such" / "x.exr", map);
  ASSERT_FALSE(missing_dir.ok());
  EXPECT_EQ(missing_dir.error().code, ErrorCode::Io);
}

// --- PNG variants ----------------------------------------------------------------------------------------------

TEST(HeightMapIoPng, ReadsEightBitGray) {
  PngSpec spec;
  const Bytes png = encode_png(spec, [](int x, int y, int) { return static_cast<unsigned>(x * 60 + y); });
  const LoadedHeightMap m = read_bytes(png, "g8.png").value();
  ASSERT_EQ(m.map.width(), 4);
  ASSERT_EQ(m.map.height(), 3);
  EXPECT_FLOAT_EQ(m.map.at(3, 2), 182.0f / 255.0f);
  EXPECT_FLOAT_EQ(m.map.at(0, 0), 0.0f);
  EXPECT_EQ(m.info.bits_per_sample, 8);
  EXPECT_EQ(m.info.channel, "gray");
}

TEST(HeightMapIoPng, KeepsSixteenBitPrecision) {
  PngSpec spec;
  spec.bit_depth = 16;
  const Bytes png = encode_png(spec, [](int x, int y, int) { return static_cast<unsigned>(1 + x * 257 + y * 20000); });
  const LoadedHeightMap m = read_bytes(png, "g16.png").value();
  EXPECT_FLOAT_EQ(m.map.at(0, 0), 1.0f / 65535.0f);
  EXPECT_FLOAT_EQ(m.map.at(3, 2), (1.0f + 3 * 257 + 40000) / 65535.0f);
  EXPECT_EQ(m.info.bits_per_sample, 16);
}

TEST(HeightMapIoPng, GrayAlphaIgnoresAlpha) {
  PngSpec spec;
  spec.color_type = PNG_COLOR_TYPE_GRAY_ALPHA;
  const Bytes png = encode_png(spec, [](int x, int, int c) { return c == 0 ? static_cast<unsigned>(x * 50) : 7u; });
  const LoadedHeightMap m = read_bytes(png, "ga.png").value();
  EXPECT_FLOAT_EQ(m.map.at(2, 1), 100.0f / 255.0f);
  EXPECT_EQ(m.info.channel, "gray");
}

TEST(HeightMapIoPng, ColourBecomesRec709Luminance) {
  for (int color_type : {PNG_COLOR_TYPE_RGB, PNG_COLOR_TYPE_RGB_ALPHA}) {
    for (int depth : {8, 16}) {
      PngSpec spec;
      spec.color_type = color_type;
      spec.bit_depth = depth;
      const unsigned full = depth == 16 ? 65535u : 255u;
      // Pixel (x, 0): pure red, green, blue, white; alpha 0 everywhere (ignored).
      const Bytes png = encode_png(spec, [&](int x, int, int c) {
        if (c == 3) return 0u;
        return (x == 3 || x == c) ? full : 0u;
      });
      const LoadedHeightMap m = read_bytes(png, "rgb.png").value();
      EXPECT_NEAR(m.map.at(0, 0), 0.2126f, 1e-6f);
      EXPECT_NEAR(m.map.at(1, 0), 0.7152f, 1e-6f);
      EXPECT_NEAR(m.map.at(2, 0), 0.0722f, 1e-6f);
      EXPECT_NEAR(m.map.at(3, 0), 1.0f, 1e-6f);
      EXPECT_EQ(m.info.channel, "luminance");
      EXPECT_EQ(m.info.bits_per_sample, depth);
    }
  }
}

TEST(HeightMapIoPng, ReadsPalette) {
  PngSpec spec;
  spec.color_type = PNG_COLOR_TYPE_PALETTE;
  spec.palette = {{0, 0, 0}, {255, 255, 255}, {255, 0, 0}};
  const Bytes png = encode_png(spec, [](int x, int, int) { return static_cast<unsigned>(x % 3); });
  const LoadedHeightMap m = read_bytes(png, "pal.png").value();
  EXPECT_FLOAT_EQ(m.map.at(0, 0), 0.0f);
  EXPECT_NEAR(m.map.at(1, 0), 1.0f, 1e-6f);
  EXPECT_NEAR(m.map.at(2, 0), 0.2126f, 1e-6f);
}

TEST(HeightMapIoPng, ReadsLowBitGray) {
  for (int depth : {1, 2, 4}) {
    PngSpec spec;
    spec.width = 11;  // rows do not end on a byte boundary
    spec.bit_depth = depth;
    const unsigned top = (1u << depth) - 1;
    const Bytes png = encode_png(spec, [&](int x, int y, int) { return static_cast<unsigned>(x + y) % (top + 1); });
    const LoadedHeightMap m = read_bytes(png, "low.png").value();
    for (int y = 0; y < spec.height; ++y) {
      for (int x = 0; x < spec.width; ++x) {
        EXPECT_NEAR(m.map.at(x, y), static_cast<float>((x + y) % (top + 1)) / static_cast<float>(top), 1e-6f)
            << "depth " << depth;
      }
    }
    EXPECT_EQ(m.info.bits_per_sample, depth);
  }
}

TEST(HeightMapIoPng, ReadsInterlaced) {
  PngSpec spec;
  spec.width = 13;
  spec.height = 9;
  spec.bit_depth = 16;
  spec.interlaced = true;
  const Bytes png = encode_png(spec, [](int x, int y, int) { return static_cast<unsigned>(x * 1000 + y * 7); });
  const LoadedHeightMap m = read_bytes(png, "adam7.png").value();
  for (int y = 0; y < 9; ++y) {
    for (int x = 0; x < 13; ++x) ASSERT_FLOAT_EQ(m.map.at(x, y), static_cast<float>(x * 1000 + y * 7) / 65535.0f);
  }
}

TEST(HeightMapIoPng, RejectsEveryTruncation) {
  const Bytes png = small_png();
  for (std::size_t n = 0; n < png.size(); ++n) {
    const Bytes prefix(png.begin(), png.begin() + static_cast<std::ptrdiff_t>(n));
    expect_rejected(read_bytes(prefix, "cut.png"), "cut.png", n);
  }
  EXPECT_TRUE(read_bytes(png, "whole.png").ok());
}

TEST(HeightMapIoPng, DetectsEveryFlippedByte) {
  const Bytes png = small_png();
  for (std::size_t i = 0; i < png.size(); ++i) {
    Bytes bad = png;
    bad[i] ^= std::byte{0x10};
    const Result<LoadedHeightMap> r = read_bytes(bad, "flip.png");
    EXPECT_FALSE(r.ok()) << "flip at byte " << i << " was not detected";
  }
}

TEST(HeightMapIoPng, RejectsHugeDimensionsBeforeDecoding) {
  Bytes png = small_png();
  // IHDR data starts at byte 16 (8 signature + 4 length + 4 type); its CRC follows the 13 data bytes.
  put_be32(png, 16, 30000);
  put_be32(png, 20, 30000);
  put_be32(png, 29, crc32(reinterpret_cast<const unsigned char*>(png.data()) + 12, 17));
  const Result<LoadedHeightMap> r = read_bytes(png, "huge.png");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::TooLarge) << r.error().message;
  EXPECT_NE(r.error().message.find("huge.png"), std::string::npos);
  // Within the pixel limit but far more pixels than the compressed bytes can hold.
  HeightMapReadOptions generous;
  generous.max_pixels = std::uint64_t{1} << 32;
  const Result<LoadedHeightMap> r2 = read_bytes(png, "huge.png", generous);
  ASSERT_FALSE(r2.ok());
  EXPECT_EQ(r2.error().code, ErrorCode::Malformed) << r2.error().message;
}

TEST(HeightMapIoPng, HonoursMaxPixels) {
  HeightMapReadOptions tiny;
  tiny.max_pixels = 29;  // the image has 30
  const Result<LoadedHeightMap> r = read_bytes(small_png(), "limit.png", tiny);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::TooLarge);
  tiny.max_pixels = 30;
  EXPECT_TRUE(read_bytes(small_png(), "limit.png", tiny).ok());
}

// --- OpenEXR variants ------------------------------------------------------------------------------------------

float exr_value(int x, int y, int channel) { return static_cast<float>(x * 3 + y * 100 + channel * 10000); }

TEST(HeightMapIoExr, ReadsScanlineAndTiledOfEveryPixelType) {
  test::ScratchDir dir;
  for (bool tiled : {false, true}) {
    for (Imf::PixelType type : {Imf::HALF, Imf::FLOAT, Imf::UINT}) {
      const fs::path path = dir / "v.exr";
      write_exr(path, 19, 11, {{"Y", type}}, tiled, exr_value);
      const Result<LoadedHeightMap> r = read_height_map(path);
      ASSERT_TRUE(r.ok()) << r.error().message;
      const LoadedHeightMap& m = r.value();
      ASSERT_EQ(m.map.width(), 19);
      ASSERT_EQ(m.map.height(), 11);
      for (int y = 0; y < 11; ++y) {
        for (int x = 0; x < 19; ++x) {
          // Values up to 1054 are integers exact in half precision too.
          ASSERT_EQ(m.map.at(x, y), exr_value(x, y, 0)) << "tiled " << tiled << " type " << type;
        }
      }
      EXPECT_EQ(m.info.sample_type,
                type == Imf::HALF ? SampleType::Half : (type == Imf::FLOAT ? SampleType::Float : SampleType::UnsignedInt));
      EXPECT_EQ(m.info.bits_per_sample, type == Imf::HALF ? 16 : 32);
      EXPECT_FALSE(m.info.pitch_from_file);
    }
  }
}

TEST(HeightMapIoExr, ChoosesYThenRThenZThenTheOnlyChannel) {
  test::ScratchDir dir;
  struct Case {
    std::vector<ExrChannelSpec> channels;
    std::string expected;
  };
  const std::vector<Case> cases = {
      {{{"B"}, {"G"}, {"R"}, {"Y"}}, "Y"},
      {{{"B"}, {"G"}, {"R"}}, "R"},
      {{{"A"}, {"Z"}}, "Z"},
      {{{"height"}}, "height"},
  };
  for (const Case& c : cases) {
    const fs::path path = dir / "c.exr";
    write_exr(path, 4, 4, c.channels, false, exr_value);
    const Result<LoadedHeightMap> r = read_height_map(path);
    ASSERT_TRUE(r.ok()) << r.error().message;
    EXPECT_EQ(r.value().info.channel, c.expected);
    // Channels are stored sorted by name; the value tells which one was read.
    std::vector<std::string> names;
    for (const auto& ch : c.channels) names.push_back(ch.name);
    const auto index = static_cast<std::size_t>(std::find(names.begin(), names.end(), c.expected) - names.begin());
    EXPECT_EQ(r.value().map.at(1, 1), exr_value(1, 1, static_cast<int>(index)));
  }
}

TEST(HeightMapIoExr, ChannelOptionPicksAnyChannel) {
  test::ScratchDir dir;
  const fs::path path = dir / "n.exr";
  write_exr(path, 4, 4, {{"Y"}, {"depth"}}, false, exr_value);
  HeightMapReadOptions o;
  o.channel = "depth";
  const LoadedHeightMap m = read_height_map(path, o).value();
  EXPECT_EQ(m.info.channel, "depth");
  EXPECT_EQ(m.map.at(2, 3), exr_value(2, 3, 1));
}

TEST(HeightMapIoExr, MissingOrAmbiguousChannelListsTheChannels) {
  test::ScratchDir dir;
  const fs::path path = dir / "amb.exr";
  write_exr(path, 4, 4, {{"depth"}, {"mask"}}, false, exr_value);
  const Result<LoadedHeightMap> ambiguous = read_height_map(path);
  ASSERT_FALSE(ambiguous.ok());
  EXPECT_EQ(ambiguous.error().code, ErrorCode::Unsupported);
  EXPECT_NE(ambiguous.error().message.find("depth, mask"), std::string::npos) << ambiguous.error().message;
  EXPECT_NE(ambiguous.error().message.find(path.string()), std::string::npos);
  HeightMapReadOptions o;
  o.channel = "Y";
  const Result<LoadedHeightMap> missing = read_height_map(path, o);
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.error().message.find("'Y'"), std::string::npos);
  EXPECT_NE(missing.error().message.find("depth, mask"), std::string::npos);
}

TEST(HeightMapIoExr, RejectsNonFiniteSamples) {
  test::ScratchDir dir;
  const fs::path path = dir / "nan.exr";
  write_exr(path, 4, 4, {{"Y"}}, false, [](int x, int y, int) {
    return x == 2 && y == 1 ? std::numeric_limits<float>::quiet_NaN() : 1.0f;
  });
  const Result<LoadedHeightMap> r = read_height_map(path);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::Malformed);
  EXPECT_NE(r.error().message.find("(2, 1)"), std::string::npos) << r.error().message;
}

TEST(HeightMapIoExr, RejectsEveryTruncation) {
  test::ScratchDir dir;
  for (bool tiled : {false, true}) {
    const fs::path path = dir / "t.exr";
    write_exr(path, 9, 7, {{"Y", Imf::HALF}}, tiled, exr_value, Imf::NO_COMPRESSION);
    const Bytes exr = read_file(path);
    for (std::size_t n = 0; n < exr.size(); ++n) {
      const Bytes prefix(exr.begin(), exr.begin() + static_cast<std::ptrdiff_t>(n));
      expect_rejected(read_bytes(prefix, "cut.exr"), "cut.exr", n);
    }
    EXPECT_TRUE(read_bytes(exr, "whole.exr").ok());
  }
}

// A file with the OpenEXR magic but another version number: damage, said with the byte and both numbers.
TEST(HeightMapIoExr, AnotherVersionNumberIsMalformedAtByteFour) {
  test::ScratchDir dir;
  write_exr(dir / "v.exr", 4, 4, {{"Y"}}, false, exr_value);
  Bytes exr = read_file(dir / "v.exr");
  exr[4] = std::byte{54};
  const Result<LoadedHeightMap> r = read_bytes(exr, "v54.exr");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::Malformed);
  EXPECT_NE(r.error().message.find("v54.exr: byte 4: OpenEXR version field says 54, not 2"), std::string::npos)
      << r.error().message;
}

TEST(HeightMapIoExr, RejectsHugeDataWindowBeforeDecoding) {
  test::ScratchDir dir;
  const fs::path path = dir / "w.exr";
  write_exr(path, 4, 4, {{"Y"}}, false, exr_value);
  Bytes exr = read_file(path);
  const std::string key = "dataWindow";
  const auto at = std::search(exr.begin(), exr.end(), reinterpret_cast<const std::byte*>(key.data()),
                              reinterpret_cast<const std::byte*>(key.data()) + key.size());
  ASSERT_NE(at, exr.end());
  // name\0 "box2i"\0 size(4) then xmin ymin xmax ymax: make xmax and ymax 40000.
  const std::size_t value = static_cast<std::size_t>(at - exr.begin()) + key.size() + 1 + 6 + 4;
  for (std::size_t k : {value + 8, value + 12}) {
    const std::uint32_t v = 40000;
    std::memcpy(exr.data() + k, &v, 4);
  }
  const Result<LoadedHeightMap> r = read_bytes(exr, "huge.exr");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::TooLarge) << r.error().message;
  HeightMapReadOptions generous;
  generous.max_pixels = std::uint64_t{1} << 34;
  const Result<LoadedHeightMap> r2 = read_bytes(exr, "huge.exr", generous);
  ASSERT_FALSE(r2.ok());  // the offset table alone would not fit in the file
  EXPECT_EQ(r2.error().code, ErrorCode::Malformed) << r2.error().message;
}

// --- TIFF variants --------------------------------------------------------------------------------------------

TEST(HeightMapIoTiff, ReadsGrayOfEachDepthInStripsAndTiles) {
  test::ScratchDir dir;
  struct Case {
    int bits;
    int format;
    double scale;
  };
  for (const Case& c : {Case{8, SAMPLEFORMAT_UINT, 255.0}, Case{16, SAMPLEFORMAT_UINT, 65535.0},
                        Case{32, SAMPLEFORMAT_IEEEFP, 1.0}}) {
    for (bool tiled : {false, true}) {
      for (int compression : {COMPRESSION_NONE, COMPRESSION_LZW}) {
        TiffSpec spec;
        spec.width = 21;
        spec.height = 18;
        spec.bits = c.bits;
        spec.format = c.format;
        spec.tiled = tiled;
        spec.compression = compression;
        const fs::path path = dir / "g.tif";
        write_tiff(path, spec, [](int x, int y, int) { return x * 11 + y; });
        const Result<LoadedHeightMap> r = read_height_map(path);
        ASSERT_TRUE(r.ok()) << r.error().message;
        const LoadedHeightMap& m = r.value();
        ASSERT_EQ(m.map.width(), 21);
        ASSERT_EQ(m.map.height(), 18);
        for (int y = 0; y < 18; ++y) {
          for (int x = 0; x < 21; ++x) {
            ASSERT_FLOAT_EQ(m.map.at(x, y), static_cast<float>((x * 11 + y) / c.scale));
          }
        }
        EXPECT_EQ(m.info.format, ImageFormat::Tiff);
        EXPECT_EQ(m.info.bits_per_sample, c.bits);
      }
    }
  }
}

TEST(HeightMapIoTiff, ReadsRgbAsLuminanceAndMinIsWhite) {
  test::ScratchDir dir;
  TiffSpec rgb;
  rgb.samples = 3;
  rgb.photometric = PHOTOMETRIC_RGB;
  write_tiff(dir / "rgb.tif", rgb, [](int x, int, int c) { return x == c ? 255 : 0; });
  const LoadedHeightMap m = read_height_map(dir / "rgb.tif").value();
  EXPECT_NEAR(m.map.at(0, 0), 0.2126f, 1e-6f);
  EXPECT_NEAR(m.map.at(1, 0), 0.7152f, 1e-6f);
  EXPECT_EQ(m.info.channel, "luminance");
  TiffSpec white;
  white.photometric = PHOTOMETRIC_MINISWHITE;
  write_tiff(dir / "w.tif", white, [](int x, int, int) { return x * 50; });
  EXPECT_NEAR(read_height_map(dir / "w.tif").value().map.at(1, 0), 1.0f - 50.0f / 255.0f, 1e-6f);
}

TEST(HeightMapIoTiff, RejectsEveryTruncation) {
  test::ScratchDir dir;
  TiffSpec spec;
  write_tiff(dir / "t.tif", spec, [](int x, int y, int) { return x + y; });
  const Bytes tiff = read_file(dir / "t.tif");
  for (std::size_t n = 0; n < tiff.size(); ++n) {
    const Bytes prefix(tiff.begin(), tiff.begin() + static_cast<std::ptrdiff_t>(n));
    const Result<LoadedHeightMap> r = read_bytes(prefix, "cut.tif");
    // libtiff writes the directory after the pixels: every prefix lacks it or a strip.
    expect_rejected(r, "cut.tif", n);
  }
  EXPECT_TRUE(read_bytes(tiff, "whole.tif").ok());
}

// --- JPEG ----------------------------------------------------------------------------------------------------

TEST(HeightMapIoJpeg, ReadsGrayAndColour) {
  const Bytes gray = encode_jpeg(24, 16, false, false, [](int x, int, int) { return 40 + x * 4; });
  const LoadedHeightMap g = read_bytes(gray, "g.jpg").value();
  ASSERT_EQ(g.map.width(), 24);
  ASSERT_EQ(g.map.height(), 16);
  EXPECT_NEAR(g.map.at(10, 5), (40 + 40) / 255.0f, 3.0f / 255.0f);
  EXPECT_EQ(g.info.channel, "gray");
  EXPECT_EQ(g.info.format, ImageFormat::Jpeg);
  const Bytes colour = encode_jpeg(16, 16, true, true, [](int, int, int c) { return c == 1 ? 200 : 50; });
  const LoadedHeightMap c = read_bytes(colour, "c.jpg").value();
  EXPECT_NEAR(c.map.at(8, 8), (0.2126f * 50 + 0.7152f * 200 + 0.0722f * 50) / 255.0f, 4.0f / 255.0f);
  EXPECT_EQ(c.info.channel, "luminance");
}

TEST(HeightMapIoJpeg, RejectsEveryTruncation) {
  const Bytes jpeg = encode_jpeg(16, 16, false, false, [](int x, int y, int) { return (x * y) % 256; });
  for (std::size_t n = 0; n < jpeg.size(); ++n) {
    const Bytes prefix(jpeg.begin(), jpeg.begin() + static_cast<std::ptrdiff_t>(n));
    expect_rejected(read_bytes(prefix, "cut.jpg"), "cut.jpg", n);
  }
  EXPECT_TRUE(read_bytes(jpeg, "whole.jpg").ok());
}

// Where a JPEG stops is said as the part of the file: its header markers, or the scanline the pixels stopped at.
TEST(HeightMapIoJpeg, SaysWhereTheFileStopped) {
  const Bytes jpeg = encode_jpeg(16, 64, false, false, [](int x, int y, int) { return (x * y) % 256; });
  const Result<LoadedHeightMap> header = read_bytes(Bytes(jpeg.begin(), jpeg.begin() + 30), "h.jpg");
  ASSERT_FALSE(header.ok());
  EXPECT_NE(header.error().message.find("h.jpg: JPEG in its header markers: "), std::string::npos)
      << header.error().message;
  const Result<LoadedHeightMap> pixels =
      read_bytes(Bytes(jpeg.begin(), jpeg.begin() + static_cast<std::ptrdiff_t>(jpeg.size() * 3 / 4)), "p.jpg");
  ASSERT_FALSE(pixels.ok());
  EXPECT_NE(pixels.error().message.find("p.jpg: JPEG at scanline "), std::string::npos) << pixels.error().message;
  EXPECT_NE(pixels.error().message.find(" of 64: "), std::string::npos) << pixels.error().message;
}

TEST(HeightMapIoJpeg, RejectsHugeDimensions) {
  Bytes jpeg = encode_jpeg(16, 16, false, false, [](int, int, int) { return 9; });
  // SOF0: FF C0, length(2), precision(1), height(2), width(2).
  for (std::size_t i = 0; i + 8 < jpeg.size(); ++i) {
    if (jpeg[i] == std::byte{0xff} && jpeg[i + 1] == std::byte{0xc0}) {
      jpeg[i + 5] = jpeg[i + 7] = std::byte{0xea};  // 60000 x 60000 (libjpeg's own cap is 65500)
      jpeg[i + 6] = jpeg[i + 8] = std::byte{0x60};
      break;
    }
  }
  const Result<LoadedHeightMap> r = read_bytes(jpeg, "huge.jpg");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::TooLarge) << r.error().message;
}

// --- dispatch, files, options -----------------------------------------------------------------------------------

TEST(HeightMapIo, RandomBytesAreUnsupported) {
  std::mt19937 rng(1234);
  Bytes noise(300);
  for (auto& b : noise) b = static_cast<std::byte>(rng() & 0xffU);
  noise[0] = std::byte{0x12};  // not a magic number by construction
  const Result<LoadedHeightMap> r = read_bytes(noise, "noise.bin");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::Unsupported);
  EXPECT_NE(r.error().message.find("noise.bin"), std::string::npos);
  EXPECT_EQ(read_bytes(Bytes(), "empty.png").error().code, ErrorCode::Unsupported);
}

TEST(HeightMapIo, FormatFollowsMagicBytesNotExtension) {
  test::ScratchDir dir;
  write_file(dir / "really_png.exr", small_png());
  const Result<LoadedHeightMap> r = read_height_map(dir / "really_png.exr");
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r.value().info.format, ImageFormat::Png);
}

TEST(HeightMapIo, MissingFileOrFolderIsIoError) {
  test::ScratchDir dir;
  const Result<LoadedHeightMap> missing = read_height_map(dir / "absent.png");
  ASSERT_FALSE(missing.ok());
  EXPECT_EQ(missing.error().code, ErrorCode::Io);
  EXPECT_NE(missing.error().message.find((dir / "absent.png").string()), std::string::npos);
  const Result<LoadedHeightMap> folder = read_height_map(dir.path());
  ASSERT_FALSE(folder.ok());
  EXPECT_EQ(folder.error().code, ErrorCode::Io);
  EXPECT_NE(folder.error().message.find(dir.path().string()), std::string::npos);
}

TEST(HeightMapIo, NormalizeOptionMapsRangeToUnit) {
  test::ScratchDir dir;
  ASSERT_TRUE(write_height_map_exr(dir / "n.exr", ramp_map(9, 9, 0.1)).ok());
  HeightMapReadOptions o;
  o.normalize = true;
  const LoadedHeightMap m = read_height_map(dir / "n.exr", o).value();
  EXPECT_EQ(m.map.min(), 0.0f);
  EXPECT_EQ(m.map.max(), 1.0f);
  const LoadedHeightMap raw = read_height_map(dir / "n.exr").value();
  EXPECT_LT(raw.map.min(), 0.0f);  // values as they are by default
}

TEST(HeightMapIo, PitchOptionOverridesTheFile) {
  test::ScratchDir dir;
  ASSERT_TRUE(write_height_map_exr(dir / "p.exr", ramp_map(4, 4, 0.1)).ok());
  HeightMapReadOptions o;
  o.pixel_pitch_mm = 0.02;
  const LoadedHeightMap m = read_height_map(dir / "p.exr", o).value();
  EXPECT_EQ(m.map.pixel_pitch_mm(), 0.02);
  EXPECT_FALSE(m.info.pitch_from_file);
  o.pixel_pitch_mm = -1.0;
  EXPECT_EQ(read_height_map(dir / "p.exr", o).error().code, ErrorCode::InvalidArgument);
}

TEST(HeightMapIo, ReadsRealTextures) {
  const auto gravel = test::shared_data_file("textures/gravel.png");
  const auto caustics = test::shared_data_file("textures/caustics_gray.jpg");
  if (!gravel || !caustics) GTEST_SKIP() << "shared textures absent";
  const Result<LoadedHeightMap> g = read_height_map(*gravel);
  ASSERT_TRUE(g.ok()) << g.error().message;
  EXPECT_EQ(g.value().map.width(), 512);
  EXPECT_EQ(g.value().map.height(), 512);
  EXPECT_EQ(g.value().info.bits_per_sample, 8);
  EXPECT_LT(g.value().map.min(), g.value().map.max());
  const Result<LoadedHeightMap> c = read_height_map(*caustics);
  ASSERT_TRUE(c.ok()) << c.error().message;
  EXPECT_EQ(c.value().map.width(), 300);
  EXPECT_EQ(c.value().map.height(), 300);
  EXPECT_EQ(c.value().info.format, ImageFormat::Jpeg);
  EXPECT_GE(c.value().map.min(), 0.0f);
  EXPECT_LE(c.value().map.max(), 1.0f);
}

}  // namespace
}  // namespace grain::io
