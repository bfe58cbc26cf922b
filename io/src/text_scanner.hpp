// TextScanner: whitespace-separated tokens and line numbers over a ByteSource, for the text mesh formats.
// Private to grain::io.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "byte_source.hpp"
#include "grain/core/status.hpp"

namespace grain::io {

/// Splits text into tokens separated by spaces, tabs, CR, VT, FF and newlines, counting lines (1-based).
/// Returned views stay valid until the next call. A token or a line remainder longer than kMaxToken is an error.
/// I/O errors are sticky: the scanner then yields nothing and failed() is true (error() says why).
/// With line_continuations, a backslash right before a newline joins the two lines (OBJ).
class TextScanner {
 public:
  static constexpr std::size_t kMaxToken = std::size_t{64} << 10;

  TextScanner(ByteSource& source, bool line_continuations);

  /// Next token, crossing newlines; empty at the end of the input (or after a failure).
  std::string_view next_token();
  /// Next token on the current line; empty when the line (or the input) ends there. Does not consume the newline.
  std::string_view next_token_on_line();
  /// Consumes the rest of the current line including its newline; returns it without leading/trailing spaces.
  std::string_view rest_of_line();
  /// Consumes the rest of the current line including its newline, whatever it holds.
  void skip_line();
  /// True at the end of the input (after skipping whitespace and newlines).
  bool at_end();

  /// Line of the last token returned (or where the scanner stands).
  std::uint64_t line() const { return line_; }
  /// Offset in the source of the next unread byte.
  std::uint64_t position() const { return window_offset_ + static_cast<std::uint64_t>(p_ - begin_); }
  /// Hands the source back positioned at position() (for a binary body after a text header).
  void release();

  const std::string& source_name() const { return source_.name(); }

  bool failed() const { return !status_.ok(); }
  const Status& status() const { return status_; }

 private:
  bool is_space(const char* p) const;
  std::size_t continuation_length(const char* p) const;
  void skip_spaces(bool cross_newlines);
  void refill();
  std::string_view take_token();
  void fail(Status status);

  ByteSource& source_;
  bool line_continuations_;
  const char* begin_ = nullptr;  // window of the source: [begin_, end_)
  const char* end_ = nullptr;
  const char* p_ = nullptr;
  std::uint64_t window_offset_ = 0;
  bool window_reaches_end_ = false;
  std::uint64_t line_ = 1;
  Status status_;
};

/// A token as it may appear in a message: at most 40 bytes, non-printable bytes as \xNN, in quotes.
std::string shown_token(std::string_view token);

/// ASCII case-insensitive comparison with a lowercase keyword.
inline bool keyword_is(std::string_view token, std::string_view lowercase_keyword) {
  if (token.size() != lowercase_keyword.size()) return false;
  for (std::size_t i = 0; i < token.size(); ++i) {
    char c = token[i];
    if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
    if (c != lowercase_keyword[i]) return false;
  }
  return true;
}

}  // namespace grain::io
