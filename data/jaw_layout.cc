#include "data/jaw_layout.h"

#include <algorithm>
#include <cassert>
#include <cmath>

namespace ivory {
namespace {

// Arc length of the parabola z = -x^2 / (2 r) from 0 to x >= 0.
double ParabolaArc(double x, double r) {
  const double q = x / r;
  return 0.5 * x * std::sqrt(1.0 + q * q) + 0.5 * r * std::asinh(q);
}

double CapFactor(double u) { return u <= 0 ? 1.0 : u >= 1 ? 0.0 : std::sqrt(1.0 - u * u); }

Eigen::Vector2d SuperellipseUnit(double phi, double n) {
  const double c = std::cos(phi), s = std::sin(phi);
  const double e = 2.0 / n;
  return {std::copysign(std::pow(std::abs(c), e), c), std::copysign(std::pow(std::abs(s), e), s)};
}

// Places `shape` (canonical) at arch position sigma, cervical line at height y.
void Place(const DentalArch& arch, double sigma, double y, const ToothShape& canonical,
           PlacedTooth* tooth) {
  tooth->arc = sigma;
  tooth->rotation.col(0) = arch.Tangent(sigma);
  tooth->rotation.col(1) = Eigen::Vector3d::UnitY();
  tooth->rotation.col(2) = arch.Normal(sigma);
  tooth->translation = arch.Point(sigma) + Eigen::Vector3d(0, y, 0);
  tooth->shape = canonical;
  auto apply = [&](TriangleMesh* m) {
    for (Eigen::Vector3d& p : m->positions) p = tooth->rotation * p + tooth->translation;
  };
  apply(&tooth->shape.enamel);
  apply(&tooth->shape.dentin);
  for (TriangleMesh& m : tooth->shape.modes) apply(&m);
}

double MinX(const TriangleMesh& m) {
  double x = 1e300;
  for (const Eigen::Vector3d& p : m.positions) x = std::min(x, p.x());
  return x;
}

}  // namespace

DentalArch::DentalArch(double front_radius) : radius_(front_radius) { assert(radius_ > 0); }

double DentalArch::XAt(double sigma) const {
  // Newton on arc(x) = sigma; ds/dx = sqrt(1 + (x/r)^2) >= 1, arc(x) >= x, so x <= sigma.
  double x = sigma;
  for (int it = 0; it < 50; ++it) {
    const double f = ParabolaArc(x, radius_) - sigma;
    const double q = x / radius_;
    const double step = f / std::sqrt(1.0 + q * q);
    x -= step;
    if (std::abs(step) < 1e-13 * (1.0 + std::abs(sigma))) break;
  }
  return x;
}

Eigen::Vector3d DentalArch::Point(double sigma) const {
  const double x = std::copysign(XAt(std::abs(sigma)), sigma);
  return {x, 0.0, -x * x / (2.0 * radius_)};
}

Eigen::Vector3d DentalArch::Tangent(double sigma) const {
  const double x = std::copysign(XAt(std::abs(sigma)), sigma);
  return Eigen::Vector3d(1.0, 0.0, -x / radius_).normalized();
}

Eigen::Vector3d DentalArch::Normal(double sigma) const {
  // tangent x y: keeps (tangent, y, normal) right-handed, so rotations stay proper.
  const Eigen::Vector3d t = Tangent(sigma);
  return {-t.z(), 0.0, t.x()};
}

bool ToothTypeFromFdi(const std::string& name, ToothType* type) {
  if (name.size() != 2 || (name[0] != '1' && name[0] != '2') || name[1] < '1' || name[1] > '7') {
    return false;
  }
  *type = static_cast<ToothType>(name[1] - '1');
  return true;
}

double CervicalHeight(ToothType type) {
  // Incisal edges and cusp tips near one occlusal level (-10.5 at the centrals, rising a little
  // posteriorly and at the laterals, as in a typical maxillary smile line): y = tip + crown.
  const double tip[] = {-10.5, -9.8, -10.3, -9.8, -9.5, -9.5, -9.2};
  return tip[static_cast<int>(type)] + WheelerDimensions(type).crown_length;
}

JawLayout MakeUpperJaw(const JawOptions& options) {
  const DentalArch arch(options.arch_front_radius);
  const ToothType order[7] = {ToothType::kCentralIncisor, ToothType::kLateralIncisor,
                              ToothType::kCanine,         ToothType::kFirstPremolar,
                              ToothType::kSecondPremolar, ToothType::kFirstMolar,
                              ToothType::kSecondMolar};
  const double gap = options.gap;
  // Vertex-to-triangle separation misses edge-edge proximity by at most a chord sagitta;
  // a small allowance keeps the true clearance at `gap`.
  const double target = gap + 0.01;

  // Left side (quadrant 2, x > 0), mesial to distal.
  std::vector<PlacedTooth> left(7);
  std::vector<ToothShape> canonicals;
  for (int k = 0; k < 7; ++k) canonicals.push_back(MakeTooth(order[k], options.tooth));
  for (int k = 0; k < 7; ++k) {
    const ToothShape& canonical = canonicals[k];
    const double y = CervicalHeight(order[k]);
    PlacedTooth& t = left[k];
    t.name = "2" + std::to_string(k + 1);
    t.type = order[k];
    if (k == 0) {
      // The mirror image (tooth 11) is as far on the other side of x = 0.
      double lo = 0.0, hi = canonical.dimensions.crown_md;
      for (int it = 0; it < 50; ++it) {
        const double mid = 0.5 * (lo + hi);
        Place(arch, mid, y, canonical, &t);
        (MinX(t.shape.enamel) < 0.5 * gap ? lo : hi) = mid;
      }
      Place(arch, hi, y, canonical, &t);
      continue;
    }
    const PlacedTooth& prev = left[k - 1];
    const double cutoff = 2.0 * target;
    auto clear = [&](double sigma) {
      Place(arch, sigma, y, canonical, &t);
      return MeshSeparation(prev.shape.enamel, t.shape.enamel, cutoff) >= target;
    };
    // Walk in from a surely separated spot, then bisect the last step.
    double good = prev.arc +
                  0.5 * (prev.shape.dimensions.crown_md + canonical.dimensions.crown_md) + gap +
                  1.0;
    assert(clear(good));
    double bad = good;
    for (;;) {
      bad = good - 0.3;
      if (!clear(bad)) break;
      good = bad;
    }
    for (int it = 0; it < 10; ++it) {
      const double mid = 0.5 * (good + bad);
      (clear(mid) ? good : bad) = mid;
    }
    Place(arch, good, y, canonical, &t);
  }

  JawLayout jaw;
  // Right side (quadrant 1) mirrors the left: the canonical teeth are symmetric in x, so the
  // proper rotation at -sigma gives exactly the mirrored surfaces.
  for (int k = 0; k < 7; ++k) {
    PlacedTooth t;
    t.name = "1" + std::to_string(k + 1);
    t.type = order[k];
    Place(arch, -left[k].arc, CervicalHeight(order[k]), canonicals[k], &t);
    jaw.teeth.push_back(std::move(t));
  }
  for (PlacedTooth& t : left) jaw.teeth.push_back(std::move(t));

  // Gums: a horseshoe tube swept along the arch, its section (in the plane normal to the
  // arch) a superellipse from below the cervical lines to above the highest apex, closed at
  // both ends beyond the second molars.
  std::vector<std::pair<double, double>> half_width, bottom;
  double top = -1e300;
  std::vector<const PlacedTooth*> by_arc;
  for (const PlacedTooth& t : jaw.teeth) by_arc.push_back(&t);
  std::sort(by_arc.begin(), by_arc.end(),
            [](const PlacedTooth* a, const PlacedTooth* b) { return a->arc < b->arc; });
  for (const PlacedTooth* t : by_arc) {
    const ToothDimensions& d = t->shape.dimensions;
    half_width.emplace_back(t->arc, 0.5 * d.crown_ll + options.gum_margin);
    bottom.emplace_back(t->arc, t->translation.y() - options.gum_cover);
    top = std::max(top, t->translation.y() + d.root_length + options.gum_margin);
  }
  jaw.gum_top = top;
  const MonotoneCubic hn(half_width), ylow(bottom);
  const PlacedTooth& last = *by_arc.back();
  const double end_cap = 3.0;
  const double sigma_end = last.arc + 0.5 * last.shape.dimensions.crown_md + end_cap;
  const int rings = options.gum_rings, segments = options.gum_segments;
  constexpr double kGumExponent = 6.0;  // boxy section with rounded edges
  auto section_point = [&](double sigma, double phi) {
    const double f = CapFactor((std::abs(sigma) - (sigma_end - end_cap)) / end_cap);
    const double yl = ylow(sigma);
    const double yc = 0.5 * (yl + top), hy = 0.5 * (top - yl);
    const Eigen::Vector2d u = SuperellipseUnit(phi, kGumExponent);
    return Eigen::Vector3d(arch.Point(sigma) + arch.Normal(sigma) * (hn(sigma) * f * u.x()) +
                           Eigen::Vector3d(0, yc + hy * f * u.y(), 0));
  };
  std::vector<double> sig(rings);
  for (int i = 0; i < rings; ++i) {
    // Denser near the closed ends, where the caps curve.
    const double s = (i + 1.0) / (rings + 1.0);
    const double h = s - 0.8 * std::sin(2.0 * M_PI * s) / (2.0 * M_PI);
    sig[i] = -sigma_end + 2.0 * sigma_end * h;
  }
  jaw.gums = MakePolarGridMesh(
      rings, segments, section_point(-sigma_end, 0.0), section_point(sigma_end, 0.0),
      [&](int i, int j) { return section_point(sig[i], 2.0 * M_PI * j / segments); });

  // Oral cavity proxy: a dark closed slab behind the whole arch, wide and tall enough to fill
  // the background of the side views.
  Eigen::Vector3d lo, hi;
  Bounds(jaw.gums, &lo, &hi);
  const double back = lo.z() - 15.0;
  jaw.cavity = MakeBox({-120.0, -80.0, back - 5.0}, {120.0, 80.0, back});
  return jaw;
}

}  // namespace ivory
