// libFuzzer target: parse_body_list over arbitrary bytes (the list's text; its bodies are mesh files, fuzzed by their
// own targets); must never crash, and every refusal names the list.
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "grain/io/mesh_reader.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  auto bodies = grain::io::parse_body_list(text, "fuzz.bodies", "/nonexistent");
  if (!bodies.ok() && bodies.error().message.rfind("fuzz.bodies", 0) != 0) std::abort();
  return 0;
}
