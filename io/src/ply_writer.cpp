// Indexed binary little-endian PLY writer: header from the declared layout, records encoded into one buffer.
#include "grain/io/ply_writer.hpp"

#include <bit>
#include <set>

namespace grain::io {

namespace {

static_assert(std::endian::native == std::endian::little, "the PLY writer assumes a little-endian machine");

constexpr std::size_t kBufferBytes = std::size_t{1} << 20;
constexpr std::uint64_t kMaxSignedIndex = 0x7FFFFFFFu;

const char* type_name(PlyValueType type) { return type == PlyValueType::Float32 ? "float" : "int"; }

bool is_valid_name(const std::string& name) {
  if (name.empty()) return false;
  for (const char c : name) {
    if (c <= ' ' || c == 127) return false;
  }
  return true;
}

Status check_properties(const std::vector<PlyPropertySpec>& specs, std::set<std::string> taken, const char* what) {
  for (const PlyPropertySpec& spec : specs) {
    if (!is_valid_name(spec.name) || !taken.insert(spec.name).second) {
      return Error{ErrorCode::InvalidArgument,
                   std::string("PLY ") + what + " property name '" + spec.name + "' is empty, taken or has spaces"};
    }
  }
  return {};
}

Status check_options(const PlyWriteOptions& options) {
  if (options.vertex_count > 0x100000000ull) {
    return Error{ErrorCode::TooLarge, "a PLY with 32-bit indices holds at most 2^32 vertices"};
  }
  GRAIN_TRY(check_properties(options.vertex_properties, {"x", "y", "z"}, "vertex"));
  GRAIN_TRY(check_properties(options.face_properties, {"vertex_indices"}, "face"));
  for (const std::string& comment : options.comments) {
    if (comment.find_first_of("\r\n") != std::string::npos) {
      return Error{ErrorCode::InvalidArgument, "a PLY comment must be a single line"};
    }
  }
  return {};
}

std::string header_text(const PlyWriteOptions& options) {
  std::string h = "ply\nformat binary_little_endian 1.0\ncomment made by grain\n";
  for (const std::string& comment : options.comments) h += "comment " + comment + "\n";
  h += "element vertex " + std::to_string(options.vertex_count) + "\n";
  h += "property float x\nproperty float y\nproperty float z\n";
  for (const PlyPropertySpec& p : options.vertex_properties) h += "property " + std::string(type_name(p.type)) + " " + p.name + "\n";
  h += "element face " + std::to_string(options.face_count) + "\n";
  h += options.vertex_count > kMaxSignedIndex ? "property list uchar uint vertex_indices\n"
                                              : "property list uchar int vertex_indices\n";
  for (const PlyPropertySpec& p : options.face_properties) h += "property " + std::string(type_name(p.type)) + " " + p.name + "\n";
  h += "end_header\n";
  return h;
}

}  // namespace

PlyWriter::PlyWriter(AtomicFile file, PlyWriteOptions options) : file_(std::move(file)), options_(std::move(options)) {
  buffer_.reserve(kBufferBytes);
}

Result<PlyWriter> PlyWriter::create(const std::filesystem::path& path, PlyWriteOptions options) {
  Status valid = check_options(options);
  if (!valid.ok()) return error_in(valid.error().code, path.string(), valid.error().message);
  auto file = AtomicFile::create(path);
  if (!file.ok()) return file.error();
  GRAIN_TRY(file.value().write(header_text(options)));
  return PlyWriter(std::move(file.value()), std::move(options));
}

Status PlyWriter::fail(ErrorCode code, const std::string& reason) {
  if (status_.ok()) status_ = error_in(code, path().string(), reason);
  return status_;
}

void PlyWriter::put_bytes(const void* data, std::size_t size) {
  const auto* p = static_cast<const std::byte*>(data);
  buffer_.insert(buffer_.end(), p, p + size);
}

Status PlyWriter::flush() {
  if (buffer_.empty()) return {};
  status_ = file_.write(buffer_);
  buffer_.clear();
  return status_;
}

Status PlyWriter::put_values(std::span<const PlyValue> values, const std::vector<PlyPropertySpec>& specs,
                             const char* what) {
  if (values.size() != specs.size()) {
    return fail(ErrorCode::InvalidArgument, std::string(what) + " given " + std::to_string(values.size()) +
                                                " property values, " + std::to_string(specs.size()) + " declared");
  }
  for (std::size_t i = 0; i < specs.size(); ++i) {
    const bool is_float = std::holds_alternative<float>(values[i]);
    if (is_float != (specs[i].type == PlyValueType::Float32)) {
      return fail(ErrorCode::InvalidArgument, std::string(what) + " property '" + specs[i].name + "' is declared " +
                                                  type_name(specs[i].type) + " but given another type");
    }
    std::visit([this](auto v) { put_bytes(&v, sizeof v); }, values[i]);
  }
  return {};
}

Status PlyWriter::write_vertex(Vec3f position, std::span<const PlyValue> values) {
  if (!status_.ok()) return status_;
  if (finished_ || vertices_ == options_.vertex_count) {
    return fail(ErrorCode::InvalidArgument, "more vertices than the " + std::to_string(options_.vertex_count) + " declared");
  }
  const float xyz[3] = {position.x, position.y, position.z};
  put_bytes(xyz, sizeof xyz);
  GRAIN_TRY(put_values(values, options_.vertex_properties, "vertex"));
  ++vertices_;
  return buffer_.size() >= kBufferBytes ? flush() : Status{};
}

Status PlyWriter::write_face(std::array<std::uint32_t, 3> indices, std::span<const PlyValue> values) {
  if (!status_.ok()) return status_;
  if (vertices_ != options_.vertex_count) {
    return fail(ErrorCode::InvalidArgument, "a face before all " + std::to_string(options_.vertex_count) +
                                                " declared vertices were written");
  }
  if (finished_ || faces_ == options_.face_count) {
    return fail(ErrorCode::InvalidArgument, "more faces than the " + std::to_string(options_.face_count) + " declared");
  }
  for (const std::uint32_t index : indices) {
    if (index >= options_.vertex_count) {
      return fail(ErrorCode::InvalidArgument, "face " + std::to_string(faces_) + " refers to vertex " +
                                                  std::to_string(index) + " of " +
                                                  std::to_string(options_.vertex_count));
    }
  }
  const std::uint8_t corners = 3;
  put_bytes(&corners, 1);
  put_bytes(indices.data(), sizeof indices);  // int or uint: the same little-endian bits below 2^31
  GRAIN_TRY(put_values(values, options_.face_properties, "face"));
  ++faces_;
  return buffer_.size() >= kBufferBytes ? flush() : Status{};
}

Status PlyWriter::finish() {
  if (!status_.ok()) return status_;
  if (finished_) return fail(ErrorCode::Internal, "finish() called twice");
  finished_ = true;
  if (vertices_ != options_.vertex_count || faces_ != options_.face_count) {
    file_.abandon();
    return fail(ErrorCode::InvalidArgument, "wrote " + std::to_string(vertices_) + " of " +
                                                std::to_string(options_.vertex_count) + " declared vertices and " +
                                                std::to_string(faces_) + " of " + std::to_string(options_.face_count) +
                                                " declared faces; nothing was published");
  }
  GRAIN_TRY(flush());
  return status_ = file_.commit();
}

}  // namespace grain::io
