// A zip archive in memory from (name, bytes) entries, with libzip: the tests' and the X3P fuzz target's way to make
// X3P files with any main.xml.
#pragma once

#include <zip.h>

#include <string>
#include <utility>
#include <vector>

namespace grain::test {

/// The archive's bytes (deflated entries), or empty when libzip fails.
inline std::string zip_archive(const std::vector<std::pair<std::string, std::string>>& entries) {
  zip_error_t err;
  zip_error_init(&err);
  zip_source_t* buffer = zip_source_buffer_create(nullptr, 0, 0, &err);
  zip_error_fini(&err);
  if (buffer == nullptr) return {};
  zip_source_keep(buffer);
  zip_t* archive = zip_open_from_source(buffer, ZIP_TRUNCATE, nullptr);
  bool ok = archive != nullptr;
  for (const auto& [name, bytes] : entries) {
    if (!ok) break;
    zip_source_t* s = zip_source_buffer(archive, bytes.data(), bytes.size(), 0);
    ok = s != nullptr && zip_file_add(archive, name.c_str(), s, ZIP_FL_ENC_UTF_8) >= 0;
    if (!ok && s != nullptr) zip_source_free(s);
  }
  if (archive != nullptr) {
    if (ok) {
      ok = zip_close(archive) == 0;
    } else {
      zip_discard(archive);
    }
  }
  std::string out;
  if (ok && zip_source_open(buffer) == 0) {
    char chunk[65536];
    for (zip_int64_t n; (n = zip_source_read(buffer, chunk, sizeof chunk)) > 0;) out.append(chunk, static_cast<std::size_t>(n));
    zip_source_close(buffer);
  }
  zip_source_free(buffer);
  return out;
}

/// The bytes of entry `name` of the archive `bytes`, or empty when it cannot be read.
inline std::string zip_entry(const std::string& bytes, const std::string& name) {
  zip_source_t* source = zip_source_buffer_create(bytes.data(), bytes.size(), 0, nullptr);
  if (source == nullptr) return {};
  zip_t* archive = zip_open_from_source(source, ZIP_RDONLY, nullptr);
  if (archive == nullptr) {
    zip_source_free(source);
    return {};
  }
  std::string out;
  zip_stat_t st;
  zip_file_t* file = zip_stat(archive, name.c_str(), 0, &st) == 0 ? zip_fopen(archive, name.c_str(), 0) : nullptr;
  if (file != nullptr) {
    out.resize(st.size);
    if (zip_fread(file, out.data(), out.size()) != static_cast<zip_int64_t>(out.size())) out.clear();
    zip_fclose(file);
  }
  zip_discard(archive);
  return out;
}

/// An X3P archive around `main_xml` whose bindata/data.bin holds 8 x 8 float64 points (the X3P fuzz target's
/// input, and its seeds' shape).
inline std::string x3p_around(const std::string& main_xml) {
  std::string points(64 * 8, '\0');
  for (int k = 0; k < 64; ++k) {
    const double v = 1e-6 * (k % 7);
    __builtin_memcpy(points.data() + 8 * k, &v, 8);
  }
  return zip_archive({{"main.xml", main_xml}, {"bindata/data.bin", points}});
}

}  // namespace grain::test
