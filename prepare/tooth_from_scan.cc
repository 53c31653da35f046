#include "prepare/tooth_from_scan.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <numeric>
#include <unordered_map>

#include "prepare/solid_check.h"
#include "prepare/surface_distance.h"

namespace ivory {
namespace {

// After the alignment, template dentin farther outside the scan than this is not the
// template's fault to be repaired by pulling it in: the scan is not the crown it should be.
constexpr double kMaxPullInMm = 1.0;

// The closest point on `surface` within `max_radius`, searched in growing radii (the grid's
// cells suit the smallest, so near points are found quickly and far ones still are).
SurfacePoint Nearest(const SurfaceDistance& surface, const Eigen::Vector3d& p, double max_radius) {
  for (double r = 0.5;; r *= 2) {
    const SurfacePoint q = surface.Query(p, std::min(r, max_radius));
    if (q.found || r >= max_radius) return q;
  }
}

double Cross2(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c) {
  return (b - a).x() * (c - a).y() - (b - a).y() * (c - a).x();
}

// Ear clipping of a simple counter-clockwise polygon; each step clips the ear of the best
// shape (area over the squared edge lengths), which keeps a convex cut from becoming a fan
// of slivers. False when no ear is left (the polygon is not simple).
bool EarClip(const std::vector<Eigen::Vector2d>& pts, std::vector<std::array<int, 3>>* tris) {
  std::vector<int> poly(pts.size());
  std::iota(poly.begin(), poly.end(), 0);
  double scale = 0;
  for (const Eigen::Vector2d& p : pts) scale = std::max(scale, p.cwiseAbs().maxCoeff());
  const double eps = 1e-14 * scale * scale;
  while (poly.size() > 3) {
    const int m = int(poly.size());
    int best = -1;
    double best_quality = -1;
    for (int i = 0; i < m; ++i) {
      const int ia = poly[(i + m - 1) % m], ib = poly[i], ic = poly[(i + 1) % m];
      const Eigen::Vector2d &a = pts[ia], &b = pts[ib], &c = pts[ic];
      const double area = Cross2(a, b, c);
      if (area <= eps) continue;
      bool empty = true;
      for (int j : poly) {
        if (j == ia || j == ib || j == ic) continue;
        const Eigen::Vector2d& p = pts[j];
        if (Cross2(a, b, p) >= 0 && Cross2(b, c, p) >= 0 && Cross2(c, a, p) >= 0) {
          empty = false;
          break;
        }
      }
      if (!empty) continue;
      const double quality =
          area / ((b - a).squaredNorm() + (c - b).squaredNorm() + (a - c).squaredNorm());
      if (quality > best_quality) {
        best_quality = quality;
        best = i;
      }
    }
    if (best < 0) return false;
    tris->push_back({poly[(best + m - 1) % m], poly[best], poly[(best + 1) % m]});
    poly.erase(poly.begin() + best);
  }
  if (Cross2(pts[poly[0]], pts[poly[1]], pts[poly[2]]) <= eps) return false;
  tris->push_back({poly[0], poly[1], poly[2]});
  return true;
}

struct Moments {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  Eigen::Matrix3d axes = Eigen::Matrix3d::Identity();  // principal axes, ascending variance
};

// Area-weighted moments of the triangles t with use[t].
Moments AreaMoments(const TriangleMesh& m, const std::vector<char>& use) {
  double area = 0;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  Eigen::Matrix3d second = Eigen::Matrix3d::Zero();
  for (int t = 0; t < m.num_triangles(); ++t) {
    if (!use[t]) continue;
    const Eigen::Vector3i& f = m.triangles[t];
    const Eigen::Vector3d &a = m.positions[f[0]], &b = m.positions[f[1]], &c = m.positions[f[2]];
    const double w = 0.5 * (b - a).cross(c - a).norm();
    const Eigen::Vector3d g = (a + b + c) / 3;
    area += w;
    mean += w * g;
    second += w * g * g.transpose();
  }
  Moments out;
  if (!(area > 0)) return out;
  out.mean = mean / area;
  const Eigen::Matrix3d covariance = second / area - out.mean * out.mean.transpose();
  out.axes = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(covariance).eigenvectors();
  return out;
}

// One correspondence: template point p (template coordinates), scan point q, the normal of
// the surface q (or p) lies on, their distance.
struct Pair {
  Eigen::Vector3d p, q, n;
  double distance;
};

struct IcpProblem {
  const TriangleMesh* scan;
  const SurfaceDistance* scan_distance;
  const std::vector<char>* scan_usable;
  std::vector<Eigen::Vector3d> scan_points;  // vertices of the usable triangles
  const TriangleMesh* template_outer;
  double max_radius;
  AlignOptions options;
};

struct PairSet {
  std::vector<Pair> scan_to_template, template_to_scan;
  double rms_s2t = 0, rms_t2s = 0, rms = 0;
  double untrimmed_s2t = 0;  // over every scan point: the candidates' score
};

// Drops the pairs beyond the trim distance; returns the RMS of the rest.
double Trim(const AlignOptions& o, std::vector<Pair>* pairs) {
  if (pairs->empty()) return 0;
  std::vector<double> d;
  for (const Pair& p : *pairs) d.push_back(p.distance);
  std::nth_element(d.begin(), d.begin() + d.size() / 2, d.end());
  const double limit = std::max(o.trim_factor * d[d.size() / 2], o.trim_floor_mm);
  pairs->erase(std::remove_if(pairs->begin(), pairs->end(),
                              [&](const Pair& p) { return p.distance > limit; }),
               pairs->end());
  double sum = 0;
  for (const Pair& p : *pairs) sum += p.distance * p.distance;
  return pairs->empty() ? 0 : std::sqrt(sum / pairs->size());
}

PairSet FindPairs(const IcpProblem& problem, const TemplateAlignment& a) {
  PairSet set;
  TriangleMesh moved = *problem.template_outer;
  for (Eigen::Vector3d& p : moved.positions) p = a.Apply(p);
  const SurfaceDistance template_distance(moved, 0.5);
  const Eigen::Vector3d inverse_scale = a.scale.cwiseInverse();
  double untrimmed = 0;
  for (const Eigen::Vector3d& q : problem.scan_points) {
    const SurfacePoint r = Nearest(template_distance, q, problem.max_radius);
    if (!r.found) {
      untrimmed += problem.max_radius * problem.max_radius;
      continue;
    }
    untrimmed += r.distance * r.distance;
    const Eigen::Vector3d p =
        inverse_scale.cwiseProduct(a.rotation.transpose() * (r.closest - a.translation));
    set.scan_to_template.push_back({p, q, r.pseudo_normal, r.distance});
  }
  set.untrimmed_s2t = std::sqrt(untrimmed / std::max<size_t>(problem.scan_points.size(), 1));
  const TriangleMesh& tmpl = *problem.template_outer;
  for (int v = 0; v < tmpl.num_vertices(); ++v) {
    const SurfacePoint r = Nearest(*problem.scan_distance, moved.positions[v], problem.max_radius);
    // The template's root finds the caps or their rims: it has no counterpart in the scan.
    if (!r.found || !(*problem.scan_usable)[r.triangle]) continue;
    set.template_to_scan.push_back({tmpl.positions[v], r.closest, r.pseudo_normal, r.distance});
  }
  set.rms_s2t = Trim(problem.options, &set.scan_to_template);
  set.rms_t2s = Trim(problem.options, &set.template_to_scan);
  const double n1 = set.scan_to_template.size(), n2 = set.template_to_scan.size();
  set.rms =
      n1 + n2 > 0
          ? std::sqrt((n1 * set.rms_s2t * set.rms_s2t + n2 * set.rms_t2s * set.rms_t2s) / (n1 + n2))
          : 0;
  return set;
}

// One Gauss-Newton step of the point-to-plane distances of both pair sets (each set weighted
// as a whole, so that the scan's and the template's point counts do not matter) in the
// rotation (about the pairs' centre), the log-scales along the template's axes and the
// translation. Returns how far the farthest template vertex moved.
double Step(const IcpProblem& problem, const PairSet& pairs, TemplateAlignment* a) {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  int count = 0;
  for (const auto* set : {&pairs.scan_to_template, &pairs.template_to_scan}) {
    for (const Pair& p : *set) {
      centre += a->Apply(p.p);
      ++count;
    }
  }
  if (count < 9) return 0;
  centre /= count;
  Eigen::Matrix<double, 9, 9> A = Eigen::Matrix<double, 9, 9>::Zero();
  Eigen::Matrix<double, 9, 1> b = Eigen::Matrix<double, 9, 1>::Zero();
  for (const auto* set : {&pairs.scan_to_template, &pairs.template_to_scan}) {
    if (set->empty()) continue;
    const double w = 1.0 / set->size();
    for (const Pair& p : *set) {
      const Eigen::Vector3d x = a->Apply(p.p);
      Eigen::Matrix<double, 9, 1> j;
      j.segment<3>(0) = (x - centre).cross(p.n);
      for (int k = 0; k < 3; ++k) {
        j[3 + k] = p.n.dot(a->rotation.col(k)) * a->scale[k] * p.p[k];
      }
      j.segment<3>(6) = p.n;
      const double r = p.n.dot(x - p.q);
      A += w * j * j.transpose();
      b += w * r * j;
    }
  }
  A.diagonal().array() += 1e-9 * A.trace() / 9 + 1e-12;
  Eigen::Matrix<double, 9, 1> x = A.ldlt().solve(-b);
  if (!x.allFinite()) return 0;
  // Small steps: the linearisation holds for a few degrees and percent.
  const double largest = std::max(x.segment<3>(0).norm() / 0.2, x.segment<3>(3).norm() / 0.1);
  if (largest > 1) x /= largest;
  const Eigen::Vector3d omega = x.segment<3>(0);
  const Eigen::Matrix3d turn =
      omega.norm() > 0 ? Eigen::AngleAxisd(omega.norm(), omega.normalized()).toRotationMatrix()
                       : Eigen::Matrix3d::Identity();
  TemplateAlignment next = *a;
  next.rotation = turn * a->rotation;
  next.scale = a->scale.cwiseProduct(x.segment<3>(3).array().exp().matrix());
  next.translation = turn * (a->translation - centre) + centre + x.segment<3>(6);
  double moved = 0;
  for (const Eigen::Vector3d& p : problem.template_outer->positions) {
    moved = std::max(moved, (next.Apply(p) - a->Apply(p)).norm());
  }
  next.iterations = a->iterations + 1;
  *a = next;
  return moved;
}

void Record(const PairSet& pairs, TemplateAlignment* a) {
  a->rms_scan_to_template_mm = pairs.rms_s2t;
  a->rms_template_to_scan_mm = pairs.rms_t2s;
  a->rms_mm = pairs.rms;
  a->scan_pairs = int(pairs.scan_to_template.size());
  a->template_pairs = int(pairs.template_to_scan.size());
}

}  // namespace

bool TemplateToothType(const std::string& name, ToothType* type) {
  if (name == "incisor") {
    *type = ToothType::kCentralIncisor;
  } else if (name == "canine") {
    *type = ToothType::kCanine;
  } else if (name == "premolar") {
    *type = ToothType::kFirstPremolar;
  } else if (name == "molar") {
    *type = ToothType::kFirstMolar;
  } else {
    return false;
  }
  return true;
}

bool BoundaryLoops(const TriangleMesh& mesh, std::vector<std::vector<int>>* loops,
                   std::string* error) {
  std::unordered_map<uint64_t, int> uses;
  for (const Eigen::Vector3i& t : mesh.triangles) {
    for (int k = 0; k < 3; ++k) ++uses[UndirectedEdgeKey(t[k], t[(k + 1) % 3])];
  }
  std::unordered_map<int, int> next;  // open edge a -> b, as its triangle traverses it
  std::vector<int> starts;
  int non_manifold = 0;
  for (const Eigen::Vector3i& t : mesh.triangles) {
    for (int k = 0; k < 3; ++k) {
      const int a = t[k], b = t[(k + 1) % 3];
      const int u = uses[UndirectedEdgeKey(a, b)];
      if (u > 2) ++non_manifold;
      if (u != 1) continue;
      if (!next.emplace(a, b).second) {
        *error = "vertex " + std::to_string(a) + " at " + FormatPoint(mesh.positions[a]) +
                 " has two open edges leaving it (the surface pinches there)";
        return false;
      }
      starts.push_back(a);
    }
  }
  if (non_manifold > 0) {
    *error = std::to_string(non_manifold) + " non-manifold edges (used by more than two triangles)";
    return false;
  }
  loops->clear();
  std::unordered_map<int, char> visited;
  for (int start : starts) {
    if (visited.count(start)) continue;
    std::vector<int> loop;
    int v = start;
    while (!visited.count(v)) {
      visited[v] = 1;
      loop.push_back(v);
      const auto it = next.find(v);
      if (it == next.end()) {
        *error = "the open edges end at vertex " + std::to_string(v) + " at " +
                 FormatPoint(mesh.positions[v]) + " (inconsistently oriented triangles there)";
        return false;
      }
      v = it->second;
    }
    if (v != start) {
      *error = "two openings meet at vertex " + std::to_string(v) + " at " +
               FormatPoint(mesh.positions[v]);
      return false;
    }
    loops->push_back(std::move(loop));
  }
  return true;
}

bool CloseHoles(TriangleMesh* mesh, std::vector<std::vector<int>>* loops, std::string* error) {
  if (!BoundaryLoops(*mesh, loops, error)) return false;
  mesh->uvs.clear();
  for (const std::vector<int>& loop : *loops) {
    Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
    for (int v : loop) centroid += mesh->positions[v];
    centroid /= double(loop.size());
    const int centre = mesh->num_vertices();
    mesh->positions.push_back(centroid);
    const int n = int(loop.size());
    // The loop's triangles traverse a -> b; the cap traverses it back.
    for (int i = 0; i < n; ++i) mesh->triangles.emplace_back(loop[(i + 1) % n], loop[i], centre);
  }
  return true;
}

bool CutBelowPlane(const TriangleMesh& mesh, const Eigen::Vector3d& normal, double offset,
                   TriangleMesh* kept, std::string* error) {
  const Eigen::Vector3d n = normal.normalized();
  double edge_sum = 0;
  for (const Eigen::Vector3i& t : mesh.triangles) {
    for (int k = 0; k < 3; ++k) {
      edge_sum += (mesh.positions[t[k]] - mesh.positions[t[(k + 1) % 3]]).norm();
    }
  }
  const double snap = 0.05 * edge_sum / std::max(3 * mesh.num_triangles(), 1);
  TriangleMesh work;
  work.positions = mesh.positions;
  std::vector<double> d(work.positions.size());
  for (size_t v = 0; v < d.size(); ++v) {
    d[v] = n.dot(work.positions[v]) - offset;
    if (std::abs(d[v]) < snap) {
      work.positions[v] -= d[v] * n;
      d[v] = 0;
    }
  }
  std::unordered_map<uint64_t, int> cut_vertex;
  auto cut = [&](int a, int b) {
    const auto [it, inserted] = cut_vertex.emplace(UndirectedEdgeKey(a, b), work.num_vertices());
    if (inserted) {
      const double s = d[a] / (d[a] - d[b]);
      Eigen::Vector3d p = work.positions[a] + s * (work.positions[b] - work.positions[a]);
      p -= (n.dot(p) - offset) * n;
      work.positions.push_back(p);
      d.push_back(0);
    }
    return it->second;
  };
  for (const Eigen::Vector3i& f : mesh.triangles) {
    const double lo = std::min({d[f[0]], d[f[1]], d[f[2]]});
    const double hi = std::max({d[f[0]], d[f[1]], d[f[2]]});
    if (lo >= 0) continue;  // on the far side, or in the plane
    if (hi <= 0) {
      work.triangles.push_back(f);
      continue;
    }
    std::vector<int> poly;
    for (int k = 0; k < 3; ++k) {
      const int a = f[k], b = f[(k + 1) % 3];
      if (d[a] <= 0) poly.push_back(a);
      if ((d[a] < 0 && d[b] > 0) || (d[a] > 0 && d[b] < 0)) poly.push_back(cut(a, b));
    }
    for (size_t i = 1; i + 1 < poly.size(); ++i) {
      work.triangles.emplace_back(poly[0], poly[i], poly[i + 1]);
    }
  }
  if (work.triangles.empty()) {
    *error = "nothing is left below the plane";
    return false;
  }
  std::vector<std::vector<int>> loops;
  if (!BoundaryLoops(work, &loops, error)) {
    *error = "the cut: " + *error;
    return false;
  }
  // The caps face +n (outward, toward what was cut off): counter-clockwise in (u, v), u x v = n.
  const Eigen::Vector3d u = n.unitOrthogonal(), v = n.cross(u);
  for (const std::vector<int>& loop : loops) {
    const std::vector<int> cap(loop.rbegin(), loop.rend());
    std::vector<Eigen::Vector2d> pts;
    double area = 0;
    for (int i : cap) pts.emplace_back(u.dot(work.positions[i]), v.dot(work.positions[i]));
    for (size_t i = 0; i < pts.size(); ++i) {
      const Eigen::Vector2d &a = pts[i], &b = pts[(i + 1) % pts.size()];
      area += a.x() * b.y() - a.y() * b.x();
    }
    std::vector<std::array<int, 3>> tris;
    if (!(area > 0) || !EarClip(pts, &tris)) {
      *error = "the cut's section through " + FormatPoint(work.positions[loop[0]]) +
               " is not a simple polygon";
      return false;
    }
    for (const auto& t : tris) work.triangles.emplace_back(cap[t[0]], cap[t[1]], cap[t[2]]);
  }
  *kept = CompactVertices(work);
  if (!IsClosedAndConsistentlyOriented(*kept, error)) {
    *error = "the cut is not closed: " + *error;
    return false;
  }
  return true;
}

bool AlignTemplate(const TriangleMesh& scan, const std::vector<char>& scan_usable,
                   const TriangleMesh& template_outer, const std::vector<char>& template_crown,
                   const Eigen::Vector3d& occlusal, const AlignOptions& options,
                   TemplateAlignment* alignment, std::string* error) {
  IcpProblem problem;
  problem.scan = &scan;
  problem.scan_usable = &scan_usable;
  problem.template_outer = &template_outer;
  problem.options = options;
  std::vector<char> point_used(scan.num_vertices(), 0);
  for (int t = 0; t < scan.num_triangles(); ++t) {
    if (!scan_usable[t]) continue;
    for (int k = 0; k < 3; ++k) point_used[scan.triangles[t][k]] = 1;
  }
  for (int v = 0; v < scan.num_vertices(); ++v) {
    if (point_used[v]) problem.scan_points.push_back(scan.positions[v]);
  }
  if (problem.scan_points.size() < 20) {
    *error = "too few points (" + std::to_string(problem.scan_points.size()) +
             ") away from the openings to align the template to";
    return false;
  }
  Eigen::Vector3d lo, hi;
  Bounds(scan, &lo, &hi);
  problem.max_radius = (hi - lo).norm();
  const SurfaceDistance scan_distance(scan, 0.5);
  problem.scan_distance = &scan_distance;

  // Initial orientations: the template's principal axes onto the scan's, every proper signed
  // permutation (the crown's axes need not be ordered alike: a molar's is shorter than wide);
  // scales from the bounding extents along the template's canonical axes; centroids matched.
  // The extents and moments are the template crown's when the scan is open at the gum line. A
  // scan without an opening may be a crown closed by the scanner's software or a whole tooth
  // (an outer surface from micro-CT): both hypotheses start, and the score chooses — the
  // crown's extents put on a whole tooth start it at about twice its length (stop 10's closed
  // incisor ended at an RMS of 0.28 mm and a labio-lingual scale of 0.86).
  const Moments ms = AreaMoments(scan, scan_usable);
  std::vector<TemplateAlignment> candidates;
  auto add_candidates = [&](const std::vector<char>& part) {
    std::vector<char> part_triangle(template_outer.num_triangles(), 0);
    for (int t = 0; t < template_outer.num_triangles(); ++t) {
      const Eigen::Vector3i& f = template_outer.triangles[t];
      part_triangle[t] = part[f[0]] && part[f[1]] && part[f[2]];
    }
    Eigen::Vector3d part_lo = Eigen::Vector3d::Constant(1e300), part_hi = -part_lo;
    for (int v = 0; v < template_outer.num_vertices(); ++v) {
      if (!part[v]) continue;
      part_lo = part_lo.cwiseMin(template_outer.positions[v]);
      part_hi = part_hi.cwiseMax(template_outer.positions[v]);
    }
    const Moments mt = AreaMoments(template_outer, part_triangle);
    int order[3] = {0, 1, 2};
    do {
      for (int signs = 0; signs < 8; ++signs) {
        Eigen::Matrix3d q = Eigen::Matrix3d::Zero();
        for (int i = 0; i < 3; ++i) q(order[i], i) = (signs >> i) & 1 ? -1 : 1;
        TemplateAlignment a;
        a.rotation = ms.axes * q * mt.axes.transpose();
        if (a.rotation.determinant() < 0) continue;
        if (occlusal.norm() > 0 && (a.rotation * -Eigen::Vector3d::UnitY()).dot(occlusal) < 0.5) {
          continue;
        }
        for (int k = 0; k < 3; ++k) {
          const Eigen::Vector3d axis = a.rotation.col(k);
          double smin = 1e300, smax = -1e300;
          for (const Eigen::Vector3d& p : problem.scan_points) {
            smin = std::min(smin, axis.dot(p));
            smax = std::max(smax, axis.dot(p));
          }
          a.scale[k] = (smax - smin) / std::max(part_hi[k] - part_lo[k], 1e-9);
        }
        a.translation = ms.mean - a.rotation * a.scale.cwiseProduct(mt.mean);
        candidates.push_back(a);
      }
    } while (std::next_permutation(order, order + 3));
  };
  add_candidates(template_crown);
  if (occlusal.norm() == 0) add_candidates(std::vector<char>(template_outer.num_vertices(), 1));

  double best_score = std::numeric_limits<double>::infinity();
  TemplateAlignment best;
  for (TemplateAlignment& a : candidates) {
    for (int i = 0; i < options.candidate_iterations; ++i) Step(problem, FindPairs(problem, a), &a);
    const PairSet pairs = FindPairs(problem, a);
    if (pairs.untrimmed_s2t < best_score) {
      best_score = pairs.untrimmed_s2t;
      best = a;
    }
  }
  if (candidates.empty() || !std::isfinite(best_score)) {
    *error = "no initial orientation of the template fits";
    return false;
  }
  best.candidates_tried = int(candidates.size());
  for (int i = 0; i < options.max_iterations; ++i) {
    if (Step(problem, FindPairs(problem, best), &best) < options.converged_mm) break;
  }
  const PairSet pairs = FindPairs(problem, best);
  Record(pairs, &best);
  *alignment = best;
  if (pairs.template_to_scan.size() < 20) {
    *error = "the aligned template overlaps the scan at only " +
             std::to_string(pairs.template_to_scan.size()) + " points";
    return false;
  }
  return true;
}

bool PrepareToothFromScan(const std::string& scan_path, ToothType type, const ScanOptions& options,
                          ScannedTooth* tooth, std::string* error) {
  const PrepareOptions& po = options.prepare;
  if (!(po.clearance_mm > 0)) {
    *error = "--clearance=" + FormatNumber(po.clearance_mm) + ": must be > 0 mm";
    return false;
  }
  if (!(po.scale > 0) || !std::isfinite(po.scale)) {
    *error = "--scale=" + FormatNumber(po.scale) + ": must be a positive number";
    return false;
  }
  TriangleMesh scan;
  if (!LoadMesh(scan_path, &scan, error)) return false;
  for (Eigen::Vector3d& p : scan.positions) p *= po.scale;
  scan.uvs.clear();
  ScanReport& report = tooth->scan;
  report = ScanReport();
  report.scan_triangles = scan.num_triangles();
  report.scan_vertices = scan.num_vertices();
  if (scan.num_triangles() == 0) {
    *error = scan_path + ": empty: the mesh has no triangles";
    return false;
  }
  report.open_edges = CountBadEdges(scan).open;
  if (report.open_edges > 0 && !options.close_holes) {
    *error = scan_path + ": not closed: " + std::to_string(report.open_edges) +
             " open edges (a scan of a crown is open at the gum line); pass --close_holes to "
             "close each opening";
    return false;
  }
  const int open_triangles = scan.num_triangles();
  std::vector<std::vector<int>> loops;
  std::string label = scan_path;
  if (report.open_edges > 0) {
    if (!CloseHoles(&scan, &loops, error)) {
      *error = scan_path + ": cannot close its openings: " + *error;
      return false;
    }
    report.holes_closed = int(loops.size());
    label += " with its " + std::to_string(loops.size()) + " opening(s) closed";
  }
  *error = CheckSolid(label, scan, po.check);
  if (!error->empty()) return false;

  // Triangles of the scan the template may be matched to: not the caps, nor at their rims.
  std::vector<char> rim(scan.num_vertices(), 0);
  for (const auto& loop : loops) {
    for (int v : loop) rim[v] = 1;
  }
  std::vector<char> usable(scan.num_triangles(), 0);
  for (int t = 0; t < open_triangles; ++t) {
    const Eigen::Vector3i& f = scan.triangles[t];
    usable[t] = !rim[f[0]] && !rim[f[1]] && !rim[f[2]];
  }
  // The gum line is the longest opening: its plane, normal pointing away from the crown.
  Eigen::Vector3d occlusal = Eigen::Vector3d::Zero(), opening_point = Eigen::Vector3d::Zero();
  double opening_lowest = 0;
  if (!loops.empty()) {
    auto perimeter = [&](const std::vector<int>& l) {
      double s = 0;
      for (size_t i = 0; i < l.size(); ++i) {
        s += (scan.positions[l[i]] - scan.positions[l[(i + 1) % l.size()]]).norm();
      }
      return s;
    };
    const std::vector<int>& gum = *std::max_element(
        loops.begin(), loops.end(),
        [&](const auto& a, const auto& b) { return perimeter(a) < perimeter(b); });
    Eigen::Vector3d newell = Eigen::Vector3d::Zero();
    for (size_t i = 0; i < gum.size(); ++i) {
      const Eigen::Vector3d& a = scan.positions[gum[i]];
      opening_point += a;
      newell += a.cross(scan.positions[gum[(i + 1) % gum.size()]]);
    }
    opening_point /= double(gum.size());
    Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
    for (const Eigen::Vector3d& p : scan.positions) centroid += p;
    centroid /= scan.num_vertices();
    Eigen::Vector3d normal = newell.normalized();
    if (normal.dot(centroid - opening_point) > 0) normal = -normal;
    occlusal = -normal;
    // Other openings (holes in a scan's crown) are closed by their fans and left to the push.
    opening_lowest = std::numeric_limits<double>::infinity();
    for (int v : gum) opening_lowest = std::min(opening_lowest, normal.dot(scan.positions[v]));
    report.cut_normal = normal;
  }

  const ToothShape shape = MakeTooth(type, options.template_shape);
  std::vector<char> crown(shape.enamel.num_vertices());
  for (int v = 0; v < shape.enamel.num_vertices(); ++v) crown[v] = shape.enamel_axial[v] >= 0;
  if (!AlignTemplate(scan, usable, shape.enamel, crown, occlusal, options.align, &report.alignment,
                     error)) {
    *error = scan_path + ": aligning the " + ToothTypeName(type) + " template: " + *error;
    return false;
  }
  const TemplateAlignment& a = report.alignment;
  report.frame.origin = a.Apply(Eigen::Vector3d::Zero());
  report.frame.axial = a.rotation * -Eigen::Vector3d::UnitY();
  report.frame.mesial = a.rotation * Eigen::Vector3d::UnitX();
  report.frame.buccal = report.frame.axial.cross(report.frame.mesial);

  // The template's dentin in the scan, cut off below the opening (its lowest point, less the
  // clearance and the push's margin, so the closing caps keep their distance too).
  TriangleMesh dentin = shape.dentin;
  dentin.uvs.clear();
  for (Eigen::Vector3d& p : dentin.positions) p = a.Apply(p);
  report.template_dentin_triangles = dentin.num_triangles();
  const double target = po.clearance_mm * (1 + po.push_margin);
  if (!loops.empty()) {
    report.cut_offset = opening_lowest - target;
    TriangleMesh cut;
    if (!CutBelowPlane(dentin, report.cut_normal, report.cut_offset, &cut, error)) {
      *error = scan_path + ": cutting the template's dentin at the opening: " + *error;
      return false;
    }
    dentin = std::move(cut);
  }
  report.cut_dentin_triangles = dentin.num_triangles();
  // InsetDentin looks only near the surface: dentin the alignment left farther outside is
  // first pulled onto the inner side.
  {
    const SurfaceDistance distance(scan, 0.5);
    Eigen::Vector3d lo, hi;
    Bounds(scan, &lo, &hi);
    const double max_radius = (hi - lo).norm();
    int worst = -1;
    for (int v = 0; v < dentin.num_vertices(); ++v) {
      const SurfacePoint q = Nearest(distance, dentin.positions[v], max_radius);
      if (!q.found || q.inside || q.distance <= 2 * target) continue;
      ++report.dentin_vertices_outside;
      if (q.distance > report.dentin_max_outside_mm) {
        report.dentin_max_outside_mm = q.distance;
        worst = v;
      }
      dentin.positions[v] = q.closest - target * q.pseudo_normal;
    }
    if (report.dentin_max_outside_mm > kMaxPullInMm) {
      *error = scan_path + ": the aligned " + ToothTypeName(type) + " template's dentin lies " +
               FormatNumber(report.dentin_max_outside_mm) + " mm outside the scan at " +
               FormatPoint(dentin.positions[worst]) + " (" +
               std::to_string(report.dentin_vertices_outside) +
               " vertices outside): is it a scan of a crown of this type, open at the gum line?";
      return false;
    }
  }
  tooth->outer = scan;
  if (!InsetDentin(scan, dentin, po, &tooth->core, &tooth->inset, error)) {
    *error = scan_path + ": the template's dentin in the scan: " + *error + " (the " +
             ToothTypeName(type) + " template fits the scan to an RMS of " +
             FormatNumber(a.rms_mm) + " mm: is --tooth_type right?)";
    return false;
  }
  tooth->inset.enamel_triangles = scan.num_triangles();
  tooth->inset.dentin_triangles = dentin.num_triangles();
  tooth->inset.dentin_filled_volume_mm3 = SignedVolume(dentin);
  tooth->inset.dentin_solid_volume_mm3 = SignedVolume(dentin);
  return true;
}

}  // namespace ivory
