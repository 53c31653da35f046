// The upper jaw of the synthetic captures: 14 teeth on a parabolic dental arch, the gums that
// wrap their roots, and a dark oral-cavity proxy behind them. World frame as in
// synthetic_capture.h (x toward the patient's left, y up, z out of the mouth toward the cameras).
#ifndef IVORY_DATA_JAW_LAYOUT_H_
#define IVORY_DATA_JAW_LAYOUT_H_

#include <Eigen/Core>
#include <string>
#include <vector>

#include "data/mesh.h"
#include "data/tooth_geometry.h"

namespace ivory {

// The arch curve through the teeth's cervical centres, in the plane y = 0: the parabola
// z = -x^2 / (2 front_radius) (front_radius: its radius of curvature at the midline), walked by
// signed arc length sigma (sigma < 0 on the patient's right, x < 0).
class DentalArch {
 public:
  explicit DentalArch(double front_radius = 12.0);
  Eigen::Vector3d Point(double sigma) const;
  Eigen::Vector3d Tangent(double sigma) const;  // unit, direction of increasing sigma
  Eigen::Vector3d Normal(double sigma) const;   // unit, horizontal, out of the mouth (labial)
  double front_radius() const { return radius_; }

 private:
  double XAt(double sigma) const;  // inverse of the arc length
  double radius_;
};

struct JawOptions {
  double arch_front_radius = 12.0;  // mm; gives ~54 mm between the first molars, ~44 mm depth
  double gap = 0.2;                 // least clearance between neighbouring enamel surfaces, mm
  ToothShapeOptions tooth;
  double gum_cover = 1.0;   // gums reach this far over the crown below the cervical line
  double gum_margin = 1.5;  // gum thickness labial/lingual of the widest crown, mm
  int gum_rings = 160;      // rings along the arch
  int gum_segments = 40;    // vertices around each ring
};

struct PlacedTooth {
  std::string name;  // FDI: "11".."17" (patient's right), "21".."27" (left)
  ToothType type = ToothType::kCentralIncisor;
  double arc = 0;  // sigma of its canonical origin on the arch
  // canonical -> world: p_world = rotation * p + translation (a proper rotation about y:
  // columns arch tangent, y, outward normal).
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
  ToothShape shape;  // meshes in world coordinates
};

struct JawLayout {
  std::vector<PlacedTooth> teeth;  // 11..17 then 21..27
  TriangleMesh gums;               // closed horseshoe around the roots
  TriangleMesh cavity;             // closed dark box behind the arch
  double gum_top = 0;              // y of the gums' upper edge
};

// Places the seven maxillary types per side along the arch, each tooth pushed as close to its
// mesial neighbour (the two central incisors: to the midline) as the clearance `gap` allows;
// the cervical lines follow a gingival curve (incisal edges and cusp tips near one occlusal
// level). The right side is the mirror image of the left.
JawLayout MakeUpperJaw(const JawOptions& options = JawOptions());

// The type of an upper tooth from its FDI name ("11".."17", "21".."27"); false otherwise.
bool ToothTypeFromFdi(const std::string& name, ToothType* type);

// Height of the cervical line (canonical origin) of each type in the jaw, mm.
double CervicalHeight(ToothType type);

}  // namespace ivory

#endif  // IVORY_DATA_JAW_LAYOUT_H_
