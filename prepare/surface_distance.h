// Distance queries against a closed triangle mesh: the closest point, and on which side of the
// surface a point lies (by the angle-weighted pseudo-normal of the closest feature, Baerentzen &
// Aanaes 2005), accelerated by a uniform grid and limited to a search radius.
#ifndef IVORY_PREPARE_SURFACE_DISTANCE_H_
#define IVORY_PREPARE_SURFACE_DISTANCE_H_

#include <Eigen/Core>
#include <vector>

#include "data/mesh.h"

namespace ivory {

// Closest point on triangle abc to p (Ericson, Real-Time Collision Detection §5.1.5). *feature:
// 0..2 the corner a, b, c; 3..5 the edge ab, bc, ca; 6 the interior.
Eigen::Vector3d ClosestPointOnTriangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                       const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                                       int* feature);

struct SurfacePoint {
  bool found = false;                                 // a triangle lies within the search radius
  double distance = 0;                                // unsigned, to `closest`
  bool inside = false;                                // p is inside the closed surface (or on it)
  Eigen::Vector3d closest = Eigen::Vector3d::Zero();  // on the surface
  Eigen::Vector3d pseudo_normal = Eigen::Vector3d::Zero();  // outward unit pseudo-normal of
                                                            // the closest feature
  int triangle = -1;                                        // the closest point's triangle
};

class SurfaceDistance {
 public:
  // `mesh` must be closed and consistently oriented (outward); it must outlive this.
  // `max_radius`: the largest search radius the queries will use (sets the grid's cells).
  SurfaceDistance(const TriangleMesh& mesh, double max_radius);

  // The closest point within `radius` (<= max_radius); found = false when there is none.
  SurfacePoint Query(const Eigen::Vector3d& p, double radius) const;

  // The direction into the surface seen from p (inside it, `nearest` = Query(p)): the sum over
  // the triangles within nearest.distance + band of their unit direction from the closest point
  // to p (their feature's inward pseudo-normal when p is on them), weighted down linearly to 0
  // at the band's edge. On the axis of a sharp cone it points along the axis, where the
  // closest point alone would flip from side to side.
  Eigen::Vector3d InwardDirection(const Eigen::Vector3d& p, const SurfacePoint& nearest,
                                  double band) const;

 private:
  // f(triangle, closest point, feature, distance) for every triangle within `radius` of p.
  template <typename F>
  void ForEachNear(const Eigen::Vector3d& p, double radius, F f) const;
  Eigen::Vector3d FeatureNormal(int triangle, int feature) const;

  int Cell(double x, int axis) const;

  const TriangleMesh& mesh_;
  std::vector<Eigen::Vector3d> face_normals_, vertex_normals_;
  std::vector<std::array<Eigen::Vector3d, 3>> edge_normals_;  // per triangle: ab, bc, ca
  Eigen::Vector3d lo_, hi_;
  int dims_[3];
  double cell_size_;
  std::vector<int> start_, items_;
  mutable std::vector<int> stamp_;
  mutable int query_ = 0;
};

}  // namespace ivory

#endif  // IVORY_PREPARE_SURFACE_DISTANCE_H_
