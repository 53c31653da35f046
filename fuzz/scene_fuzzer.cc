// libFuzzer target: the scene parser (ParseScene) on arbitrary text, meshes and photos not loaded
// (their readers have their own target). Any crash, sanitizer report or uncaught exception is a
// bug: bad input must come back as false with a message.
#include <cstddef>
#include <cstdint>
#include <string>

#include "data/scene.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  ivory::SceneLoadOptions options;
  options.load_meshes = false;
  options.load_photos = false;
  ivory::Scene scene;
  std::string error;
  if (!ivory::ParseScene(text, "fuzz.json", "/nonexistent", options, &scene, &error) &&
      error.empty()) {
    __builtin_trap();  // a refusal must say why
  }
  return 0;
}
