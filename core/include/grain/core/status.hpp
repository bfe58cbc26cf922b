// Error codes, Status and Result<T>: how expected failures (bad input, I/O errors, budgets) travel up to the tools.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <utility>
#include <variant>

#include "grain/core/assert.hpp"

namespace grain {

/// What kind of failure an Error is; the tools map these to exit codes.
enum class ErrorCode {
  InvalidArgument,  ///< a parameter out of range or inconsistent with another
  Malformed,        ///< input bytes that do not follow their format
  Unsupported,      ///< valid input that grain does not handle (a format variant, a pixel type)
  Io,               ///< open/read/write/rename failed, disk full included
  TooLarge,         ///< a count or size beyond what a format or the memory budget allows
  Cancelled,        ///< stopped by a signal or a caller's request
  Internal,         ///< a broken invariant that was caught without aborting
};

/// Short lowercase name of a code, for messages and JSON reports.
std::string_view error_code_name(ErrorCode code);

/// A failure: its code and the whole message a user sees ("FILE: byte N: reason"). Messages name an option by its
/// options-struct field between backquotes (`memory_budget_bytes`), so a front end can put its own name in its place.
struct Error {
  ErrorCode code = ErrorCode::Internal;
  std::string message;
  /// The stage (streaming's names: "ingest", "plan", ...) that has to run first, when that is what failed; else
  /// empty. A field rather than words in the message, so a front end can add its own advice.
  std::string missing_stage{};
};

/// "PATH: byte OFFSET: REASON", the message for malformed binary input.
Error malformed_at_byte(std::string_view source, std::uint64_t offset, std::string_view reason);
/// "PATH: line LINE: REASON", the message for malformed text input.
Error malformed_at_line(std::string_view source, std::uint64_t line, std::string_view reason);
/// "PATH: REASON" with the given code.
Error error_in(ErrorCode code, std::string_view source, std::string_view reason);
/// "PATH: REASON (strerror(errno_value))", code Io.
Error io_error(const std::filesystem::path& path, std::string_view what, int errno_value);
/// "PATH: REASON" with the given code and missing_stage `stage`.
Error stage_missing_in(ErrorCode code, std::string_view source, std::string_view reason, std::string_view stage);

/// Success, or an Error. Failure is sticky: callers test ok() and pass the error on.
class [[nodiscard]] Status {
 public:
  Status() = default;
  Status(Error error) : error_(std::move(error)), ok_(false) {}  // NOLINT: implicit by design

  bool ok() const { return ok_; }
  const Error& error() const {
    GRAIN_ASSERT(!ok_);
    return error_;
  }

 private:
  Error error_;
  bool ok_ = true;
};

/// A value, or an Error.
template <class T>
class [[nodiscard]] Result {
 public:
  Result(T value) : state_(std::move(value)) {}    // NOLINT: implicit by design
  Result(Error error) : state_(std::move(error)) {}  // NOLINT: implicit by design
  Result(Status status) : state_(status.error()) {}  // NOLINT: only from a failed Status

  bool ok() const { return std::holds_alternative<T>(state_); }
  T& value() & {
    GRAIN_ASSERT(ok());
    return std::get<T>(state_);
  }
  const T& value() const& {
    GRAIN_ASSERT(ok());
    return std::get<T>(state_);
  }
  T&& value() && {
    GRAIN_ASSERT(ok());
    return std::get<T>(std::move(state_));
  }
  const Error& error() const {
    GRAIN_ASSERT(!ok());
    return std::get<Error>(state_);
  }
  Status status() const { return ok() ? Status() : Status(error()); }

 private:
  std::variant<T, Error> state_;
};

}  // namespace grain

/// Returns from the enclosing function if `expr` (a Status or Result) failed.
#define GRAIN_TRY(expr)                                   \
  do {                                                    \
    auto&& grain_try_value_ = (expr);                     \
    if (!grain_try_value_.ok()) return grain_try_value_.error(); \
  } while (false)
