// The three dentin blend-shape modes of an imported tooth (issue 17 part 3, paper Fig. 4): a
// canonical frame from the tooth's shape and three smooth displacement fields of the dentin
// core along buccal, proximal and occlusal directions, confined to the crown and limited by
// the room the enamel leaves, so that every weight in [-bound, bound]^3 keeps the dentin inside
// the outer surface.
#ifndef IVORY_PREPARE_DENTIN_MODES_H_
#define IVORY_PREPARE_DENTIN_MODES_H_

#include <Eigen/Core>
#include <array>
#include <string>

#include "data/mesh.h"

namespace ivory {

// Principal axes of the outer surface (area-weighted). `axial` is the long axis (largest
// extent), pointing to the crown (where the enamel is thick); `mesial` is the larger of the
// other two extents of the crown and `buccal` the smaller (incisors: the crown is wider
// mesio-distally than labio-lingually); buccal = axial x mesial. Which of the two directions
// of `mesial` is mesial, and hence the sign of `buccal`, cannot be told from one tooth's shape:
// the modes are symmetric in use (a weight may be negative).
struct ToothFrame {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();  // centroid of the outer surface
  Eigen::Vector3d axial = Eigen::Vector3d::UnitZ();
  Eigen::Vector3d mesial = Eigen::Vector3d::UnitX();
  Eigen::Vector3d buccal = Eigen::Vector3d::UnitY();
};

struct DentinModeOptions {
  double distance_mm = 0.3;    // how far a weight of 1 moves the crown of the dentin
  double weight_bound = 1.0;   // every weight in [-bound, bound]^3 is admissible
  double clearance_mm = 0.05;  // kept between the moved dentin and the outer surface
  double crown_ramp = 0.35;    // the buccal/proximal bump rises over this fraction of the crown
  double room_fraction = 0.8;  // of the local enamel thickness a mode may use
  // Incisors' crowns are wider mesio-distally than labio-lingually; canines', premolars' and
  // (upper) molars' the other way round (Wheeler's averages).
  bool crown_wider_mesiodistally = true;
};

struct ModeReport {
  ToothFrame frame;
  double distance_mm = 0;
  double weight_bound = 0;
  double cervical_axial_mm = 0, tip_axial_mm = 0;  // the dentin crown's extent along the axis
  std::array<double, 3> max_displacement_mm = {0, 0, 0};  // per mode at weight 1
  int admissibility_checks = 0;  // weight vectors the nesting test accepted
};

ToothFrame CanonicalToothFrame(const TriangleMesh& outer, const TriangleMesh& core,
                               bool crown_wider_mesiodistally);

// modes[k] = core with vertex v moved by the field of mode k at weight 1 (same triangles and
// vertex order). Checks with the scene validator's nesting test (IsNestedInside) that the
// corners and face centres of the weight box are admissible; false with *error otherwise.
// `frame`, when given, replaces CanonicalToothFrame (a template aligned to a scan knows the
// tooth's axes, which a crown's shape alone may not tell: a molar's crown is wider than long).
bool MakeDentinModes(const TriangleMesh& outer, const TriangleMesh& core,
                     const DentinModeOptions& options, std::array<TriangleMesh, 3>* modes,
                     ModeReport* report, std::string* error, const ToothFrame* frame = nullptr);

}  // namespace ivory

#endif  // IVORY_PREPARE_DENTIN_MODES_H_
