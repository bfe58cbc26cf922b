// What the subcommands share: error codes mapped to exit codes, the parsing of --memory sizes, --threads, --quiet.
#include <cctype>
#include <cstdio>
#include <string>

#include "command.hpp"
#include "option_names.hpp"

namespace grain::tools {

int exit_code_for(const Error& error) {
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

void add_quiet_option(CLI::App* cmd, bool& quiet) {
  cmd->add_flag("-q,--quiet", quiet, "Print no progress on stderr (errors still; the summary on stdout stays)");
}

std::unique_ptr<tbb::global_control> limit_threads(int threads) {
  if (threads <= 0) return nullptr;
  return std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism,
                                               static_cast<std::size_t>(threads));
}

}  // namespace grain::tools
