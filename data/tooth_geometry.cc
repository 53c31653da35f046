#include "data/tooth_geometry.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstdint>
#include <unordered_map>
#include <utility>

namespace ivory {
namespace {

using Knots = std::vector<std::pair<double, double>>;

double SmootherStep(double t) {
  t = std::clamp(t, 0.0, 1.0);
  return t * t * t * (t * (6.0 * t - 15.0) + 10.0);
}

// Superellipse factor (1 - u^p)^(1/p) for u in [0, 1]: 1 at u = 0, 0 at u = 1. p = 2 is an
// elliptic (round) cap, larger p a flatter one with rounded corners, p < 2 a pointed one.
double CapFactor(double u, double p) {
  if (u <= 0.0) return 1.0;
  if (u >= 1.0) return 0.0;
  return std::pow(1.0 - std::pow(u, p), 1.0 / p);
}

// Superellipse point for the angle phi: (sgn cos |cos|^(2/n), sgn sin |sin|^(2/n)).
Eigen::Vector2d SuperellipseUnit(double phi, double n) {
  const double c = std::cos(phi), s = std::sin(phi);
  const double e = 2.0 / n;
  return {std::copysign(std::pow(std::abs(c), e), c), std::copysign(std::pow(std::abs(s), e), s)};
}

// Relative ring density along the tooth: the root, which the gums hide in a jaw, gets fewer
// rings than the crown.
double RingDensity(double a) { return 0.6 + 0.4 * SmootherStep((a + 4.0) / 4.0); }

// A cusp of the occlusal table, in coordinates normalised by the section's half widths at the
// start of the occlusal cap (x / wx, (z - zc) / wz of the labial or lingual half): position,
// relative height (1: the tallest) and Gaussian widths.
struct Cusp {
  double x, z, height, sx, sz;
};

// The outer shape of one tooth type: knots over the axial coordinate a (mm).
struct ToothSpec {
  ToothDimensions dims;
  Knots wx;                   // mesio-distal half width
  Knots labial, lingual;      // z of the labial and lingual outlines (the proximal view)
  Knots n_labial, n_lingual;  // superellipse exponents of the labial and lingual halves (>= 2)
  // Where the section is widest mesio-distally (the contact ridge), as a fraction of the way
  // from the lingual outline (0) to the labial one (1).
  double ridge = 0.5;
  double apex_cap = 2.0;  // elliptic cap at the apex, mm
  // Cap at the incisal edge / occlusal end: its lengths (mm) and superellipse exponents in x
  // and z. A short, flat z cap under a longer x cap is an incisal edge: thin labio-lingually,
  // straight mesio-distally with rounded incisal angles; px < 2 slopes to a cusp tip.
  double top_cap_x = 1.5, top_cap_z = 1.5;
  double top_px = 2.0, top_pz = 2.0;
  // Posterior teeth: cusps on the occlusal table, the fossae and grooves between them carved
  // fossa_depth (mm) deep; the table's rim (the marginal ridges) keeps its height.
  std::vector<Cusp> cusps;
  double cusp_ring = 0.5;  // normalised distance of the cusp tips from the table's centre
  double fossa_depth = 0.0;
  Knots gap_x, gap_z;             // enamel thickness: half-width reductions of the dentin
  double dentin_apex_gap = 0.35;  // dentin pole below the enamel apex, mm
  double dentin_apex_cap = 1.2;
  double dentin_top_cap = 1.4;
};

// The knots {a, -v} of knots {a, v} (a lingual outline mirroring a labial one).
Knots Negated(Knots knots) {
  for (auto& p : knots) p.second = -p.second;
  return knots;
}

ToothSpec Spec(ToothType type) {
  ToothSpec s;
  s.dims = WheelerDimensions(type);
  const double C = s.dims.crown_length, R = s.dims.root_length;
  // Enamel is thin at the cervical line and thickens toward the incisal/occlusal end; on the
  // root the dentin reaches almost to the surface (cementum is not modelled).
  switch (type) {
    case ToothType::kCentralIncisor:
      // Labial view: narrowest at the cervical line, widest at the contact areas in the incisal
      // third. Proximal view: a wedge; the labial outline convex from its cervical height of
      // contour to the edge, the lingual one bulging at the cingulum and then concave (the
      // lingual fossa) up to a thin incisal edge just labial of the root axis.
      s.wx = {{-R, 1.1},  {-8, 2.2},  {-3, 3.1},   {-0.8, 3.42}, {0, 3.5},
              {1.5, 3.7}, {4.5, 4.0}, {8.3, 4.25}, {C, 4.05}};
      s.labial = {{-R, 1.0}, {-8, 2.0}, {-3, 2.75}, {0, 3.0}, {1.4, 3.5},
                  {4, 3.3},  {7, 2.6},  {9.5, 1.6}, {C, 1.2}};
      s.lingual = {{-R, -1.0},  {-8, -2.0},  {-3, -2.75}, {0, -3.0},   {1.2, -3.45},
                   {2.6, -3.0}, {4.6, -1.6}, {7, -0.4},   {9.5, 0.25}, {C, 0.5}};
      s.n_labial = {{-R, 2.0}, {0, 2.1}, {3, 2.3}, {C, 2.5}};
      s.n_lingual = {{-R, 2.0}, {0, 2.0}, {C, 2.3}};
      s.ridge = 0.55;
      s.top_cap_x = 1.0, s.top_px = 3.5;
      s.top_cap_z = 0.45, s.top_pz = 2.0;
      s.gap_x = {{-1, 0.15}, {0, 0.35}, {1.5, 0.6}, {4, 0.9}, {7, 1.0}, {8.7, 0.9}};
      s.gap_z = {{-1, 0.15}, {0, 0.35}, {1.5, 0.5}, {4, 0.7}, {6.5, 0.6}, {8.7, 0.45}};
      break;
    case ToothType::kLateralIncisor:
      s.wx = {{-R, 0.8},   {-8, 1.65}, {-3, 2.2}, {-0.8, 2.44}, {0, 2.5},
              {1.3, 2.68}, {4, 3.0},   {7, 3.25}, {C, 3.0}};
      s.labial = {{-R, 0.85}, {-8, 1.65}, {-3, 2.3}, {0, 2.5}, {1.2, 3.0},
                  {3.5, 2.8}, {6, 2.2},   {8, 1.45}, {C, 1.1}};
      s.lingual = {{-R, -0.85},  {-8, -1.65}, {-3, -2.3}, {0, -2.5}, {1.0, -2.95},
                   {2.3, -2.55}, {4, -1.4},   {6, -0.35}, {8, 0.25}, {C, 0.45}};
      s.n_labial = {{-R, 2.0}, {0, 2.2}, {3, 2.6}, {C, 2.8}};
      s.n_lingual = {{-R, 2.0}, {0, 2.0}, {C, 2.3}};
      s.ridge = 0.55;
      // The lateral's incisal angles are rounder than the central's.
      s.top_cap_x = 1.4, s.top_px = 2.5;
      s.top_cap_z = 0.45, s.top_pz = 2.0;
      s.gap_x = {{-1, 0.15}, {0, 0.35}, {1.3, 0.55}, {3.5, 0.85}, {6, 0.9}, {7.3, 0.8}};
      s.gap_z = {{-1, 0.15}, {0, 0.35}, {1.3, 0.45}, {3.5, 0.65}, {5.5, 0.55}, {7.3, 0.42}};
      break;
    case ToothType::kCanine:
      s.wx = {{-R, 1.0}, {-10, 2.0}, {-4, 2.6},   {-0.8, 2.7},
              {0, 2.75}, {3, 3.3},   {6.3, 3.75}, {C, 3.5}};
      s.labial = {{-R, 1.1},  {-10, 2.4}, {-4, 3.3},  {0, 3.5},
                  {2.5, 4.0}, {6, 3.5},   {8.5, 2.6}, {C, 1.9}};
      s.lingual = {{-R, -1.1},  {-10, -2.4}, {-4, -3.3},  {0, -3.5}, {2.0, -4.0},
                   {3.8, -3.0}, {6, -1.6},   {8.5, -0.7}, {C, -0.3}};
      s.n_labial = {{-R, 2.0}, {0, 2.1}, {3, 2.3}, {C, 2.3}};
      s.n_lingual = {{-R, 2.0}, {0, 2.0}, {C, 2.1}};
      s.ridge = 0.5;
      // A cusp tip: nearly straight cusp ridges (px close to 1) sloping from the contact areas
      // to the tip, which is rounded labio-lingually.
      s.top_cap_x = 2.6, s.top_px = 1.1;
      s.top_cap_z = 1.6, s.top_pz = 2.0;
      s.gap_x = {{-1, 0.15}, {0, 0.35}, {1.5, 0.6}, {4, 0.9}, {7.7, 0.9}};
      s.gap_z = {{-1, 0.15}, {0, 0.35}, {1.5, 0.55}, {4, 0.9}, {7.7, 0.9}};
      s.dentin_top_cap = 2.5;
      break;
    case ToothType::kFirstPremolar:
    case ToothType::kSecondPremolar: {
      const double k = s.dims.crown_md / 7.0;  // second premolar: slightly narrower
      s.wx = {{-R, 1.0}, {-8, 1.9}, {-3, 2.4}, {0, 2.5}, {3, 3.15 * k}, {6, 3.5 * k}, {C, 3.2 * k}};
      const Knots wz = {{-R, 1.3}, {-8, 2.9}, {-3, 3.8}, {0, 4.0}, {3, 4.5}, {6, 4.2}, {C, 3.4}};
      s.labial = wz, s.lingual = Negated(wz);
      s.n_labial = s.n_lingual = {{-R, 2.0}, {0, 2.2}, {3, 2.5}, {C, 2.6}};
      // Occlusal table with rounded rims, a buccal and a (shorter) lingual cusp either side of
      // the mesio-distal central groove.
      s.top_cap_x = s.top_cap_z = 2.4, s.top_px = s.top_pz = 2.2;
      const double lingual_cusp = type == ToothType::kFirstPremolar ? 0.8 : 0.95;
      s.cusps = {{0.0, 0.5, 1.0, 0.45, 0.24}, {0.0, -0.5, lingual_cusp, 0.45, 0.24}};
      s.fossa_depth = 1.4;
      const double top = C - s.dims.incisal_enamel;
      s.gap_x = {{-1, 0.15}, {0, 0.35}, {1.5, 0.6}, {4, 0.95}, {top, 1.0}};
      s.gap_z = {{-1, 0.15}, {0, 0.35}, {1.5, 0.6}, {4, 1.0}, {top, 1.1}};
      s.dentin_top_cap = 1.5;
      break;
    }
    case ToothType::kFirstMolar:
    case ToothType::kSecondMolar: {
      // One thick, short root-shaped base stands in for the three roots.
      const bool first = type == ToothType::kFirstMolar;
      const double hx = s.dims.cervical_md / 2, mx = s.dims.crown_md / 2;
      s.wx = {{-R, first ? 2.2 : 2.0},          {-7, 0.82 * hx}, {-3, 0.96 * hx}, {0, hx},
              {2.5, 0.7 * hx + 0.3 * mx + 0.5}, {4.5, mx},       {C, 0.9 * mx}};
      const Knots wz = {{-R, 2.6}, {-7, 4.0}, {-3, 4.8}, {0, 5.0}, {2.5, 5.5}, {5, 5.3}, {C, 4.6}};
      s.labial = wz, s.lingual = Negated(wz);
      s.n_labial = s.n_lingual = {{-R, 2.4}, {0, 2.6}, {2.5, 3.0}, {C, 3.0}};
      s.apex_cap = 3.0;
      s.top_cap_x = s.top_cap_z = 2.6, s.top_px = s.top_pz = 2.5;
      // Four cusps (mesio- and disto-buccal, mesio- and disto-lingual) around the central
      // fossa, the grooves between them; symmetric in x like the rest of the tooth.
      const double lingual_cusp = first ? 0.9 : 0.8;
      s.cusps = {{0.42, 0.42, 1.0, 0.3, 0.3},
                 {-0.42, 0.42, 1.0, 0.3, 0.3},
                 {0.42, -0.42, lingual_cusp, 0.3, 0.3},
                 {-0.42, -0.42, lingual_cusp, 0.3, 0.3}};
      s.cusp_ring = 0.53;  // (0.42, 0.42) in the superellipse norm (n = 3)
      s.fossa_depth = 2.0;
      const double top = C - s.dims.incisal_enamel;
      s.gap_x = {{-1, 0.15}, {0, 0.4}, {1.5, 0.7}, {3.5, 1.1}, {top, 1.2}};
      s.gap_z = {{-1, 0.15}, {0, 0.4}, {1.5, 0.7}, {3.5, 1.1}, {top, 1.2}};
      s.dentin_apex_cap = 2.0;
      s.dentin_top_cap = 1.6;
      break;
    }
  }
  return s;
}

// A superelliptic cross-section whose labial (z > zc) and lingual halves have their own depth
// and exponent; they meet at the contact ridge z = zc with a common vertical tangent (n >= 2).
struct Section {
  double wx, wz_labial, wz_lingual, zc, n_labial, n_lingual;
  // Position on the incisal/occlusal cap: the x cap factor, 1 below the cap, 0 at the pole.
  double rim = 1.0;

  // The point of angle phi on the unit section (x in [-1, 1], z in [-1, 1] labial positive).
  Eigen::Vector2d Unit(double phi) const {
    return SuperellipseUnit(phi, std::sin(phi) >= 0.0 ? n_labial : n_lingual);
  }
  Eigen::Vector2d Point(double phi) const {
    const Eigen::Vector2d u = Unit(phi);
    return {wx * u.x(), zc + (u.y() >= 0.0 ? wz_labial : wz_lingual) * u.y()};
  }
};

// The enamel surface's section at axial position a (caps applied).
class EnamelProfile {
 public:
  explicit EnamelProfile(const ToothSpec& spec)
      : spec_(spec),
        wx_(spec.wx),
        labial_(spec.labial),
        lingual_(spec.lingual),
        n_labial_(spec.n_labial),
        n_lingual_(spec.n_lingual) {}

  double lo() const { return -spec_.dims.root_length; }
  double hi() const { return spec_.dims.crown_length; }

  Section At(double a) const {
    const double u_x = (a - (hi() - spec_.top_cap_x)) / spec_.top_cap_x;
    const double u_z = (a - (hi() - spec_.top_cap_z)) / spec_.top_cap_z;
    const double u_apex = ((lo() + spec_.apex_cap) - a) / spec_.apex_cap;
    const double apex = CapFactor(u_apex, 2.0);
    const double gx = CapFactor(u_x, spec_.top_px), gz = CapFactor(u_z, spec_.top_pz);
    const double lab = labial_(a), lin = lingual_(a);
    const double zc = lin + spec_.ridge * (lab - lin);
    Section q{wx_(a) * apex * gx, (lab - zc) * apex * gz, (zc - lin) * apex * gz, zc,
              n_labial_(a),       n_lingual_(a)};
    q.rim = gx;
    return q;
  }

  // Axial offset of the point `unit` (Section::Unit) of section q: the occlusal table's
  // fossae and grooves, 0 below the table and at the cusp tips.
  double AxialOffset(const Section& q, const Eigen::Vector2d& unit) const {
    if (spec_.cusps.empty()) return 0.0;
    // Normalised position on the table, held at the ring of cusp tips beyond it: outside that
    // ring the cusps' outer slopes are the cap's own rounded rim and the grooves between
    // cusps run out over it, fading where the cap turns into the crown's sides.
    const double g = std::min(q.rim, spec_.cusp_ring);
    const double x = g * unit.x(), z = g * unit.y();
    const double fade = 1.0 - SmootherStep((q.rim - 0.75) / 0.25);
    double below_all = 1.0;  // prod (1 - cusp_k): 0 on a tallest cusp tip
    for (const Cusp& c : spec_.cusps) {
      const double dx = (x - c.x) / c.sx, dz = (z - c.z) / c.sz;
      below_all *= 1.0 - c.height * std::exp(-0.5 * (dx * dx + dz * dz));
    }
    return -spec_.fossa_depth * fade * below_all;
  }

 private:
  const ToothSpec& spec_;
  MonotoneCubic wx_, labial_, lingual_, n_labial_, n_lingual_;
};

// The dentin core: the enamel section narrowed by the thickness profile, with its own caps
// (it ends dentin_apex_gap above the apex and incisal_enamel below the edge).
class DentinProfile {
 public:
  DentinProfile(const ToothSpec& spec, const EnamelProfile& enamel)
      : spec_(spec), enamel_(enamel), gap_x_(spec.gap_x), gap_z_(spec.gap_z) {}

  double lo() const { return enamel_.lo() + spec_.dentin_apex_gap; }
  double hi() const { return enamel_.hi() - spec_.dims.incisal_enamel; }

  // The cap factor of the dentin at a (1 in the middle, 0 at the poles), x and z.
  void Caps(double a, double* gx, double* gz) const {
    const double u_top = (a - (hi() - spec_.dentin_top_cap)) / spec_.dentin_top_cap;
    const double u_apex = ((lo() + spec_.dentin_apex_cap) - a) / spec_.dentin_apex_cap;
    const double apex = CapFactor(u_apex, 2.0);
    *gx = apex * CapFactor(u_top, spec_.top_px);
    *gz = apex * CapFactor(u_top, spec_.top_pz);
  }

  Section At(double a) const {
    const Section e = enamel_.At(a);
    double gx, gz;
    Caps(a, &gx, &gz);
    // The dentin range is chosen so that the narrowed widths stay positive.
    const double wx = e.wx - gap_x_(a), gap = gap_z_(a);
    const double lab = e.wz_labial - gap, lin = e.wz_lingual - gap;
    assert(wx > 0 && lab > 0 && lin > 0);
    return {std::max(wx, 0.0) * gx,
            std::max(lab, 0.0) * gz,
            std::max(lin, 0.0) * gz,
            e.zc,
            e.n_labial,
            e.n_lingual};
  }

  double AxialOffset(const Section&, const Eigen::Vector2d&) const { return 0.0; }

 private:
  const ToothSpec& spec_;
  const EnamelProfile& enamel_;
  MonotoneCubic gap_x_, gap_z_;
};

// Axial positions of `rings` rings between profile.lo() and hi(), equally spaced in the arc
// length of the outline in the labial and proximal views (weighted by RingDensity): the caps,
// where the outline turns toward the pole (the incisal edge, the cusp ridges, the occlusal
// table), get as many rings per millimetre of surface as the sides.
template <typename Profile>
std::vector<double> RingPositions(const Profile& profile, int rings) {
  constexpr int kSamples = 4096;
  const double lo = profile.lo(), hi = profile.hi();
  std::vector<double> length(kSamples + 1, 0.0);
  Section prev = profile.At(lo);
  for (int k = 1; k <= kSamples; ++k) {
    const double a0 = lo + (hi - lo) * (k - 1) / kSamples, a1 = lo + (hi - lo) * k / kSamples;
    const Section q = profile.At(a1);
    const double da = a1 - a0;
    const double dl =
        0.5 *
        (std::hypot(da, q.wx - prev.wx) +
         std::hypot(da, 0.5 * (q.wz_labial + q.wz_lingual - prev.wz_labial - prev.wz_lingual)));
    length[k] = length[k - 1] + dl * RingDensity(0.5 * (a0 + a1));
    prev = q;
  }
  std::vector<double> a(rings);
  int k = 0;
  for (int i = 0; i < rings; ++i) {
    const double target = length[kSamples] * (i + 1.0) / (rings + 1.0);
    while (length[k + 1] < target) ++k;
    const double t = (target - length[k]) / (length[k + 1] - length[k]);
    a[i] = lo + (hi - lo) * (k + t) / kSamples;
  }
  return a;
}

// Sweeps `profile` from lo to hi: ring i at RingPositions' a_i, each point
// moved along the axis by profile.AxialOffset. *axial gets every vertex's axial coordinate.
template <typename Profile>
TriangleMesh Sweep(const Profile& profile, int rings, int segments, std::vector<double>* axial) {
  const double lo = profile.lo(), hi = profile.hi();
  const std::vector<double> a = RingPositions(profile, rings);
  std::vector<Section> sections(rings);
  for (int i = 0; i < rings; ++i) sections[i] = profile.At(a[i]);
  const Section first = profile.At(lo), last = profile.At(hi);
  const double hi_moved = hi + profile.AxialOffset(last, Eigen::Vector2d::Zero());
  // Canonical frame: y = -a.
  TriangleMesh mesh = MakePolarGridMesh(
      rings, segments, Eigen::Vector3d(0, -lo, first.zc), Eigen::Vector3d(0, -hi_moved, last.zc),
      [&](int i, int j) {
        const Section& q = sections[i];
        const double phi = 2.0 * M_PI * j / segments;
        const Eigen::Vector2d p = q.Point(phi);
        return Eigen::Vector3d(p.x(), -(a[i] + profile.AxialOffset(q, q.Unit(phi))), p.y());
      });
  axial->resize(mesh.positions.size());
  for (size_t v = 0; v < mesh.positions.size(); ++v) (*axial)[v] = -mesh.positions[v].y();
  return mesh;
}

// Scales the crown part (a > 0, y < 0) of `mesh` axially by k.
void ScaleCrown(double k, TriangleMesh* mesh, std::vector<double>* axial) {
  for (Eigen::Vector3d& p : mesh->positions) {
    if (p.y() < 0.0) p.y() *= k;
  }
  for (double& a : *axial) {
    if (a > 0.0) a *= k;
  }
}

}  // namespace

const char* ToothTypeName(ToothType type) {
  switch (type) {
    case ToothType::kCentralIncisor:
      return "central_incisor";
    case ToothType::kLateralIncisor:
      return "lateral_incisor";
    case ToothType::kCanine:
      return "canine";
    case ToothType::kFirstPremolar:
      return "first_premolar";
    case ToothType::kSecondPremolar:
      return "second_premolar";
    case ToothType::kFirstMolar:
      return "first_molar";
    case ToothType::kSecondMolar:
      return "second_molar";
  }
  return "unknown";
}

const char* DentinModeName(int mode) {
  switch (mode) {
    case kBuccalMode:
      return "buccal";
    case kProximalMode:
      return "proximal";
    case kOcclusalMode:
      return "occlusal";
  }
  return "unknown";
}

ToothDimensions WheelerDimensions(ToothType type) {
  // Wheeler's Dental Anatomy, Physiology and Occlusion, averages of the maxillary teeth (crown
  // length, root length, MD crown, MD cervix, LL crown, LL cervix); the incisal/occlusal enamel
  // over the dentin tip after the usual 1.5-2.5 mm.
  switch (type) {
    case ToothType::kCentralIncisor:
      return {10.5, 13.0, 8.5, 7.0, 7.0, 6.0, 1.8};
    case ToothType::kLateralIncisor:
      return {9.0, 13.0, 6.5, 5.0, 6.0, 5.0, 1.7};
    case ToothType::kCanine:
      return {10.0, 17.0, 7.5, 5.5, 8.0, 7.0, 2.3};
    case ToothType::kFirstPremolar:
      return {8.5, 14.0, 7.0, 5.0, 9.0, 8.0, 2.0};
    case ToothType::kSecondPremolar:
      return {8.0, 14.0, 6.8, 5.0, 9.0, 8.0, 2.0};
    case ToothType::kFirstMolar:
      return {7.5, 12.5, 10.0, 8.0, 11.0, 10.0, 2.2};
    case ToothType::kSecondMolar:
      return {7.0, 11.5, 9.0, 7.0, 11.0, 10.0, 2.2};
  }
  return {};
}

ToothShape MakeTooth(ToothType type, const ToothShapeOptions& options) {
  const ToothSpec spec = Spec(type);
  const EnamelProfile enamel(spec);
  const DentinProfile dentin(spec, enamel);
  ToothShape shape;
  shape.type = type;
  shape.dimensions = spec.dims;
  shape.enamel = Sweep(enamel, options.rings, options.segments, &shape.enamel_axial);
  shape.dentin = Sweep(dentin, options.rings, options.segments, &shape.dentin_axial);
  // The sweep's axial positions (before the crown scaling below): the modes' falloffs and
  // sections are functions of them.
  const std::vector<double> sweep_axial = shape.dentin_axial;
  // With a carved occlusal table the crown's end is a cusp tip below the cap's pole; scale
  // the crown axially (enamel and core alike, so the core stays inside) so that the tallest
  // cusp has the crown length.
  const double C = spec.dims.crown_length;
  const double tallest = *std::max_element(shape.enamel_axial.begin(), shape.enamel_axial.end());
  if (tallest != C) {
    ScaleCrown(C / tallest, &shape.enamel, &shape.enamel_axial);
    ScaleCrown(C / tallest, &shape.dentin, &shape.dentin_axial);
  }

  const double top = dentin.hi();
  const double amp = options.mode_amplitude;
  // Crown-part falloff shared by the buccal and proximal modes: the cervical enamel is too
  // thin to move the core there.
  auto rise = [&](double a) { return SmootherStep((a - 0.15 * C) / (0.35 * C)); };
  for (int k = 0; k < 3; ++k) shape.modes[k] = shape.dentin;
  const int segments = options.segments;
  for (int v = 0; v < shape.dentin.num_vertices(); ++v) {
    const double a = sweep_axial[v];
    // Buccal: labial translation, easing off toward the tip where the labial enamel is thin.
    const double ease = 1.0 - 0.4 * SmootherStep((a - 0.5 * C) / (top - 0.5 * C));
    shape.modes[kBuccalMode].positions[v].z() += amp * rise(a) * ease;
    // Proximal: mesio-distal widening proportional to the position within the section, so
    // the sides move by amp * rise and the centre line stays.
    const bool pole = v == 0 || v == shape.dentin.num_vertices() - 1;
    if (!pole) {
      const int j = (v - 1) % segments;
      const double cx = dentin.At(a).Unit(2.0 * M_PI * j / segments).x();
      double gx, gz;
      dentin.Caps(a, &gx, &gz);
      shape.modes[kProximalMode].positions[v].x() += amp * rise(a) * cx * gx;
    }
    // Occlusal: the crown part of the core lengthens toward the edge (-y).
    const double lengthen = SmootherStep((a - 0.3 * C) / (top - 0.3 * C));
    shape.modes[kOcclusalMode].positions[v].y() -= amp * lengthen;
  }
  return shape;
}

TriangleMesh MakePolarGridMesh(int rings, int segments, const Eigen::Vector3d& first_pole,
                               const Eigen::Vector3d& last_pole,
                               const std::function<Eigen::Vector3d(int, int)>& ring) {
  assert(rings >= 1 && segments >= 3);
  TriangleMesh mesh;
  mesh.positions.reserve(size_t(rings) * segments + 2);
  mesh.uvs.reserve(mesh.positions.capacity());
  mesh.positions.push_back(first_pole);
  mesh.uvs.emplace_back(0.0, 0.0);
  for (int i = 0; i < rings; ++i) {
    for (int j = 0; j < segments; ++j) {
      mesh.positions.push_back(ring(i, j));
      mesh.uvs.emplace_back(double(j) / segments, (i + 1.0) / (rings + 1.0));
    }
  }
  mesh.positions.push_back(last_pole);
  mesh.uvs.emplace_back(0.0, 1.0);
  const int last = mesh.num_vertices() - 1;
  auto v = [&](int i, int j) { return 1 + i * segments + (j % segments); };
  for (int j = 0; j < segments; ++j) mesh.triangles.emplace_back(0, v(0, j + 1), v(0, j));
  for (int i = 0; i + 1 < rings; ++i) {
    for (int j = 0; j < segments; ++j) {
      mesh.triangles.emplace_back(v(i, j), v(i, j + 1), v(i + 1, j + 1));
      mesh.triangles.emplace_back(v(i, j), v(i + 1, j + 1), v(i + 1, j));
    }
  }
  for (int j = 0; j < segments; ++j) {
    mesh.triangles.emplace_back(v(rings - 1, j), v(rings - 1, j + 1), last);
  }
  // The winding above is outward when (d/dphi x d/ds) points out; flip when the caller's
  // parametrisation runs the other way.
  double six_v = 0.0;
  for (const Eigen::Vector3i& t : mesh.triangles) {
    six_v += mesh.positions[t[0]].dot(mesh.positions[t[1]].cross(mesh.positions[t[2]]));
  }
  if (six_v < 0.0) {
    for (Eigen::Vector3i& t : mesh.triangles) std::swap(t[1], t[2]);
  }
  return mesh;
}

TriangleMesh MakeBox(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  TriangleMesh mesh;
  for (int k = 0; k < 8; ++k) {
    mesh.positions.emplace_back((k & 1) ? hi.x() : lo.x(), (k & 2) ? hi.y() : lo.y(),
                                (k & 4) ? hi.z() : lo.z());
  }
  // Two triangles per face, counter-clockwise seen from outside.
  const int quads[6][4] = {{0, 4, 6, 2}, {1, 3, 7, 5}, {0, 1, 5, 4},
                           {2, 6, 7, 3}, {0, 2, 3, 1}, {4, 5, 7, 6}};
  for (const auto& q : quads) {
    mesh.triangles.emplace_back(q[0], q[1], q[2]);
    mesh.triangles.emplace_back(q[0], q[2], q[3]);
  }
  return mesh;
}

TriangleMesh TransformMesh(const TriangleMesh& mesh, const Eigen::Matrix3d& rotation,
                           const Eigen::Vector3d& translation) {
  TriangleMesh out = mesh;
  for (Eigen::Vector3d& p : out.positions) p = rotation * p + translation;
  return out;
}

MonotoneCubic::MonotoneCubic(std::vector<std::pair<double, double>> knots) {
  assert(!knots.empty());
  for (const auto& k : knots) {
    assert(x_.empty() || k.first > x_.back());
    x_.push_back(k.first);
    y_.push_back(k.second);
  }
  const int n = static_cast<int>(x_.size());
  m_.assign(n, 0.0);
  if (n < 2) return;
  std::vector<double> d(n - 1);
  for (int i = 0; i + 1 < n; ++i) d[i] = (y_[i + 1] - y_[i]) / (x_[i + 1] - x_[i]);
  m_[0] = d[0];
  m_[n - 1] = d[n - 2];
  for (int i = 1; i + 1 < n; ++i) {
    // Fritsch–Carlson: zero slope at local extrema, harmonic mean otherwise.
    if (d[i - 1] * d[i] <= 0.0) {
      m_[i] = 0.0;
    } else {
      const double w1 = 2.0 * (x_[i + 1] - x_[i]) + (x_[i] - x_[i - 1]);
      const double w2 = (x_[i + 1] - x_[i]) + 2.0 * (x_[i] - x_[i - 1]);
      m_[i] = (w1 + w2) / (w1 / d[i - 1] + w2 / d[i]);
    }
  }
  // End slopes: keep monotone (no overshoot in the end intervals).
  for (int e : {0, n - 1}) {
    const double dd = d[e == 0 ? 0 : n - 2];
    if (m_[e] * dd <= 0.0) m_[e] = 0.0;
    if (std::abs(m_[e]) > 3.0 * std::abs(dd)) m_[e] = 3.0 * dd;
  }
}

double MonotoneCubic::operator()(double x) const {
  const int n = static_cast<int>(x_.size());
  if (n == 1 || x <= x_.front()) return y_.front();
  if (x >= x_.back()) return y_.back();
  const int i = static_cast<int>(std::upper_bound(x_.begin(), x_.end(), x) - x_.begin()) - 1;
  const double h = x_[i + 1] - x_[i];
  const double t = (x - x_[i]) / h;
  const double t2 = t * t, t3 = t2 * t;
  return (2 * t3 - 3 * t2 + 1) * y_[i] + (t3 - 2 * t2 + t) * h * m_[i] +
         (-2 * t3 + 3 * t2) * y_[i + 1] + (t3 - t2) * h * m_[i + 1];
}

double PointTriangleDistance(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                             const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  // Ericson, Real-Time Collision Detection §5.1.5 (closest point by Voronoi regions).
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return ap.norm();
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return bp.norm();
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return (p - (a + ab * (d1 / (d1 - d3)))).norm();
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return cp.norm();
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return (p - (a + ac * (d2 / (d2 - d6)))).norm();
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    return (p - (b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6))))).norm();
  }
  const double denom = 1.0 / (va + vb + vc);
  return (p - (a + ab * (vb * denom) + ac * (vc * denom))).norm();
}

namespace {

// min distance from the vertices of `from` to the triangles of `to`, capped at `cutoff`.
double VertexToMeshDistance(const TriangleMesh& from, const TriangleMesh& to, double cutoff) {
  if (to.triangles.empty() || from.positions.empty()) return cutoff;
  // A uniform hash grid over the target's triangles (each listed in every cell its box
  // overlaps), with cells no smaller than the cutoff: a vertex only visits the cells within
  // the current best distance.
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = -lo;
  for (const Eigen::Vector3d& p : to.positions) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  // Only target triangles near the source's bounding box can be within the cutoff.
  Eigen::Vector3d from_lo = Eigen::Vector3d::Constant(1e300), from_hi = -from_lo;
  for (const Eigen::Vector3d& p : from.positions) {
    from_lo = from_lo.cwiseMin(p);
    from_hi = from_hi.cwiseMax(p);
  }
  from_lo.array() -= cutoff;
  from_hi.array() += cutoff;
  const double cell = std::max({cutoff, 0.75, 1e-3 * (hi - lo).maxCoeff()});
  auto coord = [&](double x, int k) {
    return static_cast<int64_t>(std::floor((x - lo[k]) / cell));
  };
  auto key = [](int64_t i, int64_t j, int64_t k) {
    return (i * 73856093) ^ (j * 19349663) ^ (k * 83492791);
  };
  std::unordered_map<int64_t, std::vector<int>> grid;
  for (int t = 0; t < to.num_triangles(); ++t) {
    const Eigen::Vector3i& f = to.triangles[t];
    const Eigen::Vector3d a = to.positions[f[0]], b = to.positions[f[1]], c = to.positions[f[2]];
    const Eigen::Vector3d tlo = a.cwiseMin(b).cwiseMin(c), thi = a.cwiseMax(b).cwiseMax(c);
    if ((tlo.array() > from_hi.array()).any() || (thi.array() < from_lo.array()).any()) continue;
    for (int64_t i = coord(tlo.x(), 0); i <= coord(thi.x(), 0); ++i) {
      for (int64_t j = coord(tlo.y(), 1); j <= coord(thi.y(), 1); ++j) {
        for (int64_t k = coord(tlo.z(), 2); k <= coord(thi.z(), 2); ++k) {
          grid[key(i, j, k)].push_back(t);
        }
      }
    }
  }
  std::vector<int> stamp(to.triangles.size(), -1);
  double best = cutoff;
  for (int v = 0; v < from.num_vertices(); ++v) {
    const Eigen::Vector3d& p = from.positions[v];
    const Eigen::Vector3d out = (lo - p).cwiseMax(p - hi).cwiseMax(0.0);
    if (out.norm() >= best) continue;
    for (int64_t i = coord(p.x() - best, 0); i <= coord(p.x() + best, 0); ++i) {
      for (int64_t j = coord(p.y() - best, 1); j <= coord(p.y() + best, 1); ++j) {
        for (int64_t k = coord(p.z() - best, 2); k <= coord(p.z() + best, 2); ++k) {
          const auto it = grid.find(key(i, j, k));
          if (it == grid.end()) continue;
          for (int t : it->second) {
            if (stamp[t] == v) continue;
            stamp[t] = v;
            const Eigen::Vector3i& f = to.triangles[t];
            best = std::min(best, PointTriangleDistance(p, to.positions[f[0]], to.positions[f[1]],
                                                        to.positions[f[2]]));
          }
        }
      }
    }
  }
  return best;
}

}  // namespace

double MeshSeparation(const TriangleMesh& a, const TriangleMesh& b, double cutoff) {
  return std::min(VertexToMeshDistance(a, b, cutoff), VertexToMeshDistance(b, a, cutoff));
}

}  // namespace ivory
