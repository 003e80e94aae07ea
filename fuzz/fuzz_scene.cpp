// libFuzzer target: the scene parser. Any text must parse or raise a SceneError; any other
// exception, a crash or a hang is a defect. Built by scripts/fuzz.sh (clang).
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "common/scene.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    gleb::ParseScene(text, "fuzz.toml");
  } catch (const gleb::SceneError&) {
  } catch (...) {
    std::abort();
  }
  return 0;
}
