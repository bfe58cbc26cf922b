// OpenEXR height maps: a bounds-checked pre-scan of the header (sizes are checked before OpenEXR allocates), channel
// choice, decoding through an in-memory Imf::IStream, and encoding through an in-memory Imf::OStream.
#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfDoubleAttribute.h>
#include <OpenEXR/ImfFloatAttribute.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfIO.h>
#include <OpenEXR/ImfInputFile.h>
#include <OpenEXR/ImfOutputFile.h>
#include <OpenEXR/Iex.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <exception>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "height_map_codecs.hpp"

namespace grain::io::detail {
namespace {

// --- header pre-scan ---------------------------------------------------------------------------------------------

// What the first header says about sizes; enough to refuse huge or inconsistent files before OpenEXR allocates
// line-offset tables, tile buffers or the frame buffer.
struct ExrHeaderFacts {
  std::int64_t width = 0;
  std::int64_t height = 0;
  bool tiled = false;
  std::int64_t tile_width = 0;
  std::int64_t tile_height = 0;
  int compression = -1;  // -1 = attribute absent
};

std::uint32_t load_u32(std::span<const std::byte> b, std::size_t at) {
  std::uint32_t v = 0;
  for (int k = 3; k >= 0; --k) v = (v << 8) | std::to_integer<std::uint32_t>(b[at + static_cast<std::size_t>(k)]);
  return v;
}
std::int32_t load_i32(std::span<const std::byte> b, std::size_t at) {
  return static_cast<std::int32_t>(load_u32(b, at));
}

// Reads a NUL-terminated name of at most max_length characters starting at `at`; returns its length.
std::optional<std::size_t> name_length(std::span<const std::byte> b, std::size_t at, std::size_t max_length) {
  for (std::size_t n = 0; n <= max_length && at + n < b.size(); ++n) {
    if (b[at + n] == std::byte{0}) return n;
  }
  return std::nullopt;
}

// Scanlines per chunk of each compression (OpenEXR file layout); 0 = unknown to grain (OpenEXR decides).
std::int64_t lines_per_chunk(int compression) {
  switch (compression) {
    case 0: case 1: case 2: return 1;  // NONE, RLE, ZIPS
    case 3: case 5: return 16;        // ZIP, PXR24
    case 4: case 6: case 7: case 8: return 32;  // PIZ, B44, B44A, DWAA
    case 9: return 256;               // DWAB
    default: return 0;
  }
}

Result<ExrHeaderFacts> scan_header(const DecodeInput& in) {
  const auto b = in.bytes;
  if (b.size() < 8) return malformed_at_byte(in.name, b.size(), "truncated OpenEXR version field");
  const std::uint32_t version = load_u32(b, 4);
  if ((version & 0xffU) != 2) {
    // Only version 2 exists: any other number is more likely damage than a future format.
    return malformed_at_byte(in.name, 4,
                             "OpenEXR version field says " + std::to_string(version & 0xffU) +
                                 ", not 2 (the only OpenEXR file version): a damaged file, or not OpenEXR");
  }
  if ((version & 0x800U) != 0) {
    return error_in(ErrorCode::Unsupported, in.name, "deep OpenEXR data is not a height map");
  }
  ExrHeaderFacts facts;
  facts.tiled = (version & 0x200U) != 0;
  const std::size_t max_name = (version & 0x400U) != 0 ? 255 : 31;
  bool has_data_window = false;
  std::size_t at = 8;
  for (;;) {
    const std::optional<std::size_t> attr_len = name_length(b, at, max_name);
    if (!attr_len) return malformed_at_byte(in.name, at, "unterminated or overlong OpenEXR attribute name");
    const std::string_view attr(reinterpret_cast<const char*>(b.data() + at), *attr_len);
    if (attr.empty()) break;  // end of the (first) header
    const std::size_t type_at = at + *attr_len + 1;
    const std::optional<std::size_t> type_len = name_length(b, type_at, max_name);
    if (!type_len) return malformed_at_byte(in.name, type_at, "unterminated or overlong OpenEXR attribute type");
    const std::string_view type(reinterpret_cast<const char*>(b.data() + type_at), *type_len);
    const std::size_t size_at = type_at + *type_len + 1;
    if (size_at + 4 > b.size()) return malformed_at_byte(in.name, size_at, "truncated OpenEXR attribute size");
    const std::int32_t size = load_i32(b, size_at);
    const std::size_t value_at = size_at + 4;
    if (size < 0 || static_cast<std::uint64_t>(size) > b.size() - value_at) {
      return malformed_at_byte(in.name, size_at,
                               "OpenEXR attribute '" + std::string(attr) + "' of " + std::to_string(size) +
                                   " bytes runs past the end of the file");
    }
    if (attr == "dataWindow" && type == "box2i" && size == 16) {
      const std::int64_t x0 = load_i32(b, value_at);
      const std::int64_t y0 = load_i32(b, value_at + 4);
      const std::int64_t x1 = load_i32(b, value_at + 8);
      const std::int64_t y1 = load_i32(b, value_at + 12);
      facts.width = x1 - x0 + 1;
      facts.height = y1 - y0 + 1;
      has_data_window = true;
    } else if (attr == "tiles" && type == "tiledesc" && size == 9) {
      facts.tile_width = load_u32(b, value_at);
      facts.tile_height = load_u32(b, value_at + 4);
    } else if (attr == "compression" && type == "compression" && size == 1) {
      facts.compression = std::to_integer<int>(b[value_at]);
    } else if (attr == "type" && type == "string") {
      const std::string_view part_type(reinterpret_cast<const char*>(b.data() + value_at),
                                       static_cast<std::size_t>(size));
      if (part_type == "deepscanline" || part_type == "deeptile") {
        return error_in(ErrorCode::Unsupported, in.name, "deep OpenEXR data is not a height map");
      }
      facts.tiled = facts.tiled || part_type == "tiledimage";
    }
    at = value_at + static_cast<std::size_t>(size);
  }
  if (!has_data_window) return malformed_at_byte(in.name, at, "OpenEXR header has no dataWindow");
  return facts;
}

// The limits, and the chunk offset table (8 bytes per chunk, at least one chunk per tile or scanline block of the
// full-resolution level) must fit in the bytes present.
Status check_header_facts(const DecodeInput& in, const ExrHeaderFacts& f) {
  GRAIN_TRY(check_image_size(in.name, f.width, f.height, in.options));
  std::int64_t chunks = 0;
  if (f.tiled) {
    if (f.tile_width <= 0 || f.tile_height <= 0) {
      return error_in(ErrorCode::Malformed, in.name, "tiled OpenEXR file without a valid tile size");
    }
    GRAIN_TRY(check_image_size(in.name, f.tile_width, f.tile_height, in.options));
    chunks = ((f.width + f.tile_width - 1) / f.tile_width) * ((f.height + f.tile_height - 1) / f.tile_height);
  } else if (const std::int64_t lines = lines_per_chunk(f.compression); lines > 0) {
    chunks = (f.height + lines - 1) / lines;
  }
  if (static_cast<std::uint64_t>(chunks) > in.bytes.size() / 8) {
    return error_in(ErrorCode::Malformed, in.name,
                    "OpenEXR image of " + std::to_string(f.width) + " x " + std::to_string(f.height) + " needs " +
                        std::to_string(chunks) + " chunks, more than a file of " + std::to_string(in.bytes.size()) +
                        " bytes can hold");
  }
  return {};
}

// OpenEXR's own process-wide sanity limits, a second line of defence behind the pre-scan (set once: they are
// static in OpenEXR and not synchronised).
void set_library_limits() {
  static std::once_flag once;
  std::call_once(once, [] {
    Imf::Header::setMaxImageSize(1 << 24, 1 << 24);
    Imf::Header::setMaxTileSize(1 << 16, 1 << 16);
  });
}

// --- streams ------------------------------------------------------------------------------------------------------

class MemoryIStream final : public Imf::IStream {
 public:
  MemoryIStream(std::span<const std::byte> bytes, const std::string& name) : Imf::IStream(name.c_str()), bytes_(bytes) {}

  bool read(char c[], int n) override {
    if (n < 0 || static_cast<std::uint64_t>(n) > bytes_.size() - std::min<std::uint64_t>(pos_, bytes_.size())) {
      throw Iex::InputExc("unexpected end of file at byte " + std::to_string(pos_));
    }
    std::memcpy(c, bytes_.data() + pos_, static_cast<std::size_t>(n));
    pos_ += static_cast<std::uint64_t>(n);
    return pos_ < bytes_.size();
  }
  std::uint64_t tellg() override { return pos_; }
  void seekg(std::uint64_t pos) override { pos_ = pos; }  // reads past the end fail in read()

 private:
  std::span<const std::byte> bytes_;
  std::uint64_t pos_ = 0;
};

class MemoryOStream final : public Imf::OStream {
 public:
  MemoryOStream() : Imf::OStream("memory") {}

  void write(const char c[], int n) override {
    const std::size_t end = static_cast<std::size_t>(pos_) + static_cast<std::size_t>(n);
    if (end > data_.size()) data_.resize(end);
    std::memcpy(data_.data() + pos_, c, static_cast<std::size_t>(n));
    pos_ = end;
  }
  std::uint64_t tellp() override { return pos_; }
  void seekp(std::uint64_t pos) override { pos_ = pos; }

  std::vector<std::byte>& data() { return data_; }

 private:
  std::vector<std::byte> data_;
  std::uint64_t pos_ = 0;
};

// --- channel choice -------------------------------------------------------------------------------------------------

std::string channel_names(const Imf::ChannelList& channels) {
  std::string names;
  for (auto it = channels.begin(); it != channels.end(); ++it) {
    if (!names.empty()) names += ", ";
    names += it.name();
  }
  return names.empty() ? "none" : names;
}

Result<std::string> choose_channel(const DecodeInput& in, const Imf::ChannelList& channels) {
  if (!in.options.channel.empty()) {
    if (channels.findChannel(in.options.channel) != nullptr) return in.options.channel;
    return error_in(ErrorCode::Unsupported, in.name,
                    "no channel '" + in.options.channel + "' (channels: " + channel_names(channels) + ")");
  }
  for (const char* preferred : {"Y", "R", "Z"}) {
    if (channels.findChannel(preferred) != nullptr) return std::string(preferred);
  }
  auto first = channels.begin();
  if (first != channels.end()) {
    auto second = first;
    if (++second == channels.end()) return std::string(first.name());
  }
  return error_in(ErrorCode::Unsupported, in.name,
                  "cannot tell which channel holds heights (channels: " + channel_names(channels) +
                      "); none is Y, R or Z: choose one with `channel`");
}

Result<LoadedHeightMap> decode_exr_checked(const DecodeInput& in) {
  MemoryIStream stream(in.bytes, in.name);
  Imf::InputFile file(stream);
  const Imf::Header& header = file.header();
  const Imath::Box2i window = header.dataWindow();
  const std::int64_t width = std::int64_t{window.max.x} - window.min.x + 1;
  const std::int64_t height = std::int64_t{window.max.y} - window.min.y + 1;
  GRAIN_TRY(check_image_size(in.name, width, height, in.options));

  Result<std::string> channel = choose_channel(in, header.channels());
  if (!channel.ok()) return channel.error();
  const Imf::Channel& source = *header.channels().findChannel(channel.value());
  if (source.xSampling != 1 || source.ySampling != 1) {
    return error_in(ErrorCode::Unsupported, in.name, "channel '" + channel.value() + "' is subsampled");
  }
  if (!file.isComplete()) {
    return error_in(ErrorCode::Malformed, in.name, "OpenEXR file is incomplete (truncated?): pixel data missing");
  }

  Result<HeightMap> allocated = allocate_map(in.name, width, height);
  if (!allocated.ok()) return allocated.error();
  LoadedHeightMap loaded{std::move(allocated).value(), {}};
  Imf::FrameBuffer frame;
  frame.insert(channel.value(),
               Imf::Slice::Make(Imf::FLOAT, loaded.map.samples().data(), window, sizeof(float),
                                sizeof(float) * static_cast<std::size_t>(width)));
  file.setFrameBuffer(frame);
  file.readPixels(window.min.y, window.max.y);

  loaded.info.format = ImageFormat::Exr;
  loaded.info.channel = channel.value();
  switch (source.type) {
    case Imf::HALF: loaded.info.sample_type = SampleType::Half; loaded.info.bits_per_sample = 16; break;
    case Imf::FLOAT: loaded.info.sample_type = SampleType::Float; loaded.info.bits_per_sample = 32; break;
    default: loaded.info.sample_type = SampleType::UnsignedInt; loaded.info.bits_per_sample = 32; break;
  }
  double pitch = 0.0;
  if (const auto* d = header.findTypedAttribute<Imf::DoubleAttribute>(kPitchKey)) pitch = d->value();
  if (const auto* f = header.findTypedAttribute<Imf::FloatAttribute>(kPitchKey)) pitch = f->value();
  if (std::isfinite(pitch) && pitch > 0.0) {
    loaded.map.set_pixel_pitch_mm(pitch);
    loaded.info.pitch_from_file = true;
  }
  return loaded;
}

}  // namespace

Result<LoadedHeightMap> decode_exr(const DecodeInput& in) {
  Result<ExrHeaderFacts> facts = scan_header(in);
  if (!facts.ok()) return facts.error();
  GRAIN_TRY(check_header_facts(in, facts.value()));
  set_library_limits();
  try {
    return decode_exr_checked(in);
  } catch (const std::bad_alloc&) {
    return error_in(ErrorCode::TooLarge, in.name, "out of memory while decoding OpenEXR data");
  } catch (const std::exception& e) {
    // Iex::BaseExc derives from std::exception; its messages often start with the stream name already.
    std::string what = e.what();
    if (what.rfind(in.name, 0) == 0) what = what.substr(in.name.size());
    while (!what.empty() && (what.front() == ':' || what.front() == ' ')) what.erase(what.begin());
    return error_in(ErrorCode::Malformed, in.name, "OpenEXR: " + what);
  } catch (...) {
    return error_in(ErrorCode::Malformed, in.name, "OpenEXR: unknown error");
  }
}

Result<std::vector<std::byte>> encode_exr(const HeightMap& map, ExrCompression compression) {
  try {
    MemoryOStream stream;
    {
      Imf::Header header(map.width(), map.height());
      header.compression() = compression == ExrCompression::Piz    ? Imf::PIZ_COMPRESSION
                             : compression == ExrCompression::None ? Imf::NO_COMPRESSION
                                                                   : Imf::ZIP_COMPRESSION;
      header.channels().insert("Y", Imf::Channel(Imf::FLOAT));
      if (map.pixel_pitch_mm() > 0.0) header.insert(kPitchKey, Imf::DoubleAttribute(map.pixel_pitch_mm()));
      Imf::OutputFile file(stream, header);  // writes the offset table when it goes out of scope
      Imf::FrameBuffer frame;
      frame.insert("Y", Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(const_cast<float*>(map.samples().data())),
                                   sizeof(float), sizeof(float) * static_cast<std::size_t>(map.width())));
      file.setFrameBuffer(frame);
      file.writePixels(map.height());
    }
    return std::move(stream.data());
  } catch (const std::bad_alloc&) {
    return Error{ErrorCode::TooLarge, "out of memory while encoding OpenEXR data"};
  } catch (const std::exception& e) {
    return Error{ErrorCode::Internal, std::string("OpenEXR: ") + e.what()};
  }
}

}  // namespace grain::io::detail
