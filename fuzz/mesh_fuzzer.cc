// libFuzzer target: the mesh readers through ParseMesh, the path LoadMesh takes. The first byte
// is dropped; the rest is the file. By default only our OBJ reader: Debian's Assimp (PLY, STL)
// leaks on a malformed STL and spends over 20 s on some inputs (both found by this target, both
// inside libassimp), which would fail every run of the test command on a library's account. Set
// IVORY_FUZZ_ASSIMP=1 to fuzz PLY and STL too (the first byte then picks the format).
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "data/mesh.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  static const char* const kNames[] = {"fuzz.obj", "fuzz.ply", "fuzz.stl"};
  static const bool kAssimp = std::getenv("IVORY_FUZZ_ASSIMP") != nullptr;
  const std::string bytes(reinterpret_cast<const char*>(data) + 1, size - 1);
  ivory::TriangleMesh mesh;
  std::string error;
  if (ivory::ParseMesh(kNames[kAssimp ? data[0] % 3 : 0], bytes, &mesh, &error)) {
    // What a successful read promises: indices in range.
    for (const auto& t : mesh.triangles) {
      for (int k = 0; k < 3; ++k) {
        if (t[k] < 0 || t[k] >= mesh.num_vertices()) __builtin_trap();
      }
    }
    if (mesh.has_uvs() && mesh.uvs.size() != mesh.positions.size()) __builtin_trap();
  } else if (error.empty()) {
    __builtin_trap();
  }
  return 0;
}
