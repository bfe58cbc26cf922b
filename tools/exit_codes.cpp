// Mapping of library error codes to the grain command's exit codes.
#include <cstdio>

#include "command.hpp"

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
  std::fprintf(stderr, "grain: %s\n", error.message.c_str());
  return exit_code_for(error);
}

}  // namespace grain::tools
