// Tests of the 8-bit RGB PNG writer: read back with libpng's own decoder, atomic failure, argument checks.
#include "grain/io/png_writer.hpp"

#include <gtest/gtest.h>
#include <png.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <tuple>
#include <vector>

#include "grain/io/height_map_io.hpp"
#include "support/test_paths.hpp"

namespace grain::io {
namespace {

namespace fs = std::filesystem;

// A w x h image whose every byte depends on its pixel and channel.
std::vector<std::uint8_t> pattern(int w, int h) {
  std::vector<std::uint8_t> rgb;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      rgb.push_back(static_cast<std::uint8_t>(x * 37 + y * 11));
      rgb.push_back(static_cast<std::uint8_t>(255 - x * 5));
      rgb.push_back(static_cast<std::uint8_t>(y * 53 + 7));
    }
  }
  return rgb;
}

// The file as libpng decodes it (simplified API), with the colour type and depth the file declares.
struct Decoded {
  bool ok = false;
  png_uint_32 width = 0, height = 0;
  png_uint_32 format = 0;
  std::vector<std::uint8_t> rgb;
};

Decoded decode_with_libpng(const fs::path& path) {
  Decoded out;
  png_image image{};
  image.version = PNG_IMAGE_VERSION;
  if (png_image_begin_read_from_file(&image, path.c_str()) == 0) return out;
  out.width = image.width;
  out.height = image.height;
  out.format = image.format;
  image.format = PNG_FORMAT_RGB;
  out.rgb.resize(PNG_IMAGE_SIZE(image));
  out.ok = png_image_finish_read(&image, nullptr, out.rgb.data(), 0, nullptr) != 0;
  png_image_free(&image);
  return out;
}

TEST(PngWriter, RoundtripsRgbBytesExactly) {
  test::ScratchDir dir;
  const fs::path path = dir / "preview.png";
  const std::vector<std::uint8_t> rgb = pattern(37, 21);
  const Status written = write_rgb_png(path, 37, 21, rgb);
  ASSERT_TRUE(written.ok()) << written.error().message;
  const Decoded back = decode_with_libpng(path);
  ASSERT_TRUE(back.ok);
  EXPECT_EQ(back.width, 37u);
  EXPECT_EQ(back.height, 21u);
  EXPECT_EQ(back.format, static_cast<png_uint_32>(PNG_FORMAT_RGB));  // 8-bit RGB, no alpha, no palette
  EXPECT_EQ(back.rgb, rgb);
}

TEST(PngWriter, HeightMapReaderSeesTheLuminance) {
  test::ScratchDir dir;
  const std::vector<std::uint8_t> rgb{255, 0, 0, 0, 255, 0, 0, 0, 255, 90, 90, 90};
  ASSERT_TRUE(write_rgb_png(dir / "four.png", 4, 1, rgb).ok());
  const Result<LoadedHeightMap> back = read_height_map(dir / "four.png");
  ASSERT_TRUE(back.ok()) << back.error().message;
  EXPECT_EQ(back.value().info.channel, "luminance");
  EXPECT_EQ(back.value().info.bits_per_sample, 8);
  EXPECT_NEAR(back.value().map.at(0, 0), 0.2126f, 1e-6f);
  EXPECT_NEAR(back.value().map.at(1, 0), 0.7152f, 1e-6f);
  EXPECT_NEAR(back.value().map.at(2, 0), 0.0722f, 1e-6f);
  EXPECT_NEAR(back.value().map.at(3, 0), 90.0f / 255.0f, 1e-6f);
}

TEST(PngWriter, WritesAPreviewImage) {
  test::ScratchDir dir;
  RgbImage image;
  image.width = 16;
  image.height = 3;
  image.rgb = pattern(16, 3);
  ASSERT_TRUE(write_rgb_png(dir / "p.png", image).ok());
  EXPECT_EQ(decode_with_libpng(dir / "p.png").rgb, image.rgb);
}

TEST(PngWriter, ReplacesAnExistingFile) {
  test::ScratchDir dir;
  const fs::path path = dir / "p.png";
  std::ofstream(path) << "old";
  ASSERT_TRUE(write_rgb_png(path, 2, 2, pattern(2, 2)).ok());
  EXPECT_EQ(decode_with_libpng(path).rgb, pattern(2, 2));
  EXPECT_EQ(std::distance(fs::directory_iterator(dir.path()), fs::directory_iterator()), 1);  // no temporary left
}

TEST(PngWriter, MissingFolderFailsNamingThePathAndLeavesNothing) {
  test::ScratchDir dir;
  const fs::path path = dir / "no" / "such" / "preview.png";
  const Status s = write_rgb_png(path, 4, 4, pattern(4, 4));
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.error().code, ErrorCode::Io);
  EXPECT_NE(s.error().message.find(path.string()), std::string::npos) << s.error().message;
  EXPECT_FALSE(fs::exists(dir / "no"));
  EXPECT_TRUE(fs::is_empty(dir.path()));
}

TEST(PngWriter, RefusesSizesThatDoNotMatchTheBytes) {
  test::ScratchDir dir;
  const fs::path path = dir / "bad.png";
  for (const auto& [w, h, bytes] : {std::tuple{4, 4, 47}, std::tuple{4, 4, 49}, std::tuple{0, 4, 0},
                                    std::tuple{4, -1, 0}, std::tuple{1000001, 1, 3000003}}) {
    const std::vector<std::uint8_t> rgb(static_cast<std::size_t>(bytes), 0);
    const Status s = write_rgb_png(path, w, h, rgb);
    ASSERT_FALSE(s.ok()) << w << " x " << h << ", " << bytes;
    EXPECT_EQ(s.error().code, ErrorCode::InvalidArgument);
    EXPECT_NE(s.error().message.find(path.string()), std::string::npos) << s.error().message;
  }
  EXPECT_TRUE(fs::is_empty(dir.path()));
}

}  // namespace
}  // namespace grain::io
