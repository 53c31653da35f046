// What makes an input solid unusable, said in the user's terms: empty, not closed (with a count
// of open edges), inverted, self-intersecting, or in metres / micrometres instead of
// millimetres. Also the connected shells of a mesh, to keep a solid's outer shell.
#ifndef IVORY_PREPARE_SOLID_CHECK_H_
#define IVORY_PREPARE_SOLID_CHECK_H_

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "data/mesh.h"

namespace ivory {

// The prepare module's shared small helpers: a number as the messages print it (%.4g), a
// point as "(x, y, z)", and an undirected edge's hash key.
std::string FormatNumber(double v);
std::string FormatPoint(const Eigen::Vector3d& p);
uint64_t UndirectedEdgeKey(int a, int b);

struct EdgeCounts {
  int open = 0;          // used by one triangle
  int non_manifold = 0;  // used by more than two
  int misoriented = 0;   // used by two triangles in the same direction
};
EdgeCounts CountBadEdges(const TriangleMesh& mesh);

// Vertices whose triangles do not form a single fan (the surface touches itself there).
int CountNonManifoldVertices(const TriangleMesh& mesh);

// Pairs of triangles that share no vertex and cross each other, found through a uniform grid;
// stops at `max_pairs`. Touching without crossing does not count.
std::vector<std::pair<int, int>> FindSelfIntersections(const TriangleMesh& mesh,
                                                       int max_pairs = 16);

struct SolidCheckOptions {
  // A tooth is 5-30 mm long; a solid's largest extent must fall in this range, mm.
  double min_extent_mm = 2.0;
  double max_extent_mm = 60.0;
  bool check_self_intersections = true;
};

// Empty on success; otherwise a message that starts with `path` and says what is wrong.
std::string CheckSolid(const std::string& path, const TriangleMesh& mesh,
                       const SolidCheckOptions& options = SolidCheckOptions());

// The edge-connected components of `mesh`, each as its own mesh (unused vertices dropped,
// vertex order kept).
std::vector<TriangleMesh> ConnectedShells(const TriangleMesh& mesh);

// Removes vertices no triangle uses, keeping the order of the others.
TriangleMesh CompactVertices(const TriangleMesh& mesh);

}  // namespace ivory

#endif  // IVORY_PREPARE_SOLID_CHECK_H_
