#include "render/triangle_geometry.h"

#include <Eigen/Geometry>
#include <cmath>
#include <limits>

namespace ivory {
namespace {

// Relative tolerance: |sin| of the angle between the ray and the plane (intersection), or of
// the triangle's angle at v0 (closest point), below which we call the configuration degenerate.
constexpr double kRelativeEpsilon = 1e-12;

// Distance and unit direction from p - x*.
void SetDistance(const Eigen::Vector3d& diff, ClosestPointResult* r) {
  r->distance = diff.norm();
  r->direction = r->distance > 0 ? Eigen::Vector3d(diff / r->distance) : Eigen::Vector3d::Zero();
}

// Closest point of segment [a, b] to p: fills the parameter s in [0, 1] (point = a + s (b - a)).
double ClosestOnSegment(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                        const Eigen::Vector3d& b) {
  const Eigen::Vector3d ab = b - a;
  const double len2 = ab.squaredNorm();
  if (len2 <= 0) return 0;
  const double s = (p - a).dot(ab) / len2;
  return s <= 0 ? 0 : (s >= 1 ? 1 : s);
}

// Degenerate triangles: the nearest of the three edges (a zero-length edge is its vertex).
ClosestPointResult ClosestPointOnDegenerateTriangle(const Eigen::Vector3d& p,
                                                    const Eigen::Vector3d* v) {
  ClosestPointResult best;
  best.distance = std::numeric_limits<double>::infinity();
  static constexpr ClosestPointResult::Feature kEdges[3] = {
      ClosestPointResult::kEdge01, ClosestPointResult::kEdge12, ClosestPointResult::kEdge20};
  static constexpr ClosestPointResult::Feature kVertices[3] = {
      ClosestPointResult::kVertex0, ClosestPointResult::kVertex1, ClosestPointResult::kVertex2};
  for (int e = 0; e < 3; ++e) {
    const int i = e, j = (e + 1) % 3;
    const double s = ClosestOnSegment(p, v[i], v[j]);
    double b[3] = {0, 0, 0};
    b[i] = 1 - s;
    b[j] = s;
    const Eigen::Vector3d diff = (p - v[i]) - s * (v[j] - v[i]);
    const double d = diff.norm();
    if (d < best.distance) {
      best.point = s == 1 ? v[j] : v[i] + s * (v[j] - v[i]);
      best.b0 = b[0];
      best.b1 = b[1];
      best.b2 = b[2];
      SetDistance(diff, &best);
      best.feature = s == 0 ? kVertices[i] : (s == 1 ? kVertices[j] : kEdges[e]);
    }
  }
  return best;
}

// Möller–Trumbore without the inside and range tests: u, v, t of the ray against the plane.
// False for a parallel ray or a degenerate triangle.
bool MollerTrumbore(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction,
                    const Eigen::Vector3d& v0, const Eigen::Vector3d& v1, const Eigen::Vector3d& v2,
                    double* u, double* v, double* t) {
  const Eigen::Vector3d e1 = v1 - v0;
  const Eigen::Vector3d e2 = v2 - v0;
  const Eigen::Vector3d pvec = direction.cross(e2);
  // det = -d·((v1-v0)x(v2-v0)): zero for a parallel ray and for a degenerate triangle. The scale
  // makes the threshold invariant to the units of the mesh and of the direction.
  const double det = e1.dot(pvec);
  const double scale = direction.norm() * e1.norm() * e2.norm();
  if (!(std::abs(det) > kRelativeEpsilon * scale)) return false;  // also rejects NaN
  const double inv_det = 1.0 / det;
  const Eigen::Vector3d s = origin - v0;
  const Eigen::Vector3d qvec = s.cross(e1);
  *u = s.dot(pvec) * inv_det;
  *v = direction.dot(qvec) * inv_det;
  *t = e2.dot(qvec) * inv_det;
  return true;
}

}  // namespace

bool IntersectRayTriangle(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction,
                          const Eigen::Vector3d& v0, const Eigen::Vector3d& v1,
                          const Eigen::Vector3d& v2, double t_min, double t_max,
                          RayTriangleHit* hit) {
  double u, v, t;
  if (!MollerTrumbore(origin, direction, v0, v1, v2, &u, &v, &t)) return false;
  if (!(u >= 0 && v >= 0 && u + v <= 1)) return false;
  if (!(t > t_min && t < t_max)) return false;
  hit->t = t;
  hit->b0 = 1 - u - v;
  hit->b1 = u;
  hit->b2 = v;
  return true;
}

bool IntersectRayTrianglePlane(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction,
                               const Eigen::Vector3d& v0, const Eigen::Vector3d& v1,
                               const Eigen::Vector3d& v2, RayTriangleHit* hit) {
  double u, v, t;
  if (!MollerTrumbore(origin, direction, v0, v1, v2, &u, &v, &t)) return false;
  hit->t = t;
  hit->b0 = 1 - u - v;
  hit->b1 = u;
  hit->b2 = v;
  return true;
}

Eigen::Vector3d TriangleNormal(const Eigen::Vector3d& v0, const Eigen::Vector3d& v1,
                               const Eigen::Vector3d& v2) {
  return (v1 - v0).cross(v2 - v0);
}

void HitDistanceVertexGradient(const Eigen::Vector3d& direction, const Eigen::Vector3d& v0,
                               const Eigen::Vector3d& v1, const Eigen::Vector3d& v2,
                               const RayTriangleHit& hit, Eigen::Vector3d dt_dv[3]) {
  const Eigen::Vector3d n = TriangleNormal(v0, v1, v2);
  const Eigen::Vector3d g = n / n.dot(direction);
  dt_dv[0] = hit.b0 * g;
  dt_dv[1] = hit.b1 * g;
  dt_dv[2] = hit.b2 * g;
}

namespace {

// Ericson's Voronoi-region tests of a triangle that is not degenerate: the feature p lies in
// front of, p - x* formed relative to that feature (so that it keeps full relative precision
// when p is close to the triangle), and what the barycentrics follow from. Shared by
// ClosestPointOnTriangle and SquaredDistanceToTriangle so that the two agree bit for bit.
struct TriangleRegion {
  ClosestPointResult::Feature feature;
  Eigen::Vector3d diff;           // p - x*
  double s = 0;                   // edge parameter of an edge feature
  double va = 0, vb = 0, vc = 0;  // unnormalised barycentrics of the face feature
};

inline TriangleRegion LocateInTriangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                       const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                                       const Eigen::Vector3d& ab, const Eigen::Vector3d& ac) {
  TriangleRegion r;
  const Eigen::Vector3d ap = p - a;
  const double d1 = ab.dot(ap);
  const double d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) {
    r.feature = ClosestPointResult::kVertex0;
    r.diff = ap;
    return r;
  }

  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp);
  const double d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) {
    r.feature = ClosestPointResult::kVertex1;
    r.diff = bp;
    return r;
  }

  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) {
    r.feature = ClosestPointResult::kEdge01;
    r.s = d1 / (d1 - d3);
    r.diff = ap - r.s * ab;
    return r;
  }

  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp);
  const double d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) {
    r.feature = ClosestPointResult::kVertex2;
    r.diff = cp;
    return r;
  }

  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) {
    r.feature = ClosestPointResult::kEdge20;
    r.s = d2 / (d2 - d6);
    r.diff = ap - r.s * ac;
    return r;
  }

  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    r.feature = ClosestPointResult::kEdge12;
    r.s = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    r.diff = bp - r.s * (c - b);
    return r;
  }

  // Face: p - x* is the normal component of ap, exactly parallel to n up to rounding of one
  // product.
  const Eigen::Vector3d n = ab.cross(ac);
  r.feature = ClosestPointResult::kFace;
  r.diff = (n.dot(ap) / n.squaredNorm()) * n;
  r.va = va;
  r.vb = vb;
  r.vc = vc;
  return r;
}

// Ericson's region tests divide by edge lengths and by the area; a degenerate triangle would
// give 0/0, so it takes the edge-wise path.
inline bool IsDegenerate(const Eigen::Vector3d& ab, const Eigen::Vector3d& ac) {
  return ab.cross(ac).squaredNorm() <=
         kRelativeEpsilon * kRelativeEpsilon * ab.squaredNorm() * ac.squaredNorm();
}

}  // namespace

ClosestPointResult ClosestPointOnTriangle(const Eigen::Vector3d& p, const Eigen::Vector3d& v0,
                                          const Eigen::Vector3d& v1, const Eigen::Vector3d& v2) {
  const Eigen::Vector3d ab = v1 - v0;
  const Eigen::Vector3d ac = v2 - v0;
  if (IsDegenerate(ab, ac)) {
    const Eigen::Vector3d v[3] = {v0, v1, v2};
    return ClosestPointOnDegenerateTriangle(p, v);
  }

  const TriangleRegion region = LocateInTriangle(p, v0, v1, v2, ab, ac);
  ClosestPointResult r;
  r.feature = region.feature;
  r.point = p - region.diff;
  SetDistance(region.diff, &r);
  const double s = region.s;
  switch (region.feature) {
    case ClosestPointResult::kVertex0:
      r.b0 = 1;
      r.point = v0;  // exact
      break;
    case ClosestPointResult::kVertex1:
      r.b1 = 1;
      r.point = v1;
      break;
    case ClosestPointResult::kVertex2:
      r.b2 = 1;
      r.point = v2;
      break;
    case ClosestPointResult::kEdge01:
      r.b0 = 1 - s;
      r.b1 = s;
      break;
    case ClosestPointResult::kEdge20:
      r.b0 = 1 - s;
      r.b2 = s;
      break;
    case ClosestPointResult::kEdge12:
      r.b1 = 1 - s;
      r.b2 = s;
      break;
    case ClosestPointResult::kFace: {
      // b0 from va rather than 1 - v - w, so that no barycentric rounds below zero.
      const double denom = 1.0 / (region.va + region.vb + region.vc);
      r.b0 = region.va * denom;
      r.b1 = region.vb * denom;
      r.b2 = region.vc * denom;
      break;
    }
  }
  return r;
}

bool IsDegenerateTriangle(const Eigen::Vector3d& v0, const Eigen::Vector3d& v1,
                          const Eigen::Vector3d& v2) {
  return IsDegenerate(v1 - v0, v2 - v0);
}

double SquaredDistanceToTriangle(const Eigen::Vector3d& p, const Eigen::Vector3d& v0,
                                 const Eigen::Vector3d& v1, const Eigen::Vector3d& v2) {
  return LocateInTriangle(p, v0, v1, v2, v1 - v0, v2 - v0).diff.squaredNorm();
}

TriangleDistanceBound::TriangleDistanceBound(const Eigen::Vector3d& v0, const Eigen::Vector3d& v1,
                                             const Eigen::Vector3d& v2) {
  // Everything is measured in double about the exact centroid and unit normal, and the margins
  // cover the float rounding of the stored ones (≤ 2^-24 per component). (Measuring about the
  // stored floats instead is not safe: Debian's GCC 12 at -O2 folds the float round trip away
  // in its SLP vectoriser, so the "stored" values read back unrounded.)
  auto round_up = [](double x) {
    return std::nextafter(static_cast<float>(x * (1 + 1e-12) + 1e-300), 1e30f);
  };
  const Eigen::Vector3d c = (v0 + v1 + v2) / 3.0;
  center = c.cast<float>();
  const double center_shift = 2e-7 * c.cwiseAbs().maxCoeff();  // |center − c| ≤ √3 2^-24 |c|∞
  const double r = std::max({(v0 - c).norm(), (v1 - c).norm(), (v2 - c).norm()});
  // The sphere about the stored centre holds the vertices, hence the triangle (their hull).
  radius = round_up(r + center_shift);
  const Eigen::Vector3d n = (v1 - v0).cross(v2 - v0);
  if (n.squaredNorm() > 0) {
    const Eigen::Vector3d m = n.normalized();
    normal = m.cast<float>();
    // Any unit vector gives a valid bound with the triangle's measured distance from its plane,
    // so a sliver's poor normal only loosens it. About the stored plane: that of (m, c), the
    // normal's rounding over the radius (≤ 2e-7 r) and the centre's shift.
    const double spread =
        std::max({std::abs(m.dot(v0 - c)), std::abs(m.dot(v1 - c)), std::abs(m.dot(v2 - c))});
    plane_slack =
        round_up(spread + 2e-7 * r + center_shift + 1e-12 * (c.cwiseAbs().sum() + r));
  }
}

Eigen::Vector3d ClosestPointDistancePointGradient(const Eigen::Vector3d& p,
                                                  const ClosestPointResult& r) {
  return r.direction;
}

void ClosestPointDistanceVertexGradient(const Eigen::Vector3d& p, const ClosestPointResult& r,
                                        Eigen::Vector3d dd_dv[3]) {
  const Eigen::Vector3d u = ClosestPointDistancePointGradient(p, r);
  dd_dv[0] = -r.b0 * u;
  dd_dv[1] = -r.b1 * u;
  dd_dv[2] = -r.b2 * u;
}

void SignedDistanceVertexGradient(const Eigen::Vector3d& p, const ClosestPointResult& r,
                                  double sign, Eigen::Vector3d dq_dv[3]) {
  ClosestPointDistanceVertexGradient(p, r, dq_dv);
  for (int i = 0; i < 3; ++i) dq_dv[i] *= sign;
}

}  // namespace ivory
