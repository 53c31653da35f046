// A valid ivory tooth (outer surface + dentin core strictly inside it) from segmented solids
// (issue 17, part 1): an enamel solid and a dentin solid that share the dentin-enamel junction
// with coincident vertices, as micro-CT segmentations are published, and optionally the pulp.
//
// The outer surface is the boundary of enamel ∪ dentin: the solids' vertices are welded by
// position and the junction (face pairs that coincide with opposite orientation) is removed.
// The dentin core is the dentin's outer shell (the pulp cavity filled) with only the vertices
// that are closer than the clearance to the outer surface moved inward — at the cervical line,
// on the bare root and at the apex — until the clearance holds at every vertex.
#ifndef IVORY_PREPARE_TOOTH_FROM_SOLIDS_H_
#define IVORY_PREPARE_TOOTH_FROM_SOLIDS_H_

#include <string>

#include "data/mesh.h"
#include "prepare/solid_check.h"

namespace ivory {

struct PrepareOptions {
  double clearance_mm = 0.05;       // least distance of every dentin vertex to the outer surface
  double push_margin = 0.2;         // a moved vertex goes to clearance * (1 + margin)
  double weld_tolerance_mm = 1e-5;  // junction vertices closer than this are the same vertex
  double scale = 1.0;               // applied to every input (1000: the files are in metres)
  int max_iterations = 60;          // push passes before giving up
  int smoothing_passes = 6;         // the first passes also smooth the displacement
  int fold_repair_rounds = 24;      // coarsen-and-push rounds where triangles turned over
  SolidCheckOptions check;
};

struct PrepareReport {
  int enamel_triangles = 0, dentin_triangles = 0;
  int junction_face_pairs = 0;  // removed from the union
  int dentin_inner_shells = 0;  // pulp cavities of the dentin solid, filled
  int dentin_genus = 0;         // > 0: tunnels through the dentin (a canal open at the apex), kept
  double pulp_volume_mm3 = 0;   // of --pulp_solid, or of the inner shells
  double dentin_solid_volume_mm3 = 0;   // as given (cavities excluded)
  double dentin_filled_volume_mm3 = 0;  // its outer shell
  double dentin_core_volume_mm3 = 0;    // after the clearance
  double dentin_area_mm2 = 0;           // of the outer shell
  double moved_area_mm2 = 0;            // of the vertices that had to move (vertex areas)
  int dentin_vertices = 0, vertices_moved = 0;
  int vertices_merged = 0;  // collapsed where the push folded the mesh (a fine, sharp apex)
  double max_displacement_mm = 0, mean_displacement_mm = 0;  // over the moved vertices
  double min_thickness_before_mm = 0;  // least dentin-to-outer distance over the vertices
  double min_thickness_after_mm = 0;
  double max_thickness_increase_mm = 0;  // largest growth of a vertex's distance to the outer
  int iterations = 0;
};

struct PreparedTooth {
  TriangleMesh outer;  // the scene's enamel_mesh
  TriangleMesh core;   // the scene's dentin_mesh
  PrepareReport report;
};

// The boundary of the union of two closed solids that share a junction; false with *error when
// the result is not closed and outward (e.g. the junction vertices do not coincide).
bool OuterSurfaceOfUnion(const TriangleMesh& enamel, const TriangleMesh& dentin,
                         double weld_tolerance, TriangleMesh* outer, int* junction_pairs,
                         std::string* error);

// Moves the vertices of `dentin` that are closer than the clearance to `outer`, or outside it,
// inward until every vertex is inside at a distance of at least the clearance. Vertex order
// and triangles are kept unless the push folds the mesh (where it is finer than the clearance
// at a sharp tip): there the folded triangles' shortest edges are collapsed and the push
// repeated. Fills the displacement and thickness fields of *report.
bool InsetDentin(const TriangleMesh& outer, const TriangleMesh& dentin,
                 const PrepareOptions& options, TriangleMesh* core, PrepareReport* report,
                 std::string* error);

// Reads, checks and combines the solids (files: .stl, .ply or .obj). Every failure is the
// input's: the message names the file and the problem.
bool PrepareToothFromSolids(const std::string& enamel_path, const std::string& dentin_path,
                            const std::string& pulp_path, const PrepareOptions& options,
                            PreparedTooth* tooth, std::string* error);

}  // namespace ivory

#endif  // IVORY_PREPARE_TOOTH_FROM_SOLIDS_H_
