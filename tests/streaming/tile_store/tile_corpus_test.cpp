// Seeds for the tile decoder's fuzz target: valid encoded tiles of a few shapes. With GRAIN_WRITE_CORPUS=DIR they
// are written to DIR/tile/; in any case each must decode back to the tile it came from.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "grain/streaming/tile_codec.hpp"
#include "streaming/tile_store/tile_samples.hpp"

namespace grain::streaming {
namespace {

TEST(TileCorpus, SeedTilesRoundTrip) {
  const char* dir = std::getenv("GRAIN_WRITE_CORPUS");
  const Tile tiles[] = {test::random_tile(1, 0, 0, 0, 1), test::random_tile(2, 12, 3, 20, 2),
                        test::random_tile(3, 200, 17, 400, 3)};
  for (const Tile& tile : tiles) {
    auto bytes = encode_tile(tile);
    ASSERT_TRUE(bytes.ok()) << bytes.error().message;
    auto decoded = decode_tile(bytes.value(), "seed.tile");
    ASSERT_TRUE(decoded.ok()) << decoded.error().message;
    EXPECT_EQ(decoded.value(), tile);
    if (dir == nullptr) continue;
    const auto folder = std::filesystem::path(dir) / "tile";
    std::filesystem::create_directories(folder);
    std::ofstream(folder / ("seed" + std::to_string(tile.id) + ".tile"), std::ios::binary)
        .write(reinterpret_cast<const char*>(bytes.value().data()), static_cast<std::streamsize>(bytes.value().size()));
  }
}

}  // namespace
}  // namespace grain::streaming
