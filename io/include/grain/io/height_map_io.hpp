// Height maps from and to image files: OpenEXR, PNG, JPEG and TIFF readers and the X3P reader of metrology scans;
// OpenEXR, 16-bit PNG and X3P writers.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>

#include "grain/core/height_map.hpp"
#include "grain/core/status.hpp"

namespace grain::io {

/// The image container a height map came from (chosen by the file's magic bytes, never by its extension).
enum class ImageFormat { Exr, Png, Jpeg, Tiff, X3p };
/// "exr", "png", "jpeg", "tiff", "x3p".
std::string_view image_format_name(ImageFormat format);

/// How the source stored one sample.
enum class SampleType { UnsignedInt, SignedInt, Half, Float };
/// "uint", "int", "half", "float".
std::string_view sample_type_name(SampleType type);

/// How read_height_map turns an image into heights.
struct HeightMapReadOptions {
  /// Size of a pixel in mm given by the caller; 0 = unknown: then a pitch grain stored in the file (EXR attribute
  /// or PNG text chunk "grainPixelPitchMm") is used, else the map's pitch stays 0.
  double pixel_pitch_mm = 0.0;
  /// EXR channel to read; empty = "Y", else "R", else "Z", else the only channel.
  /// Ignored for formats without named channels.
  std::string channel;
  /// Map the sample range [min, max] linearly to [0, 1] after decoding (a constant image becomes all 0).
  bool normalize = false;
  /// Largest width * height accepted; checked from the header BEFORE any pixel buffer is allocated.
  std::uint64_t max_pixels = std::uint64_t{1} << 28;  // 16384^2, a 1 GiB float map
};

/// What read_height_map found in the file.
struct HeightMapInfo {
  ImageFormat format = ImageFormat::Exr;
  /// The EXR channel name read; for the other formats "gray" or "luminance" (a colour image, see below).
  std::string channel;
  /// Bits per source sample (1, 2, 4, 8, 16 or 32) and their type.
  int bits_per_sample = 0;
  SampleType sample_type = SampleType::UnsignedInt;
  /// True when the map's pitch came from the file rather than from the options.
  bool pitch_from_file = false;
  /// A metrology scan's true depth: its height range in mm, which the normalised map spans as [0, 1] (X3P; 0 for
  /// the images).
  double depth_mm = 0;
  /// The scan's invalid points, filled from their valid neighbours (X3P).
  std::uint64_t filled_points = 0;
};

/// A decoded map and what it was decoded from.
struct LoadedHeightMap {
  HeightMap map;
  HeightMapInfo info;
};

/// Reads a height map from an image file.
///
/// Values: EXR and floating-point TIFF samples are returned as stored (HALF and UINT converted to float; UINT is
/// exact up to 2^24). Integer samples of PNG, JPEG and TIFF are divided by 2^bits - 1 (8-bit by 255, 16-bit by
/// 65535; PNG gray of 1, 2 or 4 bits is first scaled to 8 bits), giving [0, 1]. Colour images become luminance with
/// the Rec.709 weights 0.2126 R + 0.7152 G + 0.0722 B applied to the stored (gamma-encoded) values; alpha is ignored.
/// Row 0 of the map is the top row of the image (see HeightMap).
///
/// Formats: OpenEXR (scanline or tiled, first part of a multi-part file, HALF/FLOAT/UINT channels, full-resolution
/// channels only), PNG (every colour type and bit depth; the 16-bit precision is kept), baseline and progressive JPEG
/// (gray or YCbCr/RGB), TIFF (8/16-bit unsigned or 32-bit float; gray, gray+alpha, RGB(A) interleaved; strips or
/// tiles; any compression libtiff decodes), X3P (ISO 25178-72: a zip, found by its magic bytes, holding main.xml
/// and the points as bindata/ or an XML list; an areal surface (SUR) on a regular grid (incremental X and Y axes of
/// the same spacing, which is the map's pitch), one layer, points int16, int32, float32 or float64 little-endian,
/// each z = offset + increment × stored value in metres; the MD5 digests of main.xml and of the points are checked
/// when present; invalid points (NaN, or a 0 bit of ValidPointsLink) take the mean of their valid neighbours,
/// nearest first, and are counted in info.filled_points; the heights are normalised to [0, 1] over their range,
/// which info.depth_mm gives in mm; row y of the map is the scan's Y index y).
///
/// Errors (messages name the file; "at byte N" where the offset is known):
/// Unsupported for an unknown magic number, a format variant not listed above, or an ambiguous/missing EXR channel
/// (the message lists the channels present); Malformed for corrupt or truncated data (CRC and checksum failures
/// included, and non-finite samples); TooLarge when width * height exceeds options.max_pixels; Io when the file
/// cannot be opened or read (a folder included); InvalidArgument for a negative or non-finite pitch option.
/// Thread-safe: calls on different files may run concurrently. Never throws.
Result<LoadedHeightMap> read_height_map(const std::filesystem::path& path, const HeightMapReadOptions& options = {});

/// Reads a height map from bytes in memory (as read_height_map above); `name` stands for the file in messages.
/// Safe on arbitrary bytes: hostile input yields an Error, never a crash or an allocation beyond the limits.
Result<LoadedHeightMap> read_height_map(std::span<const std::byte> bytes, std::string name,
                                        const HeightMapReadOptions& options = {});

/// Compression of written EXR files (all lossless). None for files read back at once (a work folder's texture).
enum class ExrCompression { Zip, Piz, None };

/// Writes `map` as an OpenEXR scanline file with one FLOAT channel "Y", bit exact, and the pixel pitch in the
/// double attribute "grainPixelPitchMm" (when the pitch is known). Through AtomicFile: on error nothing new stands at
/// `path`. Errors: InvalidArgument for an empty map; Io naming the path.
Status write_height_map_exr(const std::filesystem::path& path, const HeightMap& map,
                            ExrCompression compression = ExrCompression::Zip);

/// Writes `map` as a 16-bit gray PNG: a sample s becomes round(65535 * (s - lo) / (hi - lo)) clamped to 0..65535
/// (NaN -> 0). Stores the pitch (when known) in a tEXt chunk "grainPixelPitchMm" (exact) and in pHYs (rounded to
/// whole pixels per metre), and lo/hi in tEXt chunks "grainHeightLo"/"grainHeightHi".
/// Errors: InvalidArgument for an empty map or !(lo < hi) or non-finite bounds; Io naming the path.
Status write_height_map_png16(const std::filesystem::path& path, const HeightMap& map, float lo, float hi);

/// Writes `map` as an X3P scan: its samples × height_scale_mm as heights (mm, float64 points), its pitch (which must
/// be known) as the X and Y spacing, with the MD5 digests of main.xml and the points. Through AtomicFile.
/// Errors: InvalidArgument for an empty map, an unknown pitch or a scale that is not finite and > 0; Io naming the path.
Status write_height_map_x3p(const std::filesystem::path& path, const HeightMap& map, double height_scale_mm);

/// Writes by extension (case-insensitive): ".exr" -> write_height_map_exr (ZIP); ".png" ->
/// write_height_map_png16 with lo/hi the map's min/max (a constant map uses [min, min + 1]).
/// Errors: InvalidArgument for another extension, naming the path; then as the writers.
Status write_height_map(const std::filesystem::path& path, const HeightMap& map);

}  // namespace grain::io
