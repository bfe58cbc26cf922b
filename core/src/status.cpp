// Error construction helpers and the assertion handler.
#include "grain/core/status.hpp"

#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace grain {

std::string_view error_code_name(ErrorCode code) {
  switch (code) {
    case ErrorCode::InvalidArgument: return "invalid_argument";
    case ErrorCode::Malformed: return "malformed";
    case ErrorCode::Unsupported: return "unsupported";
    case ErrorCode::Io: return "io";
    case ErrorCode::TooLarge: return "too_large";
    case ErrorCode::Cancelled: return "cancelled";
    case ErrorCode::Internal: return "internal";
  }
  return "unknown";
}

Error malformed_at_byte(std::string_view source, std::uint64_t offset, std::string_view reason) {
  return {ErrorCode::Malformed,
          std::string(source) + ": byte " + std::to_string(offset) + ": " + std::string(reason)};
}

Error malformed_at_line(std::string_view source, std::uint64_t line, std::string_view reason) {
  return {ErrorCode::Malformed,
          std::string(source) + ": line " + std::to_string(line) + ": " + std::string(reason)};
}

Error error_in(ErrorCode code, std::string_view source, std::string_view reason) {
  return {code, std::string(source) + ": " + std::string(reason)};
}

Error io_error(const std::filesystem::path& path, std::string_view what, int errno_value) {
  return {ErrorCode::Io, path.string() + ": " + std::string(what) + " (" + std::strerror(errno_value) + ")"};
}

Error stage_missing_in(ErrorCode code, std::string_view source, std::string_view reason, std::string_view stage) {
  Error error = error_in(code, source, reason);
  error.missing_stage = stage;
  return error;
}

bool asserts_enabled() {
#if defined(GRAIN_ENABLE_ASSERTS)
  return true;
#else
  return false;
#endif
}

namespace detail {
void assertion_failed(const char* expression, const char* file, int line) {
  std::fprintf(stderr, "grain: internal error: assertion '%s' failed at %s:%d\n", expression, file, line);
  std::abort();
}
}  // namespace detail

}  // namespace grain
