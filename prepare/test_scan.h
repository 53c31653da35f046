// A test scan of the crown: one of ivory_synth's teeth (data/tooth_geometry) at another
// resolution than the template's, its dentin kept aside (the truth), its outer surface cut
// open at a slightly tilted gum line (the triangles with a vertex below the plane removed) and
// moved by a known rotation, a mild anisotropic scale along the canonical axes and a
// translation.
#ifndef IVORY_PREPARE_TEST_SCAN_H_
#define IVORY_PREPARE_TEST_SCAN_H_

#include <Eigen/Geometry>

#include "data/mesh.h"
#include "data/tooth_geometry.h"
#include "prepare/solid_check.h"

namespace ivory {
namespace test_scan {

struct KnownTransform {
  Eigen::Matrix3d rotation =
      Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  Eigen::Vector3d scale = Eigen::Vector3d(1.06, 0.95, 1.03);
  Eigen::Vector3d translation = Eigen::Vector3d(4, -7, 2.5);
  Eigen::Vector3d Apply(const Eigen::Vector3d& p) const {
    return rotation * scale.cwiseProduct(p) + translation;
  }
};

struct TestScan {
  TriangleMesh open_scan;            // the crown, open at the gum line, moved
  TriangleMesh dentin;               // the thrown-away dentin, moved the same way
  std::vector<double> dentin_axial;  // its vertices' axial coordinate before the move
};

// The gum line: a = cut_axial + kTilt * z (a plane 6 degrees off the cervical section).
constexpr double kTilt = 0.1;

inline TestScan MakeTestScan(ToothType type, double cut_axial, const KnownTransform& k) {
  ToothShapeOptions o;
  o.rings = 40;  // the template has 48 x 48
  o.segments = 40;
  const ToothShape shape = MakeTooth(type, o);
  TestScan s;
  TriangleMesh open;
  open.positions = shape.enamel.positions;
  auto above = [&](int v) {
    return shape.enamel_axial[v] >= cut_axial + kTilt * shape.enamel.positions[v].z();
  };
  for (const Eigen::Vector3i& t : shape.enamel.triangles) {
    if (above(t[0]) && above(t[1]) && above(t[2])) open.triangles.push_back(t);
  }
  s.open_scan = CompactVertices(open);
  for (Eigen::Vector3d& p : s.open_scan.positions) p = k.Apply(p);
  s.dentin = shape.dentin;
  s.dentin.uvs.clear();
  for (Eigen::Vector3d& p : s.dentin.positions) p = k.Apply(p);
  s.dentin_axial = shape.dentin_axial;
  return s;
}

}  // namespace test_scan
}  // namespace ivory

#endif  // IVORY_PREPARE_TEST_SCAN_H_
