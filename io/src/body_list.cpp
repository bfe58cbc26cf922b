// Body lists (mesh_reader.hpp): a part given as separate files, one named body each, read in turn as one mesh whose
// face groups are the bodies' names.
#include <algorithm>
#include <fstream>
#include <set>

#include "grain/io/mesh_reader.hpp"
#include "mesh_reader_impl.hpp"

namespace grain::io {

namespace {

using detail::trimmed;

// Reads each body in turn with the list's options; every triangle of body k is in group k.
class BodyListReader final : public detail::StickyMeshReader {
 public:
  BodyListReader(std::string name, std::vector<MeshBody> bodies, const MeshReadOptions& options)
      : StickyMeshReader(MeshFormat::BodyList, std::move(name)), bodies_(std::move(bodies)), options_(options) {}

  std::optional<std::uint64_t> declared_triangles() const override { return std::nullopt; }
  std::uint64_t bytes_consumed() const override {
    return finished_bytes_ + (current_ ? current_->bytes_consumed() : 0);
  }

 protected:
  Result<std::size_t> read_chunk(std::span<Triangle> out) override {
    while (next_ <= bodies_.size()) {
      if (!current_) {
        if (next_ == bodies_.size()) return std::size_t{0};
        auto opened = open_mesh_reader(bodies_[next_].path, options_);
        GRAIN_TRY(opened);
        if (opened.value()->format() == MeshFormat::BodyList) {
          return error_in(ErrorCode::Malformed, source_name(),
                          "body '" + bodies_[next_].name + "' is itself a body list");
        }
        current_ = std::move(opened).value();
        group_ = group_id(bodies_[next_].name);
        ++next_;
      }
      auto n = current_->read(out);
      GRAIN_TRY(n);
      if (n.value() > 0) {
        last_groups_.assign(n.value(), group_);
        return n;
      }
      const MeshReadStats& s = current_->stats();
      stats_.nonfinite_dropped += s.nonfinite_dropped;
      stats_.polygons_triangulated += s.polygons_triangulated;
      stats_.vertices += s.vertices;
      finished_bytes_ += current_->bytes_consumed();
      current_.reset();
    }
    return std::size_t{0};
  }

 private:
  std::vector<MeshBody> bodies_;
  MeshReadOptions options_;
  std::unique_ptr<MeshReader> current_;
  std::size_t next_ = 0;
  std::uint32_t group_ = 0;
  std::uint64_t finished_bytes_ = 0;
};

}  // namespace

Result<std::vector<MeshBody>> parse_body_list(std::string_view text, const std::string& list_name,
                                              const std::filesystem::path& folder) {
  std::vector<MeshBody> bodies;
  std::set<std::string, std::less<>> names;
  std::size_t line_number = 0;
  for (std::size_t at = 0; at <= text.size();) {
    const std::size_t end = std::min(text.find('\n', at), text.size());
    const std::string_view line = trimmed(text.substr(at, end - at));
    at = end + 1;
    ++line_number;
    if (line.empty() || line.front() == '#') continue;
    const auto bad = [&](const std::string& why) {
      return error_in(ErrorCode::Malformed, list_name + ": line " + std::to_string(line_number), why);
    };
    if (line.find('\0') != std::string_view::npos) return bad("holds a NUL byte");
    const std::size_t equals = line.find('=');
    if (equals == std::string_view::npos) return bad("a body is NAME=PATH");
    const std::string_view name = trimmed(line.substr(0, equals)), path = trimmed(line.substr(equals + 1));
    if (name.empty()) return bad("the body's name is empty");
    if (path.empty()) return bad("body '" + std::string(name) + "' names no file");
    if (!names.insert(std::string(name)).second) return bad("body '" + std::string(name) + "' is named twice");
    const std::filesystem::path file(std::string{path});
    bodies.push_back({std::string(name), file.is_absolute() ? file : folder / file});
  }
  if (bodies.empty()) return error_in(ErrorCode::Malformed, list_name, "a body list without bodies");
  return bodies;
}

bool is_body_list(const std::filesystem::path& path) { return path.extension() == ".bodies"; }

Result<std::vector<MeshBody>> read_body_list(const std::filesystem::path& path) {
  std::error_code ec;
  const std::uintmax_t size = std::filesystem::file_size(path, ec);
  if (ec) return io_error(path, "cannot read the body list", ec.value());
  if (size > kMaxBodyListBytes) return error_in(ErrorCode::TooLarge, path.string(), "is larger than a body list may be (1 MiB)");
  std::ifstream in(path, std::ios::binary);
  std::string text(static_cast<std::size_t>(size), '\0');
  if (!in.read(text.data(), static_cast<std::streamsize>(size))) {
    return error_in(ErrorCode::Io, path.string(), "cannot read the body list");
  }
  return parse_body_list(text, path.string(), path.parent_path());
}

Result<std::vector<std::filesystem::path>> mesh_input_files(const std::filesystem::path& path) {
  if (!is_body_list(path)) return std::vector<std::filesystem::path>{path};
  auto bodies = read_body_list(path);
  GRAIN_TRY(bodies);
  std::vector<std::filesystem::path> files{path};
  for (const MeshBody& b : bodies.value()) files.push_back(b.path);
  return files;
}

namespace detail {

Result<std::unique_ptr<MeshReader>> open_body_list_reader(const std::filesystem::path& path,
                                                          const MeshReadOptions& options) {
  auto bodies = read_body_list(path);
  GRAIN_TRY(bodies);
  return std::unique_ptr<MeshReader>(new BodyListReader(path.string(), std::move(bodies).value(), options));
}

}  // namespace detail

}  // namespace grain::io
