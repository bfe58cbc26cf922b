// Height-map image files: format detection by magic bytes, file mapping, limits and post-processing shared by the
// codecs, and the writers' AtomicFile plumbing.
#include "grain/io/height_map_io.hpp"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <new>
#include <optional>

#include "grain/io/atomic_file.hpp"
#include "height_map_codecs.hpp"

namespace grain::io {

std::string_view image_format_name(ImageFormat format) {
  switch (format) {
    case ImageFormat::Exr: return "exr";
    case ImageFormat::Png: return "png";
    case ImageFormat::Jpeg: return "jpeg";
    case ImageFormat::Tiff: return "tiff";
    case ImageFormat::X3p: return "x3p";
  }
  return "unknown";
}

std::string_view sample_type_name(SampleType type) {
  switch (type) {
    case SampleType::UnsignedInt: return "uint";
    case SampleType::SignedInt: return "int";
    case SampleType::Half: return "half";
    case SampleType::Float: return "float";
  }
  return "unknown";
}

namespace detail {

Status check_image_size(const std::string& name, std::int64_t width, std::int64_t height,
                        const HeightMapReadOptions& options) {
  if (width <= 0 || height <= 0) {
    return error_in(ErrorCode::Malformed, name,
                    "image size " + std::to_string(width) + " x " + std::to_string(height) + " is not positive");
  }
  // Each factor below 2^32 keeps the product inside 64 bits; larger ones fail the per-side test first.
  const std::uint64_t w = static_cast<std::uint64_t>(width);
  const std::uint64_t h = static_cast<std::uint64_t>(height);
  const std::uint64_t limit = std::min<std::uint64_t>(options.max_pixels, std::uint64_t{1} << 40);
  if (w > limit || h > limit || w * h > limit || w > 0x7fffffffU || h > 0x7fffffffU) {
    return error_in(ErrorCode::TooLarge, name,
                    "image of " + std::to_string(width) + " x " + std::to_string(height) +
                        " pixels exceeds the limit of " + std::to_string(options.max_pixels) + " pixels");
  }
  return {};
}

Result<HeightMap> allocate_map(const std::string& name, std::int64_t width, std::int64_t height) {
  Result<HeightMap> map = HeightMap::create(static_cast<std::int32_t>(width), static_cast<std::int32_t>(height), 0.0);
  if (!map.ok()) return error_in(map.error().code, name, map.error().message);
  return map;
}

Status write_bytes_atomically(const std::filesystem::path& path, std::span<const std::byte> bytes) {
  Result<AtomicFile> file = AtomicFile::create(path);
  if (!file.ok()) return file.error();
  GRAIN_TRY(file.value().write(bytes));
  return file.value().commit();
}

}  // namespace detail

namespace {

std::optional<ImageFormat> detect_format(std::span<const std::byte> bytes) {
  const auto starts_with = [&](std::initializer_list<unsigned char> magic) {
    if (bytes.size() < magic.size()) return false;
    std::size_t i = 0;
    for (const unsigned char m : magic) {
      if (std::to_integer<unsigned char>(bytes[i++]) != m) return false;
    }
    return true;
  };
  if (starts_with({0x76, 0x2f, 0x31, 0x01})) return ImageFormat::Exr;
  if (starts_with({0x89, 0x50, 0x4e, 0x47})) return ImageFormat::Png;
  if (starts_with({0xff, 0xd8, 0xff})) return ImageFormat::Jpeg;
  if (starts_with({0x49, 0x49, 0x2a, 0x00}) || starts_with({0x4d, 0x4d, 0x00, 0x2a})) return ImageFormat::Tiff;
  if (starts_with({0x50, 0x4b, 0x03, 0x04})) return ImageFormat::X3p;  // a zip: the reader looks for main.xml
  return std::nullopt;
}

// Rejects heights that are NaN or infinite (they would poison every later step), naming the first such pixel.
Status check_finite(const std::string& name, const HeightMap& map) {
  const std::span<const float> s = map.samples();
  const auto bad = std::find_if(s.begin(), s.end(), [](float v) { return !std::isfinite(v); });
  if (bad == s.end()) return {};
  const auto index = static_cast<std::size_t>(bad - s.begin());
  const auto w = static_cast<std::size_t>(map.width());
  return error_in(ErrorCode::Malformed, name,
                  "pixel (" + std::to_string(index % w) + ", " + std::to_string(index / w) + ") is not finite");
}

// A read-only mapping of a whole file (no copy; the kernel pages it in as the decoder reads).
class MappedFile {
 public:
  static Result<MappedFile> open(const std::filesystem::path& path) {
    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) return io_error(path, "cannot open", errno);
    struct stat st {};
    if (::fstat(fd, &st) != 0) {
      const int e = errno;
      ::close(fd);
      return io_error(path, "cannot stat", e);
    }
    if (!S_ISREG(st.st_mode)) {
      ::close(fd);
      return io_error(path, "not a regular file", S_ISDIR(st.st_mode) ? EISDIR : EINVAL);
    }
    MappedFile file;
    file.size_ = static_cast<std::size_t>(st.st_size);
    if (file.size_ > 0) {
      void* data = ::mmap(nullptr, file.size_, PROT_READ, MAP_PRIVATE, fd, 0);
      if (data == MAP_FAILED) {
        const int e = errno;
        ::close(fd);
        return io_error(path, "cannot map", e);
      }
      file.data_ = data;
    }
    ::close(fd);
    return file;
  }

  MappedFile(MappedFile&& other) noexcept : data_(other.data_), size_(other.size_) {
    other.data_ = nullptr;
    other.size_ = 0;
  }
  MappedFile& operator=(MappedFile&&) = delete;
  MappedFile(const MappedFile&) = delete;
  MappedFile& operator=(const MappedFile&) = delete;
  ~MappedFile() {
    if (data_ != nullptr) ::munmap(data_, size_);
  }

  std::span<const std::byte> bytes() const { return {static_cast<const std::byte*>(data_), size_}; }

 private:
  MappedFile() = default;
  void* data_ = nullptr;
  std::size_t size_ = 0;
};

std::string lowercase_extension(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext;
}

}  // namespace

Result<LoadedHeightMap> read_height_map(std::span<const std::byte> bytes, std::string name,
                                        const HeightMapReadOptions& options) {
  if (!std::isfinite(options.pixel_pitch_mm) || options.pixel_pitch_mm < 0.0) {
    return error_in(ErrorCode::InvalidArgument, name, "pixel pitch must be finite and >= 0 mm");
  }
  const std::optional<ImageFormat> format = detect_format(bytes);
  if (!format) {
    return error_in(ErrorCode::Unsupported, name,
                    bytes.empty() ? "empty file, not an image"
                                  : "not an OpenEXR, PNG, JPEG or TIFF image nor an X3P scan (unknown magic bytes)");
  }
  const detail::DecodeInput input{bytes, name, options};
  Result<LoadedHeightMap> loaded = [&]() -> Result<LoadedHeightMap> {
    try {
      switch (*format) {
        case ImageFormat::Exr: return detail::decode_exr(input);
        case ImageFormat::Png: return detail::decode_png(input);
        case ImageFormat::Jpeg: return detail::decode_jpeg(input);
        case ImageFormat::Tiff: return detail::decode_tiff(input);
        case ImageFormat::X3p: return detail::decode_x3p(input);
      }
    } catch (const std::bad_alloc&) {
      return error_in(ErrorCode::TooLarge, name, "out of memory while decoding");
    } catch (const std::exception& e) {
      return error_in(ErrorCode::Internal, name, std::string("unexpected error while decoding: ") + e.what());
    }
    return error_in(ErrorCode::Internal, name, "unknown image format");
  }();
  if (!loaded.ok()) return loaded;
  LoadedHeightMap& result = loaded.value();
  GRAIN_TRY(check_finite(name, result.map));
  if (options.pixel_pitch_mm > 0.0) {
    result.map.set_pixel_pitch_mm(options.pixel_pitch_mm);
    result.info.pitch_from_file = false;
  }
  if (options.normalize) normalize_to_unit_range(result.map);
  return loaded;
}

Result<LoadedHeightMap> read_height_map(const std::filesystem::path& path, const HeightMapReadOptions& options) {
  Result<MappedFile> file = MappedFile::open(path);
  if (!file.ok()) return file.error();
  return read_height_map(file.value().bytes(), path.string(), options);
}

Status write_height_map_exr(const std::filesystem::path& path, const HeightMap& map, ExrCompression compression) {
  if (map.is_empty()) return error_in(ErrorCode::InvalidArgument, path.string(), "cannot write an empty height map");
  Result<std::vector<std::byte>> encoded = detail::encode_exr(map, compression);
  if (!encoded.ok()) return error_in(encoded.error().code, path.string(), encoded.error().message);
  return detail::write_bytes_atomically(path, encoded.value());
}

Status write_height_map_png16(const std::filesystem::path& path, const HeightMap& map, float lo, float hi) {
  if (map.is_empty()) return error_in(ErrorCode::InvalidArgument, path.string(), "cannot write an empty height map");
  if (!std::isfinite(lo) || !std::isfinite(hi) || !(lo < hi)) {
    return error_in(ErrorCode::InvalidArgument, path.string(), "PNG height range needs finite lo < hi");
  }
  Result<std::vector<std::byte>> encoded = detail::encode_png16(map, lo, hi);
  if (!encoded.ok()) return error_in(encoded.error().code, path.string(), encoded.error().message);
  return detail::write_bytes_atomically(path, encoded.value());
}

Status write_height_map_x3p(const std::filesystem::path& path, const HeightMap& map, double height_scale_mm) {
  if (map.is_empty()) return error_in(ErrorCode::InvalidArgument, path.string(), "cannot write an empty height map");
  if (!(map.pixel_pitch_mm() > 0)) {
    return error_in(ErrorCode::InvalidArgument, path.string(), "an X3P scan needs the map's pixel pitch");
  }
  if (!(height_scale_mm > 0) || !std::isfinite(height_scale_mm)) {
    return error_in(ErrorCode::InvalidArgument, path.string(), "the height scale must be finite and > 0 mm");
  }
  Result<std::vector<std::byte>> encoded = detail::encode_x3p(map, height_scale_mm);
  if (!encoded.ok()) return error_in(encoded.error().code, path.string(), encoded.error().message);
  return detail::write_bytes_atomically(path, encoded.value());
}

Status write_height_map(const std::filesystem::path& path, const HeightMap& map) {
  const std::string ext = lowercase_extension(path);
  if (ext == ".exr") return write_height_map_exr(path, map);
  if (ext == ".png") {
    float lo = map.min();
    float hi = map.max();
    if (!(lo < hi)) hi = lo + 1.0f;
    return write_height_map_png16(path, map, lo, hi);
  }
  return error_in(ErrorCode::InvalidArgument, path.string(),
                  "unknown height-map extension '" + ext + "' (use .exr or .png)");
}

}  // namespace grain::io
