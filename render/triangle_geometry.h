// Double-precision triangle geometry and its vertex derivatives: ray hits refined after Embree's
// single-precision traversal (ARCHITECTURE.md §2) and closest points for the signed distance q
// to the dentin surface, with the derivatives the dentin-shape score needs (ARCHITECTURE.md §5).
#ifndef IVORY_RENDER_TRIANGLE_GEOMETRY_H_
#define IVORY_RENDER_TRIANGLE_GEOMETRY_H_

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <limits>

namespace ivory {

struct RayTriangleHit {
  double t = 0;  // hit = origin + t * direction (direction need not be unit length)
  double b0 = 0, b1 = 0, b2 = 0;  // barycentrics of v0, v1, v2: hit = b0 v0 + b1 v1 + b2 v2
};

// Möller–Trumbore in double. Two-sided. Returns true and fills *hit when the ray meets the
// triangle (edges included) with t_min < t < t_max. Returns false when it misses, when the ray
// is parallel to the triangle's plane (to a relative tolerance of 1e-12), when the triangle is
// degenerate or the direction is zero; *hit is then unspecified.
bool IntersectRayTriangle(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction,
                          const Eigen::Vector3d& v0, const Eigen::Vector3d& v1,
                          const Eigen::Vector3d& v2, double t_min, double t_max,
                          RayTriangleHit* hit);

// The ray's intersection with the triangle's plane, with no inside or range test: barycentrics
// may be negative (they still satisfy hit = b0 v0 + b1 v1 + b2 v2) and t may be any sign. False
// only for a parallel ray or a degenerate triangle. For refining a single-precision hit that lies
// on an edge in float but just outside the triangle in double: t stays a smooth function of the
// vertices (HitDistanceVertexGradient applies unchanged), where falling back to the float t would
// not be.
bool IntersectRayTrianglePlane(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction,
                               const Eigen::Vector3d& v0, const Eigen::Vector3d& v1,
                               const Eigen::Vector3d& v2, RayTriangleHit* hit);

// Unnormalised geometric normal (v1 - v0) x (v2 - v0): counter-clockwise vertices face it, and
// its length is twice the triangle's area.
Eigen::Vector3d TriangleNormal(const Eigen::Vector3d& v0, const Eigen::Vector3d& v1,
                               const Eigen::Vector3d& v2);

// ∂t/∂v_i of a hit's ray parameter when vertex i moves and the ray stays fixed:
// dt_dv[i] = b_i n / (n·d) with n the triangle normal (any scale; it cancels) and d the ray
// direction that produced `hit`. To first order only the plane's offset at the hit point matters;
// its tilt does not, because the hit lies on the plane.
void HitDistanceVertexGradient(const Eigen::Vector3d& direction, const Eigen::Vector3d& v0,
                               const Eigen::Vector3d& v1, const Eigen::Vector3d& v2,
                               const RayTriangleHit& hit, Eigen::Vector3d dt_dv[3]);

struct ClosestPointResult {
  enum Feature { kFace, kEdge01, kEdge12, kEdge20, kVertex0, kVertex1, kVertex2 };
  Eigen::Vector3d point = Eigen::Vector3d::Zero();  // x* = b0 v0 + b1 v1 + b2 v2
  double b0 = 0, b1 = 0, b2 = 0;  // sum to 1; exactly 0 off the feature, exactly 1 at a vertex
  double distance = 0;            // |p - x*|
  // (p - x*)/|p - x*|, formed in the feature's own frame (accurate even for p within rounding of
  // the triangle); zero when p lies on the triangle.
  Eigen::Vector3d direction = Eigen::Vector3d::Zero();
  Feature feature = kFace;  // the Voronoi region of the triangle that p lies in
};

// Closest point of triangle (v0, v1, v2) to p (Ericson, Real-Time Collision Detection §5.1.5),
// in double. A degenerate triangle (zero area to a relative 1e-12 in the sine of its angle at v0)
// is treated as its three edges, so the result is still the closest point of the point set.
ClosestPointResult ClosestPointOnTriangle(const Eigen::Vector3d& p, const Eigen::Vector3d& v0,
                                          const Eigen::Vector3d& v1, const Eigen::Vector3d& v2);

// Whether ClosestPointOnTriangle treats the triangle as degenerate (takes its edge-wise path).
bool IsDegenerateTriangle(const Eigen::Vector3d& v0, const Eigen::Vector3d& v1,
                          const Eigen::Vector3d& v2);

// |p - x*|² for a triangle that is not degenerate (IsDegenerateTriangle false), by exactly the
// arithmetic of ClosestPointOnTriangle, so that its square root equals that function's distance
// bit for bit; without the closest point, barycentrics and direction. For rejecting triangles
// of a nearest-triangle search cheaply. Unspecified for a degenerate triangle.
double SquaredDistanceToTriangle(const Eigen::Vector3d& p, const Eigen::Vector3d& v0,
                                 const Eigen::Vector3d& v1, const Eigen::Vector3d& v2);

// A lower bound of the distance from a point to a triangle, in 32 bytes (half a cache line, so
// that a large dentin's bounds stay in cache), for rejecting most triangles of a nearest-triangle
// search without reading their vertices. The triangle lies within δ of a plane (n, c) and within
// a disk of radius r about c in it, so with h the distance of p to that plane and w that of its
// projection to c, the distance is at least √(max(0, h − δ)² + max(0, w − r)²): tight both where
// the surface curves away from p (outside a convex core) and towards it (inside one). Stored in
// float, evaluated in double; r and δ hold for the stored c and n (their margins cover the
// rounding to float), and the test's margins cover the rest, so that CannotBeNearer is false for
// every triangle whose ClosestPointOnTriangle distance is below `best`.
struct alignas(32) TriangleDistanceBound {
  TriangleDistanceBound() = default;
  TriangleDistanceBound(const Eigen::Vector3d& v0, const Eigen::Vector3d& v1,
                        const Eigen::Vector3d& v2);

  // Whether the triangle is at least `best` from p.
  bool CannotBeNearer(const Eigen::Vector3d& p, double best) const {
    const Eigen::Vector3d pc = p - center.cast<double>();
    const double d2 = pc.squaredNorm();
    // (Never 0: a zero lower bound proves nothing, even where best² underflows.)
    const double bound2 =
        std::max(best * best * (1 + 1e-12), std::numeric_limits<double>::denorm_min());
    const double reach = best + radius;  // the bounding sphere alone: cheap, rejects far ones
    if (d2 >= reach * reach * (1 + 1e-12)) return true;
    // h of the unit normal n / |n|: |n| is 1 to 2e-7 (float components); the double rounding of
    // the dot product is below 1e-12 |p − c| ≤ 1e-12 max(1, |p − c|²).
    const double h = std::abs(normal.cast<double>().dot(pc));
    const double rounding = 1e-12 * std::max(1.0, d2);
    const double h_lo = std::max(0.0, h * (1 - 3e-7) - rounding - plane_slack);
    if (h_lo * h_lo >= bound2) return true;  // the plane alone: no square root
    const double h_hi = h * (1 + 3e-7) + rounding;
    const double w2_lo = d2 * (1 - 1e-12) - h_hi * h_hi;
    const double r = radius;
    const double w_out = w2_lo > r * r ? std::sqrt(w2_lo) - r : 0.0;
    return h_lo * h_lo + w_out * w_out >= bound2;
  }

  Eigen::Vector3f center = Eigen::Vector3f::Zero();  // the centroid, rounded to float
  float radius = 0;                                  // holds the vertices about `center`
  Eigen::Vector3f normal = Eigen::Vector3f::Zero();  // unit to 2e-7; zero: no plane (sphere only)
  float plane_slack = 0;                             // δ: the vertices' distance from the plane
};

// ∂|p - x*|/∂v_i = -b_i (p - x*)/|p - x*| with p fixed (envelope theorem: x* slides within its
// feature, perpendicular to p - x*, so only the b_i-weighted motion of the feature counts; one
// formula for face, edge and vertex cases, ARCHITECTURE.md §5). `r` must be the result for p
// (the direction is taken from r.direction).
// When p lies on the triangle (distance 0) the distance is not differentiable and all three
// gradients are set to zero.
void ClosestPointDistanceVertexGradient(const Eigen::Vector3d& p, const ClosestPointResult& r,
                                        Eigen::Vector3d dd_dv[3]);

// ∂|p - x*|/∂p = (p - x*)/|p - x*| = r.direction (zero when p lies on the triangle).
Eigen::Vector3d ClosestPointDistancePointGradient(const Eigen::Vector3d& p,
                                                  const ClosestPointResult& r);

// Signed distance q = sign * |p - x*| with sign = +1 or -1 (for the dentin blend: +1 when p is
// outside D, in enamel; -1 inside, in dentin). The sign is constant where q is differentiable,
// so ∂q/∂v_i = sign * ∂|p - x*|/∂v_i = -b_i n̂ with n̂ = sign (p - x*)/|p - x*|.
void SignedDistanceVertexGradient(const Eigen::Vector3d& p, const ClosestPointResult& r,
                                  double sign, Eigen::Vector3d dq_dv[3]);

}  // namespace ivory

#endif  // IVORY_RENDER_TRIANGLE_GEOMETRY_H_
