// Procedural tooth shapes for the synthetic captures: the enamel surface, the dentin core and its
// three blend-shape modes (ARCHITECTURE.md §3, paper eq. 5) of the maxillary teeth, sized after
// the averages of Wheeler's Dental Anatomy.
//
// Canonical tooth frame (millimetres), the frame of an upper tooth in the world of
// synthetic_capture.h before it is placed on the arch:
//   origin  the centre of the cervical cross-section (the cemento-enamel junction);
//   +x      mesio-distal (the tooth is symmetric in x, so either side may be mesial);
//   -y      toward the incisal edge / occlusal surface (upper teeth hang from the gums);
//   +z      labial / buccal (toward the lips and the cameras).
// The axial coordinate a = -y runs from -root_length (apex) through 0 (cervical line) to
// crown_length (incisal edge or cusp tip).
//
// Construction. Every surface is a sweep along a of a cross-section made of two superelliptic
// halves, |x/wx|^n + |(z - zc)/wz|^n = 1, a labial one (z > zc) and a lingual one with their
// own depth wz and exponent n (>= 2, so they meet with a common tangent at the contact ridge
// z = zc); wx, the labial and lingual outlines and the exponents are smooth (monotone cubic)
// functions of a, and caps shrink the section to a point at both ends. The crown's anatomy:
//   cervical constriction  the crown is wider (contact areas, heights of contour) than its
//                          cervical line in both views; the root narrows from there;
//   anterior teeth         a labial face convex mesio-distally and inciso-cervically; the
//                          lingual outline bulges at the cingulum and is concave above it (the
//                          lingual fossa); incisors end in a thin, straight incisal edge with
//                          rounded incisal angles (a short flat cap in z under a longer one in
//                          x), the canine in a cusp tip (nearly straight cusp ridges);
//   posterior teeth        cusps on an occlusal table: the cap is carved axially around the
//                          cusp tips (premolars: buccal and lingual; molars: four), deepest in
//                          the central fossa on the axis, and the crown is then scaled axially
//                          so that the tallest (buccal) cusp has the crown length.
// Rings are spaced evenly in the arc length of the outline (fewer per mm on the root), so the
// caps (edge, cusp ridges, occlusal table) get rings without adding any. The mesh is a grid in
// (s, phi) in (0, 1) x [0, 2 pi) plus two pole vertices, so it is closed and consistently
// oriented by construction; its UVs are (phi / 2 pi, s) without seam duplicates (u jumps from
// (M-1)/M back to 0 across the seam). Every shape is mirror symmetric in x (the jaw relies on
// it: a tooth of the other side is this one rotated).
#ifndef IVORY_DATA_TOOTH_GEOMETRY_H_
#define IVORY_DATA_TOOTH_GEOMETRY_H_

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <functional>
#include <string>
#include <vector>

#include "data/mesh.h"

namespace ivory {

enum class ToothType {
  kCentralIncisor,
  kLateralIncisor,
  kCanine,
  kFirstPremolar,
  kSecondPremolar,
  kFirstMolar,
  kSecondMolar,
};

// "central_incisor", "lateral_incisor", "canine", "first_premolar", ...
const char* ToothTypeName(ToothType type);

// Outer dimensions of a maxillary tooth, mm (Wheeler's Dental Anatomy, table of averages).
struct ToothDimensions {
  double crown_length = 0;    // cervical line to the incisal edge / cusp tip
  double root_length = 0;     // cervical line to the apex
  double crown_md = 0;        // mesio-distal diameter of the crown (at the contact areas)
  double cervical_md = 0;     // mesio-distal diameter at the cervical line
  double crown_ll = 0;        // labio-(bucco-)lingual diameter of the crown (cervical third)
  double cervical_ll = 0;     // labio-lingual diameter at the cervical line
  double incisal_enamel = 0;  // enamel over the dentin tip along the axis (posterior teeth:
                              // before the occlusal table is carved)
};
ToothDimensions WheelerDimensions(ToothType type);

struct ToothShapeOptions {
  int rings = 48;     // rings of vertices between the two poles (axial resolution)
  int segments = 48;  // vertices per ring (even, so the mesh is mirror symmetric in x)
  // Displacement of the dentin modes at their plateau, mm (a weight of 1 moves this far).
  double mode_amplitude = 0.4;
};

// The three dentin blend-shape modes, in the order of the scene file's "dentin_modes".
enum DentinMode { kBuccalMode = 0, kProximalMode = 1, kOcclusalMode = 2 };
const char* DentinModeName(int mode);  // "buccal", "proximal", "occlusal"

struct ToothShape {
  ToothType type = ToothType::kCentralIncisor;
  ToothDimensions dimensions;
  TriangleMesh enamel;                // outer surface, crown and root, outward normals
  TriangleMesh dentin;                // B0, strictly inside `enamel`
  std::array<TriangleMesh, 3> modes;  // B1..B3: dentin with displaced vertices
  // Per dentin vertex: its axial coordinate a = -y in B0 (the pole vertices included). Handy
  // for measuring the enamel thickness profile.
  std::vector<double> dentin_axial;
  std::vector<double> enamel_axial;  // the same for the enamel vertices
};

// Builds a tooth in the canonical frame above.
//   B1 buccal:   the crown part of the core moves +z (labially), smoothly from 0 at 15% of the
//                crown length to the full amplitude at 50%, easing to 60% of it at the tip (the
//                labial enamel is thinnest near the edge);
//   B2 proximal: the core widens mesio-distally (x scaled so its sides move by the amplitude),
//                with the same axial falloff;
//   B3 occlusal: the crown part of the core lengthens toward the edge (-y): points move by the
//                amplitude times a falloff rising from 0 at 30% of the crown to 1 at the tip.
// Every mode at weight 1 stays strictly inside the enamel (asserted by the tests).
ToothShape MakeTooth(ToothType type, const ToothShapeOptions& options = ToothShapeOptions());

// A closed grid mesh: `rings` rings of `segments` points each between the poles `first_pole`
// and `last_pole`; ring(i, j) gives point j of ring i (i = 0 next to first_pole). The triangles
// are oriented so that the signed volume is positive (outward normals). UVs are (j / segments,
// (i + 1) / (rings + 1)); poles (0, 0) and (0, 1).
TriangleMesh MakePolarGridMesh(int rings, int segments, const Eigen::Vector3d& first_pole,
                               const Eigen::Vector3d& last_pole,
                               const std::function<Eigen::Vector3d(int, int)>& ring);

// A closed axis-aligned box with outward normals (12 triangles), no UVs.
TriangleMesh MakeBox(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi);

// Applies p -> rotation * p + translation to every vertex (orientation is kept: rotation must be
// a proper rotation).
TriangleMesh TransformMesh(const TriangleMesh& mesh, const Eigen::Matrix3d& rotation,
                           const Eigen::Vector3d& translation);

// Monotone piecewise-cubic interpolation (Fritsch–Carlson): C1, no overshoot between the
// knots, constant beyond the end knots. Knots must have strictly increasing x.
class MonotoneCubic {
 public:
  MonotoneCubic() = default;
  explicit MonotoneCubic(std::vector<std::pair<double, double>> knots);
  double operator()(double x) const;

 private:
  std::vector<double> x_, y_, m_;
};

// Euclidean distance from p to the triangle (a, b, c).
double PointTriangleDistance(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                             const Eigen::Vector3d& b, const Eigen::Vector3d& c);

// min over the vertices of each mesh of the distance to the other mesh's triangles, or
// `cutoff` when that is larger (only pairs closer than cutoff are examined). For smooth, finely
// tessellated disjoint surfaces this is the surface-to-surface distance up to the edge-edge
// cases (errors of the order of the chord sagitta).
double MeshSeparation(const TriangleMesh& a, const TriangleMesh& b, double cutoff);

}  // namespace ivory

#endif  // IVORY_DATA_TOOTH_GEOMETRY_H_
