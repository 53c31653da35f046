#include "prepare/dentin_modes.h"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "prepare/surface_distance.h"

namespace ivory {
namespace {

// Enamel thinner than this over the dentin is not crown (for the frame's crown side).
constexpr double kCrownEnamelMm = 0.2;
// Distances beyond this are not needed (the room a mode may use is far less).
constexpr double kSearchMm = 3.0;

double SmoothStep(double x) {
  x = std::clamp(x, 0.0, 1.0);
  return x * x * (3 - 2 * x);
}

std::vector<double> DistancesTo(const TriangleMesh& surface, const TriangleMesh& points) {
  const SurfaceDistance distance(surface, kSearchMm);
  std::vector<double> d(points.num_vertices());
  for (int v = 0; v < points.num_vertices(); ++v) {
    const SurfacePoint q = distance.Query(points.positions[v], kSearchMm);
    d[v] = q.found ? q.distance : kSearchMm;
  }
  return d;
}

}  // namespace

ToothFrame CanonicalToothFrame(const TriangleMesh& outer, const TriangleMesh& core,
                               bool crown_wider_mesiodistally) {
  ToothFrame frame;
  // Area-weighted moments of the outer surface's triangles.
  double area = 0;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  Eigen::Matrix3d second = Eigen::Matrix3d::Zero();
  for (const Eigen::Vector3i& t : outer.triangles) {
    const Eigen::Vector3d& a = outer.positions[t[0]];
    const Eigen::Vector3d& b = outer.positions[t[1]];
    const Eigen::Vector3d& c = outer.positions[t[2]];
    const double w = 0.5 * (b - a).cross(c - a).norm();
    const Eigen::Vector3d g = (a + b + c) / 3;
    area += w;
    mean += w * g;
    second += w * g * g.transpose();
  }
  mean /= area;
  const Eigen::Matrix3d covariance = second / area - mean * mean.transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(covariance);
  frame.origin = mean;
  Eigen::Vector3d axial = eig.eigenvectors().col(2);  // largest eigenvalue
  // The crown is where the enamel is thick over the dentin.
  const std::vector<double> thickness = DistancesTo(core, outer);
  double crown_side = 0;
  std::vector<Eigen::Vector3d> crown;
  for (int v = 0; v < outer.num_vertices(); ++v) {
    if (thickness[v] > kCrownEnamelMm) {
      crown_side += (outer.positions[v] - mean).dot(axial);
      crown.push_back(outer.positions[v]);
    }
  }
  if (crown_side < 0) axial = -axial;
  frame.axial = axial;
  // The crown's cross-section: its larger principal direction perpendicular to the axis.
  const Eigen::Vector3d u = eig.eigenvectors().col(1), w = axial.cross(u).normalized();
  Eigen::Vector3d wider = u;
  if (crown.size() >= 3) {
    Eigen::Vector2d m = Eigen::Vector2d::Zero();
    Eigen::Matrix2d s = Eigen::Matrix2d::Zero();
    for (const Eigen::Vector3d& p : crown) {
      const Eigen::Vector2d q((p - mean).dot(u), (p - mean).dot(w));
      m += q;
      s += q * q.transpose();
    }
    m /= double(crown.size());
    s = s / double(crown.size()) - m * m.transpose();
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> e2(s);
    const Eigen::Vector2d major = e2.eigenvectors().col(1);
    wider = (major.x() * u + major.y() * w).normalized();
  }
  frame.mesial = crown_wider_mesiodistally ? wider : axial.cross(wider).normalized();
  frame.buccal = axial.cross(frame.mesial).normalized();
  return frame;
}

bool MakeDentinModes(const TriangleMesh& outer, const TriangleMesh& core,
                     const DentinModeOptions& options, std::array<TriangleMesh, 3>* modes,
                     ModeReport* report, std::string* error, const ToothFrame* given_frame) {
  const ToothFrame frame =
      given_frame != nullptr ? *given_frame
                             : CanonicalToothFrame(outer, core, options.crown_wider_mesiodistally);
  const int n = core.num_vertices();
  const std::vector<double> thickness = DistancesTo(outer, core);
  std::vector<double> axial(n);
  double cervical = -1e300, tip = -1e300;
  for (int v = 0; v < n; ++v) {
    axial[v] = (core.positions[v] - frame.origin).dot(frame.axial);
    tip = std::max(tip, axial[v]);
    // The dentin that was at the outer surface (bare root, cervical rim) is not crown.
    if (thickness[v] < 2.5 * options.clearance_mm) cervical = std::max(cervical, axial[v]);
  }
  if (cervical < -1e299) cervical = *std::min_element(axial.begin(), axial.end());
  const double crown = tip - cervical;
  if (!(crown > 0)) {
    *error = "the dentin has no crown: no part of it is covered by enamel";
    return false;
  }
  // Per vertex: the bump of the buccal and proximal modes, the occlusal ramp, the mesial
  // coordinate relative to the crown's middle.
  std::vector<double> bump(n), ramp(n), mesial(n);
  double mean_mesial = 0, crown_vertices = 0;
  for (int v = 0; v < n; ++v) {
    bump[v] = SmoothStep((axial[v] - cervical) / (options.crown_ramp * crown));
    ramp[v] = SmoothStep((axial[v] - cervical - 0.3 * crown) / (0.7 * crown));
    mesial[v] = (core.positions[v] - frame.origin).dot(frame.mesial);
    if (bump[v] > 0) {
      mean_mesial += mesial[v];
      ++crown_vertices;
    }
  }
  mean_mesial /= std::max(crown_vertices, 1.0);
  double half_width = 0;
  for (int v = 0; v < n; ++v) {
    if (bump[v] > 0) half_width = std::max(half_width, std::abs(mesial[v] - mean_mesial));
  }
  std::vector<std::array<Eigen::Vector3d, 3>> field(n);
  const double d = options.distance_mm;
  for (int v = 0; v < n; ++v) {
    field[v][0] = d * bump[v] * frame.buccal;
    field[v][1] = d * bump[v] *
                  std::clamp((mesial[v] - mean_mesial) / std::max(half_width, 1e-12), -1.0, 1.0) *
                  frame.mesial;
    field[v][2] = d * ramp[v] * frame.axial;
  }
  // Weight 1 moves the crown by d exactly: each field's largest displacement.
  for (int k = 0; k < 3; ++k) {
    double largest = 0;
    for (int v = 0; v < n; ++v) largest = std::max(largest, field[v][k].norm());
    if (!(largest > 0)) {
      *error = "mode " + std::to_string(k) + " moves nothing (the crown has no extent)";
      return false;
    }
    for (int v = 0; v < n; ++v) field[v][k] *= d / largest;
  }
  std::vector<std::vector<int>> nbrs(n);
  for (const Eigen::Vector3i& t : core.triangles) {
    for (int k = 0; k < 3; ++k) nbrs[t[k]].push_back(t[(k + 1) % 3]);
  }

  double room_fraction = options.room_fraction;
  for (int attempt = 0; attempt < 5; ++attempt, room_fraction *= 0.6) {
    // The three directions are orthogonal, so over the weight box a vertex moves at most
    // bound * |(|f0|, |f1|, |f2|)|: limit that to a fraction of the enamel over it.
    std::vector<double> limit(n, 1.0);
    for (int v = 0; v < n; ++v) {
      const double need =
          options.weight_bound * std::sqrt(field[v][0].squaredNorm() + field[v][1].squaredNorm() +
                                           field[v][2].squaredNorm());
      const double room = room_fraction * (thickness[v] - options.clearance_mm);
      if (need > 0) limit[v] = std::clamp(room / need, 0.0, 1.0);
    }
    // Smoothing that only lowers the limit, so it stays within the room.
    for (int pass = 0; pass < 10; ++pass) {
      std::vector<double> next = limit;
      for (int v = 0; v < n; ++v) {
        if (nbrs[v].empty()) continue;
        double mean = 0;
        for (int u : nbrs[v]) mean += limit[u];
        next[v] = std::min(limit[v], 0.5 * limit[v] + 0.5 * mean / double(nbrs[v].size()));
      }
      limit.swap(next);
    }
    for (int k = 0; k < 3; ++k) {
      (*modes)[k] = core;
      report->max_displacement_mm[k] = 0;
      for (int v = 0; v < n; ++v) {
        const Eigen::Vector3d delta = limit[v] * field[v][k];
        (*modes)[k].positions[v] += delta;
        report->max_displacement_mm[k] = std::max(report->max_displacement_mm[k], delta.norm());
      }
    }
    // The validator's nesting test at the corners and face centres of the box.
    std::vector<Eigen::Vector3d> weights;
    for (int corner = 0; corner < 8; ++corner) {
      weights.emplace_back(corner & 1 ? 1 : -1, corner & 2 ? 1 : -1, corner & 4 ? 1 : -1);
    }
    for (int k = 0; k < 3; ++k) {
      weights.push_back(Eigen::Vector3d::Unit(k));
      weights.push_back(-Eigen::Vector3d::Unit(k));
    }
    bool admissible = true;
    std::string why;
    report->admissibility_checks = 0;
    for (const Eigen::Vector3d& c : weights) {
      TriangleMesh deformed = core;
      for (int v = 0; v < n; ++v) {
        for (int k = 0; k < 3; ++k) {
          deformed.positions[v] +=
              options.weight_bound * c[k] * ((*modes)[k].positions[v] - core.positions[v]);
        }
      }
      if (!IsNestedInside(deformed, outer, &why)) {
        admissible = false;
        char buf[96];
        std::snprintf(buf, sizeof buf, "weights (%g, %g, %g): ", options.weight_bound * c[0],
                      options.weight_bound * c[1], options.weight_bound * c[2]);
        why = buf + why;
        break;
      }
      ++report->admissibility_checks;
    }
    if (admissible) {
      report->frame = frame;
      report->distance_mm = d;
      report->weight_bound = options.weight_bound;
      report->cervical_axial_mm = cervical;
      report->tip_axial_mm = tip;
      return true;
    }
    *error = "no admissible modes: the dentin leaves the enamel at " + why;
  }
  return false;
}

}  // namespace ivory
