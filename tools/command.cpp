// What the subcommands share: error codes mapped to exit codes, the stop signals, the parsing of --memory sizes and
// of rectangle sizes, --threads, --quiet.
#include <atomic>
#include <charconv>
#include <cmath>
#include <optional>
#include <cctype>
#include <csignal>
#include <cstdio>
#include <string>

#include "command.hpp"
#include "option_names.hpp"

namespace grain::tools {

namespace {

// The signal that asked to stop, 0 before any; lock-free, so the handler may set it.
std::atomic<int> g_stop_signal{0};
static_assert(std::atomic<int>::is_always_lock_free);

extern "C" void on_stop_signal(int number) {
  int none = 0;
  if (g_stop_signal.compare_exchange_strong(none, number)) return;
  // The second signal: at once, as if no handler were there.
  std::signal(number, SIG_DFL);
  std::raise(number);
}

}  // namespace

void install_stop_handlers() {
  struct sigaction action {};
  action.sa_handler = on_stop_signal;
  sigemptyset(&action.sa_mask);
  action.sa_flags = SA_RESTART;  // reads and writes in flight finish; the stage stops at its next unit
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
}

bool stop_requested() { return g_stop_signal.load(std::memory_order_relaxed) != 0; }

int exit_code_for(const Error& error) {
  if (error.code == ErrorCode::Cancelled && g_stop_signal.load() != 0) return exit_code_for_signal(g_stop_signal.load());
  switch (error.code) {
    case ErrorCode::InvalidArgument: return kExitUsage;
    case ErrorCode::Malformed:
    case ErrorCode::Unsupported: return kExitBadInput;
    case ErrorCode::Io: return kExitIo;
    case ErrorCode::TooLarge: return kExitTooLarge;
    case ErrorCode::Cancelled:
    case ErrorCode::Internal: return kExitFailure;
  }
  return kExitFailure;
}

int report_error(const Error& error) {
  std::fprintf(stderr, "grain: %s\n", command_line_message(error).c_str());
  if (error.code == ErrorCode::Cancelled && stop_requested()) {
    std::fprintf(stderr, "grain: stopped by %s; what was finished is recorded, and the same command resumes\n",
                 g_stop_signal.load() == SIGINT ? "SIGINT" : "SIGTERM");
  }
  return exit_code_for(error);
}

// "1G", "512M", "64k", "1073741824": binary units (K = 1024).
Result<std::uint64_t> parse_byte_size(const std::string& text) {
  const Error bad = error_in(ErrorCode::InvalidArgument, "--memory", "must be a size like 512M or 2G, not '" + text + "'");
  std::size_t digits = 0;
  while (digits < text.size() && std::isdigit(static_cast<unsigned char>(text[digits]))) ++digits;
  if (digits == 0 || digits > 15) return bad;
  std::uint64_t value = std::stoull(text.substr(0, digits));
  std::string suffix = text.substr(digits);
  if (!suffix.empty() && (suffix.back() == 'B' || suffix.back() == 'b')) suffix.pop_back();
  if (suffix.size() > 1) return bad;
  int shift = 0;
  if (!suffix.empty()) {
    switch (std::toupper(static_cast<unsigned char>(suffix[0]))) {
      case 'K': shift = 10; break;
      case 'M': shift = 20; break;
      case 'G': shift = 30; break;
      case 'T': shift = 40; break;
      default: return bad;
    }
  }
  if (value > (std::uint64_t{1} << (63 - shift))) return bad;
  return value << shift;
}

Result<std::pair<double, double>> parse_size_mm(const std::string& text, const std::string& option) {
  const Error bad = error_in(ErrorCode::InvalidArgument, option, "must be WIDTHxHEIGHT or N in mm, not '" + text + "'");
  const auto number = [](const std::string& s) -> std::optional<double> {
    double v = 0;
    const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
    if (ec != std::errc() || end != s.data() + s.size() || !std::isfinite(v) || !(v > 0)) return std::nullopt;
    return v;
  };
  const std::size_t x = text.find_first_of("xX");
  const auto w = number(text.substr(0, x));
  const auto h = x == std::string::npos ? w : number(text.substr(x + 1));
  if (!w || !h) return bad;
  return std::pair{*w, *h};
}

void add_quiet_option(CLI::App* cmd, bool& quiet) {
  cmd->add_flag("-q,--quiet", quiet, "Print no progress on stderr (errors still; the summary on stdout stays)");
}

std::unique_ptr<tbb::global_control> limit_threads(int threads) {
  if (threads <= 0) return nullptr;
  return std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism,
                                               static_cast<std::size_t>(threads));
}

}  // namespace grain::tools
