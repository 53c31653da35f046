#include "prepare/tooth_from_solids.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <map>
#include <unordered_map>

#include "prepare/surface_distance.h"

namespace ivory {
namespace {

// Welds points closer than `tolerance` (the first occurrence is kept) through a hash grid of
// cells of that size; returns the index of each input point in *unique.
std::vector<int> WeldPoints(const std::vector<Eigen::Vector3d>& points, double tolerance,
                            std::vector<Eigen::Vector3d>* unique) {
  struct CellHash {
    size_t operator()(const std::array<int64_t, 3>& c) const {
      uint64_t h = 0x9e3779b97f4a7c15ull;
      for (int64_t x : c) h = (h ^ uint64_t(x)) * 0xff51afd7ed558ccdull;
      return size_t(h ^ (h >> 31));
    }
  };
  std::unordered_map<std::array<int64_t, 3>, std::vector<int>, CellHash> grid;
  const double cell = std::max(tolerance, 1e-12);
  std::vector<int> index(points.size());
  unique->clear();
  for (size_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector3d& p = points[i];
    const std::array<int64_t, 3> c = {int64_t(std::floor(p.x() / cell)),
                                      int64_t(std::floor(p.y() / cell)),
                                      int64_t(std::floor(p.z() / cell))};
    int found = -1;
    for (int dz = -1; dz <= 1 && found < 0; ++dz) {
      for (int dy = -1; dy <= 1 && found < 0; ++dy) {
        for (int dx = -1; dx <= 1 && found < 0; ++dx) {
          auto it = grid.find({c[0] + dx, c[1] + dy, c[2] + dz});
          if (it == grid.end()) continue;
          for (int u : it->second) {
            if (((*unique)[u] - p).norm() <= tolerance) {
              found = u;
              break;
            }
          }
        }
      }
    }
    if (found < 0) {
      found = int(unique->size());
      unique->push_back(p);
      grid[c].push_back(found);
    }
    index[i] = found;
  }
  return index;
}

std::vector<std::vector<int>> VertexNeighbours(const TriangleMesh& mesh) {
  std::vector<std::vector<int>> nbrs(mesh.num_vertices());
  for (const Eigen::Vector3i& t : mesh.triangles) {
    for (int k = 0; k < 3; ++k) {
      nbrs[t[k]].push_back(t[(k + 1) % 3]);
      nbrs[t[k]].push_back(t[(k + 2) % 3]);
    }
  }
  for (auto& n : nbrs) {
    std::sort(n.begin(), n.end());
    n.erase(std::unique(n.begin(), n.end()), n.end());
  }
  return nbrs;
}

double Area(const TriangleMesh& mesh, int t) {
  const Eigen::Vector3i& f = mesh.triangles[t];
  return 0.5 * (mesh.positions[f[1]] - mesh.positions[f[0]])
                   .cross(mesh.positions[f[2]] - mesh.positions[f[0]])
                   .norm();
}

bool LoadSolid(const std::string& path, const PrepareOptions& options, TriangleMesh* mesh,
               std::string* error) {
  if (!LoadMesh(path, mesh, error)) return false;
  for (Eigen::Vector3d& p : mesh->positions) p *= options.scale;
  mesh->uvs.clear();  // the outputs carry no UVs: welding is by position only
  *error = CheckSolid(path, *mesh, options.check);
  return error->empty();
}

}  // namespace

bool OuterSurfaceOfUnion(const TriangleMesh& enamel, const TriangleMesh& dentin,
                         double weld_tolerance, TriangleMesh* outer, int* junction_pairs,
                         std::string* error) {
  std::vector<Eigen::Vector3d> points = enamel.positions;
  points.insert(points.end(), dentin.positions.begin(), dentin.positions.end());
  TriangleMesh all;
  const std::vector<int> index = WeldPoints(points, weld_tolerance, &all.positions);
  const int offset = enamel.num_vertices();
  for (const Eigen::Vector3i& t : enamel.triangles) {
    all.triangles.emplace_back(index[t[0]], index[t[1]], index[t[2]]);
  }
  for (const Eigen::Vector3i& t : dentin.triangles) {
    all.triangles.emplace_back(index[offset + t[0]], index[offset + t[1]], index[offset + t[2]]);
  }
  // Faces by their vertex set; a junction face appears once in each solid, reversed.
  std::map<std::array<int, 3>, std::vector<int>> by_vertices;
  int degenerate = 0;
  for (int t = 0; t < all.num_triangles(); ++t) {
    const Eigen::Vector3i& f = all.triangles[t];
    if (f[0] == f[1] || f[1] == f[2] || f[2] == f[0]) {
      ++degenerate;
      continue;
    }
    std::array<int, 3> key = {f[0], f[1], f[2]};
    std::sort(key.begin(), key.end());
    by_vertices[key].push_back(t);
  }
  if (degenerate > 0) {
    *error = std::to_string(degenerate) + " triangles collapse when vertices closer than " +
             FormatNumber(weld_tolerance) + " mm are welded (lower --weld_tolerance)";
    return false;
  }
  auto same_cycle = [&](int s, int t) {  // s traverses t's vertices in the same cyclic order
    const Eigen::Vector3i& a = all.triangles[s];
    const Eigen::Vector3i& b = all.triangles[t];
    for (int r = 0; r < 3; ++r) {
      if (a[0] == b[r] && a[1] == b[(r + 1) % 3] && a[2] == b[(r + 2) % 3]) return true;
    }
    return false;
  };
  std::vector<char> keep(all.num_triangles(), 1);
  *junction_pairs = 0;
  for (const auto& [key, faces] : by_vertices) {
    if (faces.size() == 2 && !same_cycle(faces[0], faces[1])) {
      keep[faces[0]] = keep[faces[1]] = 0;
      ++*junction_pairs;
    } else if (faces.size() > 1) {
      *error = std::to_string(faces.size()) + " triangles of the two solids lie on the vertices " +
               FormatPoint(all.positions[key[0]]) + ", " + FormatPoint(all.positions[key[1]]) +
               ", " + FormatPoint(all.positions[key[2]]) +
               " with the same orientation: the solids overlap instead of meeting at a junction";
      return false;
    }
  }
  TriangleMesh boundary;
  boundary.positions = all.positions;
  for (int t = 0; t < all.num_triangles(); ++t) {
    if (keep[t]) boundary.triangles.push_back(all.triangles[t]);
  }
  *outer = CompactVertices(boundary);
  const EdgeCounts edges = CountBadEdges(*outer);
  if (*junction_pairs == 0) {
    *error = "the enamel and dentin solids share no face (no coincident vertices within " +
             FormatNumber(weld_tolerance) +
             " mm): they must meet at the dentin-enamel junction with the same vertices";
    return false;
  }
  if (edges.open + edges.non_manifold + edges.misoriented > 0) {
    *error = "the boundary of enamel ∪ dentin is not closed after removing " +
             std::to_string(*junction_pairs) +
             " junction face pairs: " + std::to_string(edges.open) + " open, " +
             std::to_string(edges.non_manifold) + " non-manifold, " +
             std::to_string(edges.misoriented) +
             " misoriented edges (the junction's vertices do not coincide everywhere)";
    return false;
  }
  // Where only part of the junction coincides, the rest of it stays as a pocket joined to
  // the outer surface at single vertices.
  const int pinched = CountNonManifoldVertices(*outer);
  if (pinched > 0) {
    *error = "the boundary of enamel ∪ dentin touches itself at " + std::to_string(pinched) +
             " vertices after removing " + std::to_string(*junction_pairs) +
             " junction face pairs: part of the junction's vertices do not coincide (or the "
             "solids leave a gap there)";
    return false;
  }
  // Where the junction does not coincide, its two sides stay: a void between the solids.
  const size_t shells = ConnectedShells(*outer).size();
  if (shells > 1) {
    *error = "the boundary of enamel ∪ dentin has " + std::to_string(shells) +
             " separate shells after removing " + std::to_string(*junction_pairs) +
             " junction face pairs: part of the junction's vertices do not coincide (or the "
             "solids leave a void between them)";
    return false;
  }
  const double volume = SignedVolume(*outer);
  if (!(volume > 0)) {
    *error = "the boundary of enamel ∪ dentin has signed volume " + FormatNumber(volume) +
             " (not outward)";
    return false;
  }
  return true;
}

namespace {

// Pushes the vertices of `mesh` closer than the clearance to the outer surface (or outside it)
// inward until the clearance holds at every vertex; *disp = the displacements, *s0 and *s the
// signed distances (positive inside) before and after.
bool PushInward(const SurfaceDistance& surface, const TriangleMesh& mesh,
                const PrepareOptions& options, std::vector<Eigen::Vector3d>* disp_out,
                std::vector<double>* s0_out, std::vector<double>* s_out, int* iterations,
                std::string* error) {
  const double clearance = options.clearance_mm;
  const double target = clearance * (1 + options.push_margin);
  const double radius = 3 * target;  // farther vertices are not examined (they need nothing)
  const int n = mesh.num_vertices();
  const std::vector<std::vector<int>> nbrs = VertexNeighbours(mesh);
  const std::vector<Eigen::Vector3d>& p0 = mesh.positions;
  std::vector<Eigen::Vector3d>& disp = *disp_out;
  disp.assign(n, Eigen::Vector3d::Zero());
  std::vector<char> active(n, 0);
  std::vector<double> slope(n, 1.0), last_s(n, 0), last_step(n, 0);
  std::vector<double>& s = *s_out;
  std::vector<SurfacePoint> closest(n);
  auto measure = [&](int v) {  // capped at the search radius
    closest[v] = surface.Query(p0[v] + disp[v], radius);
    const SurfacePoint& q = closest[v];
    return !q.found ? radius : (q.inside ? q.distance : -q.distance);
  };
  // The direction in which the signed distance grows: its central-difference gradient. On the
  // axis of a sharp tip the sideways differences cancel and it points along the axis, where
  // the closest point's normal would push the vertex across to the other side.
  const double h = 0.2 * clearance;
  auto signed_at = [&](const Eigen::Vector3d& p) {
    const SurfacePoint q = surface.Query(p, radius);
    return !q.found ? radius : (q.inside ? q.distance : -q.distance);
  };
  auto inward_gradient = [&](const Eigen::Vector3d& p, const SurfacePoint& nearest) {
    Eigen::Vector3d g;
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d e = h * Eigen::Vector3d::Unit(k);
      g[k] = signed_at(p + e) - signed_at(p - e);
    }
    const double norm = g.norm();
    return norm > 1e-12 ? (g / norm).eval() : surface.InwardDirection(p, nearest, target);
  };
  s.resize(n);
  for (int v = 0; v < n; ++v) s[v] = measure(v);
  *s0_out = s;
  for (int pass = 0;; ++pass, ++*iterations) {
    int too_close = 0, worst = -1;
    for (int v = 0; v < n; ++v) {
      if (s[v] < clearance) {
        ++too_close;
        active[v] = 1;
        if (worst < 0 || s[v] < s[worst]) worst = v;
      }
    }
    if (too_close == 0) return true;
    if (pass >= options.max_iterations) {
      *error = "the clearance of " + FormatNumber(clearance) + " mm cannot be reached: after " +
               std::to_string(pass) + " passes " + std::to_string(too_close) +
               " dentin vertices are still too close, e.g. vertex " + std::to_string(worst) +
               " at " + FormatPoint(p0[worst]) + " (" + FormatNumber(s[worst]) +
               " mm inside); is the dentin thinner than twice the clearance there?";
      return false;
    }
    const bool smoothing = pass < options.smoothing_passes;
    for (int v = 0; v < n; ++v) {
      if (!active[v] || s[v] >= target) {
        last_step[v] = 0;
        continue;
      }
      Eigen::Vector3d dir = surface.InwardDirection(p0[v] + disp[v], closest[v], target);
      if (last_step[v] > 0) {
        slope[v] = std::clamp((s[v] - last_s[v]) / last_step[v], 0.05, 1.0);
      }
      // A step of (target - s) / slope along dir, the slope (how fast the distance grew) from
      // the last step; one that does not increase the distance is halved (near a sharp tip the
      // direction changes from pass to pass and a full step could jump across it). First the
      // nearby triangles' direction, then, where that does not help (at a tip it can point
      // across the axis), the distance's own gradient.
      double taken = 0;
      const Eigen::Vector3d start = disp[v];
      for (int attempt = 0; attempt < 2 && taken == 0; ++attempt) {
        if (attempt == 1) dir = inward_gradient(p0[v] + start, closest[v]);
        double step = std::min((target - s[v]) / slope[v], 4 * target);
        for (int halving = 0; halving <= 8; ++halving, step *= 0.5) {
          disp[v] = start + step * dir;
          if (measure(v) > s[v]) {
            taken = step;
            break;
          }
        }
        if (taken == 0) {
          disp[v] = start;
          measure(v);
        }
      }
      last_s[v] = s[v];
      last_step[v] = smoothing ? 0 : taken;  // smoothing spoils the slope estimate
    }
    if (smoothing) {
      std::vector<Eigen::Vector3d> smoothed = disp;
      for (int v = 0; v < n; ++v) {
        if (!active[v] || nbrs[v].empty()) continue;
        Eigen::Vector3d mean = Eigen::Vector3d::Zero();
        for (int u : nbrs[v]) mean += disp[u];
        smoothed[v] = 0.5 * disp[v] + 0.5 * mean / double(nbrs[v].size());
      }
      disp = smoothed;
    }
    for (int v = 0; v < n; ++v) s[v] = measure(v);
  }
}

// The triangles of `mesh` that displacing its vertices by `disp` turns over.
std::vector<int> FoldedTriangles(const TriangleMesh& mesh,
                                 const std::vector<Eigen::Vector3d>& disp) {
  std::vector<int> folded;
  const auto& p = mesh.positions;
  for (int t = 0; t < mesh.num_triangles(); ++t) {
    const Eigen::Vector3i& f = mesh.triangles[t];
    const Eigen::Vector3d before = (p[f[1]] - p[f[0]]).cross(p[f[2]] - p[f[0]]);
    const Eigen::Vector3d a = p[f[0]] + disp[f[0]], b = p[f[1]] + disp[f[1]],
                          c = p[f[2]] + disp[f[2]];
    if (before.dot((b - a).cross(c - a)) <= 0) folded.push_back(t);
  }
  return folded;
}

// Merges vertex b into a (a keeps its position) when the surface stays a manifold (the link
// condition: a and b have exactly the two vertices opposite their edge as common neighbours).
bool CollapseEdge(TriangleMesh* mesh, int a, int b) {
  std::vector<int> na, nb, opposite;
  for (const Eigen::Vector3i& t : mesh->triangles) {
    const bool has_a = t[0] == a || t[1] == a || t[2] == a;
    const bool has_b = t[0] == b || t[1] == b || t[2] == b;
    for (int k = 0; k < 3; ++k) {
      if (has_a && t[k] != a) na.push_back(t[k]);
      if (has_b && t[k] != b) nb.push_back(t[k]);
      if (has_a && has_b && t[k] != a && t[k] != b) opposite.push_back(t[k]);
    }
  }
  for (auto* v : {&na, &nb, &opposite}) {
    std::sort(v->begin(), v->end());
    v->erase(std::unique(v->begin(), v->end()), v->end());
  }
  std::vector<int> common;
  std::set_intersection(na.begin(), na.end(), nb.begin(), nb.end(), std::back_inserter(common));
  if (opposite.size() != 2 || common != opposite) return false;
  std::vector<Eigen::Vector3i> kept;
  for (Eigen::Vector3i t : mesh->triangles) {
    const bool has_a = t[0] == a || t[1] == a || t[2] == a;
    const bool has_b = t[0] == b || t[1] == b || t[2] == b;
    if (has_a && has_b) continue;
    for (int k = 0; k < 3; ++k) {
      if (t[k] == b) t[k] = a;
    }
    kept.push_back(t);
  }
  mesh->triangles = std::move(kept);
  return true;
}

}  // namespace

bool InsetDentin(const TriangleMesh& outer, const TriangleMesh& dentin,
                 const PrepareOptions& options, TriangleMesh* core, PrepareReport* report,
                 std::string* error) {
  const double clearance = options.clearance_mm;
  const SurfaceDistance surface(outer, 3 * clearance * (1 + options.push_margin));
  // A triangle turned over (a fold) would put dentin in front of dentin. It happens where the
  // mesh is finer than the clearance at a sharp apex: a ring of vertices nearer the axis than
  // the clearance cannot move inward without crossing it. There the mesh is coarsened (the
  // folded triangles' shortest edges collapsed, in the input's positions) and pushed again.
  TriangleMesh work = dentin;
  std::vector<Eigen::Vector3d> disp;
  std::vector<double> s0, s;
  int iterations = 0, merged = 0;
  for (int round = 0;; ++round) {
    if (!PushInward(surface, work, options, &disp, &s0, &s, &iterations, error)) return false;
    const std::vector<int> folded = FoldedTriangles(work, disp);
    if (folded.empty()) break;
    if (round >= options.fold_repair_rounds) {
      const Eigen::Vector3i& f = work.triangles[folded[0]];
      *error = "moving the dentin " + FormatNumber(clearance) + " mm inward turns " +
               std::to_string(folded.size()) + " triangles over, e.g. near " +
               FormatPoint(work.positions[f[0]]) +
               ": the dentin is too thin or too finely folded there for this clearance";
      return false;
    }
    std::vector<int> removed(work.num_vertices(), 0);
    const std::vector<Eigen::Vector3i> triangles = work.triangles;
    // Per folded triangle, the edge the push shrank most (at a tip: from the tip to a ring
    // vertex that had to cross the axis) is collapsed into its endpoint of higher degree (the
    // tip), which keeps its position.
    std::vector<int> degree(work.num_vertices(), 0);
    for (const Eigen::Vector3i& t : work.triangles) {
      for (int k = 0; k < 3; ++k) ++degree[t[k]];
    }
    for (int t : folded) {
      const Eigen::Vector3i& f = triangles[t];
      if (removed[f[0]] || removed[f[1]] || removed[f[2]]) continue;  // already changed
      int best = -1;
      double smallest = std::numeric_limits<double>::infinity();
      for (int k = 0; k < 3; ++k) {
        const int a = f[k], b = f[(k + 1) % 3];
        const double before = (work.positions[a] - work.positions[b]).norm();
        const double after = (work.positions[a] + disp[a] - work.positions[b] - disp[b]).norm();
        if (before > 0 && after / before < smallest) {
          smallest = after / before;
          best = k;
        }
      }
      if (best < 0) continue;
      int keep = f[best], drop = f[(best + 1) % 3];
      if (degree[drop] > degree[keep]) std::swap(keep, drop);
      if (CollapseEdge(&work, keep, drop)) {
        removed[drop] = 1;
        ++merged;
      }
    }
    work = CompactVertices(work);
  }
  if (work.num_vertices() != dentin.num_vertices()) work.uvs.clear();

  *core = work;
  const int n = work.num_vertices();
  for (int v = 0; v < n; ++v) core->positions[v] = work.positions[v] + disp[v];
  if (!IsClosedAndConsistentlyOriented(*core, error)) {
    *error = "the dentin core is no longer closed after coarsening its folds: " + *error;
    return false;
  }
  const auto crossings = FindSelfIntersections(*core, 1);
  if (!crossings.empty()) {
    *error = "moving the dentin " + FormatNumber(clearance) +
             " mm inward makes it cross itself near " +
             FormatPoint(core->positions[core->triangles[crossings[0].first][0]]) +
             " (the dentin is thinner than twice the clearance there)";
    return false;
  }

  for (int t = 0; t < dentin.num_triangles(); ++t) report->dentin_area_mm2 += Area(dentin, t);
  std::vector<double> vertex_area(n, 0);
  for (int t = 0; t < work.num_triangles(); ++t) {
    for (int k = 0; k < 3; ++k) vertex_area[work.triangles[t][k]] += Area(work, t) / 3;
  }
  report->vertices_merged = merged;
  report->dentin_vertices = n;
  report->vertices_moved = 0;
  report->max_displacement_mm = 0;
  double sum = 0;
  report->min_thickness_before_mm = *std::min_element(s0.begin(), s0.end());
  report->min_thickness_after_mm = *std::min_element(s.begin(), s.end());
  report->max_thickness_increase_mm = 0;
  for (int v = 0; v < n; ++v) {
    const double d = disp[v].norm();
    if (d == 0) continue;
    ++report->vertices_moved;
    report->moved_area_mm2 += vertex_area[v];
    report->max_displacement_mm = std::max(report->max_displacement_mm, d);
    report->max_thickness_increase_mm = std::max(report->max_thickness_increase_mm, s[v] - s0[v]);
    sum += d;
  }
  report->mean_displacement_mm = report->vertices_moved ? sum / report->vertices_moved : 0;
  report->iterations = iterations;
  report->dentin_core_volume_mm3 = SignedVolume(*core);
  return true;
}

bool PrepareToothFromSolids(const std::string& enamel_path, const std::string& dentin_path,
                            const std::string& pulp_path, const PrepareOptions& options,
                            PreparedTooth* tooth, std::string* error) {
  if (!(options.clearance_mm > 0)) {
    *error = "--clearance=" + FormatNumber(options.clearance_mm) + ": must be > 0 mm";
    return false;
  }
  if (!(options.scale > 0) || !std::isfinite(options.scale)) {
    *error = "--scale=" + FormatNumber(options.scale) + ": must be a positive number";
    return false;
  }
  TriangleMesh enamel, dentin_solid;
  if (!LoadSolid(enamel_path, options, &enamel, error) ||
      !LoadSolid(dentin_path, options, &dentin_solid, error)) {
    return false;
  }
  PrepareReport& report = tooth->report;
  report = PrepareReport();
  report.enamel_triangles = enamel.num_triangles();
  report.dentin_triangles = dentin_solid.num_triangles();
  report.dentin_solid_volume_mm3 = SignedVolume(dentin_solid);

  // The outer shell is the one of largest volume; inward-facing shells are pulp cavities.
  std::vector<TriangleMesh> shells = ConnectedShells(dentin_solid);
  std::sort(shells.begin(), shells.end(), [](const TriangleMesh& a, const TriangleMesh& b) {
    return SignedVolume(a) > SignedVolume(b);
  });
  for (size_t i = 1; i < shells.size(); ++i) {
    const double v = SignedVolume(shells[i]);
    if (v > 0) {
      *error = dentin_path + ": " + std::to_string(shells.size()) + " separate pieces: shell " +
               std::to_string(i) + " (" + FormatNumber(v) +
               " mm^3) is a second solid, not a cavity; give one dentin per file";
      return false;
    }
    ++report.dentin_inner_shells;
    report.pulp_volume_mm3 += -v;
  }
  const TriangleMesh& dentin = shells[0];
  report.dentin_filled_volume_mm3 = SignedVolume(dentin);
  // Euler characteristic V - E + F = 2 - 2 genus of the closed outer shell (E = 3F / 2).
  report.dentin_genus =
      (2 - (dentin.num_vertices() - dentin.num_triangles() * 3 / 2 + dentin.num_triangles())) / 2;

  if (!pulp_path.empty()) {
    TriangleMesh pulp;
    if (!LoadSolid(pulp_path, options, &pulp, error)) return false;
    // The pulp must be in the dentin: tested on a sample of its vertices (winding number).
    const int step = std::max(1, pulp.num_vertices() / 200);
    for (int v = 0; v < pulp.num_vertices(); v += step) {
      if (!IsInside(dentin, pulp.positions[v])) {
        *error = pulp_path + ": vertex " + std::to_string(v) + " at " +
                 FormatPoint(pulp.positions[v]) + " is outside the dentin solid " + dentin_path +
                 " (is it the pulp of this tooth?)";
        return false;
      }
    }
    if (report.dentin_inner_shells == 0) report.pulp_volume_mm3 = SignedVolume(pulp);
  }

  if (!OuterSurfaceOfUnion(enamel, dentin, options.weld_tolerance_mm, &tooth->outer,
                           &report.junction_face_pairs, error)) {
    *error = enamel_path + " and " + dentin_path + ": " + *error;
    return false;
  }
  if (!InsetDentin(tooth->outer, dentin, options, &tooth->core, &report, error)) {
    *error = dentin_path + ": " + *error;
    return false;
  }
  return true;
}

}  // namespace ivory
