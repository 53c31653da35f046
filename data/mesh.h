// Triangle meshes: loading (OBJ by our own double-precision parser that keeps vertex order;
// PLY/STL through Assimp; identical vertices joined), writing
// (OBJ with UVs), and the topology checks the scene format requires.
#ifndef IVORY_DATA_MESH_H_
#define IVORY_DATA_MESH_H_

#include <string>
#include <vector>

#include <Eigen/Core>

namespace ivory {

struct TriangleMesh {
  std::vector<Eigen::Vector3d> positions;
  std::vector<Eigen::Vector3i> triangles;  // counter-clockwise seen from outside
  std::vector<Eigen::Vector2d> uvs;        // per vertex; empty when the mesh has none

  int num_vertices() const { return static_cast<int>(positions.size()); }
  int num_triangles() const { return static_cast<int>(triangles.size()); }
  bool has_uvs() const { return !uvs.empty(); }
};

// Reads an OBJ, PLY or STL file. Vertices at identical positions (and UVs) are joined, so an
// STL triangle soup becomes an indexed mesh. Returns false and sets *error (naming the file).
bool LoadMesh(const std::string& path, TriangleMesh* mesh, std::string* error);
// The same from the file's bytes; `path` names the source and its extension the format.
bool ParseMesh(const std::string& path, const std::string& bytes, TriangleMesh* mesh,
               std::string* error);

// Writes a Wavefront OBJ (with `vt` when the mesh has UVs). Atomic: temporary file + rename.
bool WriteObj(const std::string& path, const TriangleMesh& mesh, std::string* error);

// True when every edge is shared by exactly two triangles that traverse it in opposite
// directions. Otherwise false and *why says which edge is wrong and how.
bool IsClosedAndConsistentlyOriented(const TriangleMesh& mesh, std::string* why);

// Signed volume (positive for outward-facing orientation of a closed mesh).
double SignedVolume(const TriangleMesh& mesh);

// Axis-aligned bounds.
void Bounds(const TriangleMesh& mesh, Eigen::Vector3d* lo, Eigen::Vector3d* hi);

// Inside test for a closed mesh by the generalised winding number (robust to grazing rays).
bool IsInside(const TriangleMesh& mesh, const Eigen::Vector3d& p);

// True when every vertex of `inner` lies inside `outer` and no triangle of `inner` crosses a
// triangle of `outer`. Otherwise false and *why names the first offending vertex.
bool IsNestedInside(const TriangleMesh& inner, const TriangleMesh& outer, std::string* why);

}  // namespace ivory

#endif  // IVORY_DATA_MESH_H_
