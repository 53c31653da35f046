// libFuzzer target: the mesh readers (our OBJ reader, Assimp's PLY and STL) through ParseMesh,
// the path LoadMesh takes. The first byte picks the format; the rest is the file.
#include <cstddef>
#include <cstdint>
#include <string>

#include "data/mesh.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  static const char* const kNames[] = {"fuzz.obj", "fuzz.ply", "fuzz.stl"};
  const std::string bytes(reinterpret_cast<const char*>(data) + 1, size - 1);
  ivory::TriangleMesh mesh;
  std::string error;
  if (ivory::ParseMesh(kNames[data[0] % 3], bytes, &mesh, &error)) {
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
