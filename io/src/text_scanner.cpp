// TextScanner: tokenizing a ByteSource window, refilled before a token could reach the window's end.
#include "text_scanner.hpp"

#include <cstring>

namespace grain::io {

TextScanner::TextScanner(ByteSource& source, bool line_continuations)
    : source_(source), line_continuations_(line_continuations) {
  window_offset_ = source_.position();
  refill();
}

void TextScanner::fail(Status status) {
  if (status_.ok()) status_ = std::move(status);
  p_ = end_;
  window_reaches_end_ = true;
}

// Consumes what was scanned and asks the source for a full window (a no-op for memory, which is all one window).
void TextScanner::refill() {
  if (!status_.ok()) return;
  if (begin_ != nullptr) source_.advance(static_cast<std::size_t>(p_ - begin_));
  window_offset_ = source_.position();
  auto window = source_.window(source_.max_window());
  if (!window.ok()) {
    begin_ = end_ = p_ = nullptr;
    fail(window.error());
    return;
  }
  begin_ = p_ = reinterpret_cast<const char*>(window.value().data());
  end_ = begin_ + window.value().size();
  window_reaches_end_ = window.value().size() == source_.remaining();
}

void TextScanner::release() {
  if (begin_ != nullptr && status_.ok()) source_.advance(static_cast<std::size_t>(p_ - begin_));
  begin_ = end_ = p_ = nullptr;
}

namespace {

// Byte classes for the scanning loops: ordinary token bytes, spaces, newline, and the backslash that may start a
// line continuation.
enum ByteClass : unsigned char { kToken = 0, kSpace = 1, kNewline = 2, kBackslash = 3 };

struct ByteClasses {
  unsigned char of[256] = {};
  constexpr ByteClasses() {
    for (const unsigned char c : {' ', '\t', '\r', '\v', '\f'}) of[c] = kSpace;
    of[static_cast<unsigned char>('\n')] = kNewline;
    of[static_cast<unsigned char>('\\')] = kBackslash;
  }
};
constexpr ByteClasses kClasses;

unsigned char class_of(const char* p) { return kClasses.of[static_cast<unsigned char>(*p)]; }

}  // namespace

std::size_t TextScanner::continuation_length(const char* p) const {
  if (!line_continuations_ || *p != '\\') return 0;
  if (end_ - p >= 2 && p[1] == '\n') return 2;
  if (end_ - p >= 3 && p[1] == '\r' && p[2] == '\n') return 3;
  return 0;
}

bool TextScanner::is_space(const char* p) const { return class_of(p) == kSpace; }

void TextScanner::skip_spaces(bool cross_newlines) {
  for (;;) {
    if (!window_reaches_end_ && static_cast<std::size_t>(end_ - p_) < kMaxToken) refill();
    while (p_ < end_) {
      const unsigned char c = class_of(p_);
      if (c == kSpace) {
        ++p_;
      } else if (c == kNewline && cross_newlines) {
        ++p_;
        ++line_;
      } else if (c == kBackslash && continuation_length(p_) > 0) {
        p_ += continuation_length(p_);
        ++line_;
      } else {
        break;
      }
    }
    if (p_ == end_ && !window_reaches_end_ && status_.ok()) continue;  // a long run of spaces: read on
    // The token (or line remainder) that starts here must lie within the window.
    if (!window_reaches_end_ && static_cast<std::size_t>(end_ - p_) < kMaxToken) refill();
    return;
  }
}

std::string_view TextScanner::take_token() {
  const char* start = p_;
  for (;;) {
    while (p_ < end_ && class_of(p_) == kToken) ++p_;
    if (p_ < end_ && class_of(p_) == kBackslash && continuation_length(p_) == 0) {
      ++p_;  // an ordinary backslash inside a token
      continue;
    }
    break;
  }
  if (p_ == end_ && !window_reaches_end_) {
    fail(malformed_at_line(source_.name(), line_, "a token longer than " + std::to_string(kMaxToken) + " bytes"));
    return {};
  }
  return {start, static_cast<std::size_t>(p_ - start)};
}

std::string_view TextScanner::next_token() {
  skip_spaces(true);
  return p_ < end_ ? take_token() : std::string_view{};
}

std::string_view TextScanner::next_token_on_line() {
  skip_spaces(false);
  if (p_ == end_ || *p_ == '\n') return {};
  return take_token();
}

bool TextScanner::at_end() {
  skip_spaces(true);
  return p_ == end_;
}

std::string_view TextScanner::rest_of_line() {
  skip_spaces(false);
  const char* start = p_;
  const void* newline = std::memchr(p_, '\n', static_cast<std::size_t>(end_ - p_));
  const char* stop = newline != nullptr ? static_cast<const char*>(newline) : end_;
  if (newline == nullptr && !window_reaches_end_) {
    fail(malformed_at_line(source_.name(), line_, "a line longer than " + std::to_string(kMaxToken) + " bytes"));
    return {};
  }
  p_ = newline != nullptr ? stop + 1 : stop;
  if (newline != nullptr) ++line_;
  while (stop > start && (is_space(stop - 1))) --stop;
  return {start, static_cast<std::size_t>(stop - start)};
}

void TextScanner::skip_line() {
  for (;;) {
    const void* newline = std::memchr(p_, '\n', static_cast<std::size_t>(end_ - p_));
    if (newline != nullptr) {
      p_ = static_cast<const char*>(newline) + 1;
      ++line_;
      return;
    }
    p_ = end_;
    if (window_reaches_end_) return;
    refill();
  }
}

std::string shown_token(std::string_view token) {
  static constexpr char kHex[] = "0123456789abcdef";
  std::string out = "'";
  const std::size_t shown = token.size() > 40 ? 40 : token.size();
  for (std::size_t i = 0; i < shown; ++i) {
    const auto c = static_cast<unsigned char>(token[i]);
    if (c >= 0x20 && c < 0x7f && c != '\\') {
      out += static_cast<char>(c);
    } else {
      out += "\\x";
      out += kHex[c >> 4];
      out += kHex[c & 15];
    }
  }
  if (shown < token.size()) out += "...";
  out += "'";
  return out;
}

}  // namespace grain::io
