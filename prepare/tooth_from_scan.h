// A valid ivory tooth from an outer scan of the crown only (issue 17, part 2): an intra-oral or
// desktop scan of one tooth, usually open at the gum line, and the tooth's type.
//
// The opening is closed (a fan from each boundary loop's centroid), the type's template (the
// tooth ivory_synth builds, data/tooth_geometry.h) is aligned to the scan — a rotation, an
// anisotropic scale along the template's canonical axes and a translation, initialised from the
// principal axes and bounding extents of the scan and the template's crown, then refined by
// point-to-plane ICP with closest points both ways — and the template's dentin core is carried
// through the same transform, cut off (and capped) below the opening, and made to lie strictly
// inside the closed scan with the clearance by InsetDentin.
#ifndef IVORY_PREPARE_TOOTH_FROM_SCAN_H_
#define IVORY_PREPARE_TOOTH_FROM_SCAN_H_

#include <Eigen/Core>
#include <string>
#include <vector>

#include "data/mesh.h"
#include "data/tooth_geometry.h"
#include "prepare/dentin_modes.h"
#include "prepare/tooth_from_solids.h"

namespace ivory {

// The template of --tooth_type: incisor, canine, premolar, molar (the central incisor, first
// premolar and first molar of data/tooth_geometry). False for any other name.
bool TemplateToothType(const std::string& name, ToothType* type);

// The boundary loops of `mesh` (open edges chained, in the direction its triangles traverse
// them); false with *error where a vertex has more than one open edge leaving it, or an edge
// is used by more than two triangles.
bool BoundaryLoops(const TriangleMesh& mesh, std::vector<std::vector<int>>* loops,
                   std::string* error);

// Closes every boundary loop with a fan from a new vertex at the loop's centroid (oriented
// like the rest of the mesh). *loops gets the loops closed (vertex indices, unchanged by the
// closing).
bool CloseHoles(TriangleMesh* mesh, std::vector<std::vector<int>>* loops, std::string* error);

// The part of `mesh` (closed) where normal . p < offset, closed again by a flat cap in the
// plane (each cut loop ear-clipped). Vertices closer to the plane than a twentieth of the mean
// edge length are first moved onto it, so the cut makes no slivers.
bool CutBelowPlane(const TriangleMesh& mesh, const Eigen::Vector3d& normal, double offset,
                   TriangleMesh* kept, std::string* error);

// p -> rotation * (scale .* p) + translation: the template's canonical axes (x mesio-distal,
// -y occlusal, z labial) scaled, rotated and moved onto the scan.
struct TemplateAlignment {
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d scale = Eigen::Vector3d::Ones();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
  Eigen::Vector3d Apply(const Eigen::Vector3d& p) const {
    return rotation * scale.cwiseProduct(p) + translation;
  }
  // After the last iteration: RMS of the closest-point distances of the pairs used, scan
  // vertices to the template and template vertices to the scan, and of both together.
  double rms_scan_to_template_mm = 0, rms_template_to_scan_mm = 0, rms_mm = 0;
  int scan_pairs = 0, template_pairs = 0;
  int candidates_tried = 0;  // initial orientations
  int iterations = 0;        // ICP iterations of the chosen one
};

struct AlignOptions {
  int candidate_iterations = 4;  // ICP iterations per initial orientation before choosing
  int max_iterations = 40;       // for the chosen one
  double converged_mm = 1e-5;    // stop when no template point moves more than this
  // Pairs farther apart than max(trim_factor * median, trim_floor_mm) are outliers.
  double trim_factor = 3.0;
  double trim_floor_mm = 0.3;
};

// Aligns `template_outer` to `scan` (closed). Only the scan's triangles with
// scan_usable[t] take part (not the caps closing its openings, nor the triangles at their
// rims, where the template's root would find its closest points). template_crown marks the
// template's crown vertices (the initial extents and principal axes are the crown's).
// `occlusal`, when not zero, is the direction from the opening to the crown: the
// orientations that put the template's crown the other way are not tried. When it is zero (a
// scan without an opening: a closed crown, or a whole tooth), the whole template's extents and
// axes start too, and the best fit of either kind is kept.
bool AlignTemplate(const TriangleMesh& scan, const std::vector<char>& scan_usable,
                   const TriangleMesh& template_outer, const std::vector<char>& template_crown,
                   const Eigen::Vector3d& occlusal, const AlignOptions& options,
                   TemplateAlignment* alignment, std::string* error);

struct ScanOptions {
  PrepareOptions prepare;  // clearance, --scale, the solid checks, the push
  bool close_holes = false;
  AlignOptions align;
  ToothShapeOptions template_shape;
};

struct ScanReport {
  int scan_triangles = 0, scan_vertices = 0;  // as read
  int open_edges = 0;                         // before closing
  int holes_closed = 0;
  TemplateAlignment alignment;
  // The dentin is cut at normal . p = offset (the opening's lowest point less the clearance
  // and margin); zero normal when the scan had no opening.
  Eigen::Vector3d cut_normal = Eigen::Vector3d::Zero();
  double cut_offset = 0;
  int template_dentin_triangles = 0, cut_dentin_triangles = 0;
  int dentin_vertices_outside = 0;  // after the alignment, beyond the push's reach: pulled in
  double dentin_max_outside_mm = 0;
  ToothFrame frame;  // the template's canonical axes carried onto the scan
};

struct ScannedTooth {
  TriangleMesh outer;  // the closed scan: the scene's enamel_mesh
  TriangleMesh core;   // the scene's dentin_mesh
  PrepareReport inset;
  ScanReport scan;
};

// Reads the scan (.stl, .ply or .obj; mm, times options.prepare.scale) and prepares the
// tooth. Every failure is the input's: the message names the file and the problem (an open
// scan without close_holes: the open-edge count and --close_holes).
bool PrepareToothFromScan(const std::string& scan_path, ToothType type, const ScanOptions& options,
                          ScannedTooth* tooth, std::string* error);

}  // namespace ivory

#endif  // IVORY_PREPARE_TOOTH_FROM_SCAN_H_
