// The Embree scene of a capture: every mesh as one triangle geometry, geometry IDs mapped to
// (object, surface kind), hits refined in double precision, deformable dentin (blend shape
// weights, refit), closest-point queries against the dentin (ARCHITECTURE.md §3), and the smooth
// shading normals of the dielectric boundaries for the beauty pass.
#ifndef IVORY_RENDER_EMBREE_SCENE_H_
#define IVORY_RENDER_EMBREE_SCENE_H_

#include <embree3/rtcore.h>

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include "data/scene.h"
#include "model/dentin_blend_shape.h"
#include "render/dentin_candidate_grid.h"
#include "render/triangle_geometry.h"

namespace ivory {

enum class SurfaceKind { kEnamel, kDentin, kGums, kDiffuse };

struct GeometryInfo {
  SurfaceKind kind;
  int object;  // index into scene.teeth, scene.gums or scene.diffuse
};

struct SurfaceHit {
  double t = 0;              // distance along the (unit) ray direction
  Eigen::Vector3d position;  // origin + t * direction
  Eigen::Vector3d normal;    // unit geometric normal, outward for closed meshes
  Eigen::Vector2d uv = Eigen::Vector2d::Zero();
  double b[3] = {0, 0, 0};  // barycentrics of the triangle's vertices
  int geometry = -1;
  int triangle = -1;
};

struct DentinClosestPoint {
  double distance = 0;
  Eigen::Vector3d point;
  Eigen::Vector3d direction = Eigen::Vector3d::Zero();  // unit (p − point) / distance
  int triangle = -1;
  double b[3] = {0, 0, 0};
};

// What one closest-point query did, for tests and benchmarks of its rejections: the triangles
// Embree's traversal handed to the callback, those the distance bound rejected, and those the
// squared distance rejected (the rest formed a closest point).
struct DentinQueryCounts {
  uint64_t queries = 0;
  uint64_t callbacks = 0;
  uint64_t rejected_by_bound = 0;
  uint64_t rejected_by_squared_distance = 0;
  uint64_t grid_queries = 0;  // answered from a candidate grid's cell (of `queries`)
  uint64_t grid_fills = 0;    // cells filled (each two traversals more)
  // listed triangles a grid query passed over by their half-space bound (not in `callbacks`)
  uint64_t rejected_by_half_space = 0;
};

class EmbreeScene {
 public:
  explicit EmbreeScene(const Scene& scene);
  ~EmbreeScene();
  EmbreeScene(const EmbreeScene&) = delete;
  EmbreeScene& operator=(const EmbreeScene&) = delete;

  // Nearest surface along origin + t dir, t in (t_min, t_max); dir must be unit length.
  // The hit is refined in double precision against the hit triangle. Thread-safe.
  bool Intersect(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir, double t_min,
                 double t_max, SurfaceHit* hit) const;

  // Every surface crossing of origin + t dir, t in (t_min, t_max), from one traversal: the
  // shadow rays' transmittance needs all of them, and one traversal that collects them costs
  // less than one nearest-hit query per crossing. Unrefined, in Embree's order (not sorted).
  // Returns the count, or -1 when there are more than `capacity` (then `hits` is incomplete).
  // Thread-safe.
  struct RawHit {
    float t;
    unsigned geometry, triangle;
    float u, v;
  };
  int IntersectAll(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir, double t_min,
                   double t_max, RawHit* hits, int capacity) const;
  // The hit of Intersect for `raw` on the ray origin + t dir: refined in double precision.
  void RefineHit(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir, const RawHit& raw,
                 SurfaceHit* hit) const;
  // Intersect's traversal without its refinement: the float hit as Embree reports it.
  bool IntersectUnrefined(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir, double t_min,
                          double t_max, RawHit* raw) const;

  // What a pass asks of Embree, for bench/render_bench's replay of it: the pass's own rays
  // without the tracer's work between them, whose rate bounds the pass's ratio to Embree's raw
  // rate. While a log is set, every Intersect and IntersectAll appends its ray (under the log's
  // mutex, so from any thread, in the threads' interleaving; for benchmarks only).
  struct LoggedRay {
    Eigen::Vector3d origin, dir;
    double t_min = 0, t_max = 0;
    int capacity = 0;  // IntersectAll's; 0 for Intersect
  };
  struct RayLog {
    std::mutex mutex;
    std::vector<LoggedRay> rays;
  };
  void set_ray_log(RayLog* log) { ray_log_ = log; }

  // Closest point of tooth `tooth`'s dentin surface to p within `radius`. Thread-safe.
  // With `counts`, adds what the query did to it.
  bool ClosestDentinPoint(int tooth, const Eigen::Vector3d& p, double radius,
                          DentinClosestPoint* result, DentinQueryCounts* counts = nullptr) const;

  // From now on, queries of radius `radius` (the blend's cut-off) are answered from per-tooth
  // candidate grids (DentinCandidateGrid) with cells of edge `cell` (≤ 0: radius / 5): the exact
  // nearest distance, as the traversal's (an exact tie may pick another triangle with the same
  // closest point), from a list read in order instead of a BVH traversal. The default cell
  // was the fastest of edges 0.17–1.3 mm on bench/cycles_scenes' ball and incisor at 32–64 spp
  // (radius 2 mm; bench/README.md). Not thread-safe with respect to queries.
  static constexpr double kDefaultGridCellPerRadius = 0.2;
  void EnableDentinCandidateGrids(double radius, double cell = 0);

  // Deforms tooth `tooth`'s dentin to D(c) (paper eq. 5) and refits the BVH. Not thread-safe
  // with respect to queries.
  void SetDentinWeights(int tooth, const Eigen::Vector3d& weights);
  // The same for several teeth (tooth, weights) with one commit of the scene: each commit
  // rebuilds the whole scene's top level, so moving the jaw's 14 dentins one by one takes 252 ms
  // against 26.9 ms at once (render_bench BM_SetDentinWeights/14/0 and /14/1).
  void SetDentinWeights(const std::vector<std::pair<int, Eigen::Vector3d>>& moves);

  int num_geometries() const { return static_cast<int>(geometries_.size()); }
  // The committed Embree scene, for benchmarks of Embree's raw ray rate.
  RTCScene handle() const { return scene_; }
  const GeometryInfo& info(int geometry) const { return geometries_[geometry].info; }
  int enamel_geometry(int tooth) const { return tooth_enamel_geometry_[tooth]; }
  int dentin_geometry(int tooth) const { return tooth_dentin_geometry_[tooth]; }
  const std::vector<Eigen::Vector3d>& positions(int geometry) const {
    return geometries_[geometry].positions;
  }
  const TriangleMesh& mesh(int geometry) const { return *geometries_[geometry].mesh; }
  const DentinBlendShape& blend_shape(int tooth) const { return blend_shapes_[tooth]; }

  // The beauty pass's smooth normal at `hit` (unit, on the outward side like hit.normal): the
  // hit triangle's vertex normals interpolated at its barycentrics. Enamel and gums have vertex
  // normals (AngleWeightedVertexNormals at construction); the dentin (index-matched, deformed
  // by the fit) and diffuse surfaces have none and get hit.normal. The image and gradient
  // passes must not call this: their derivatives are those of the faceted surface.
  Eigen::Vector3d ShadingNormal(const SurfaceHit& hit) const;
  // Per-vertex shading normals of `geometry` (empty: none).
  const std::vector<Eigen::Vector3d>& vertex_normals(int geometry) const {
    return geometries_[geometry].vertex_normals;
  }
  // Replaces them (unit, one per vertex, or empty for none): for tests that perturb them.
  void SetVertexNormals(int geometry, std::vector<Eigen::Vector3d> normals);

 private:
  // SetDentinWeights without the commit of the whole scene; false for a dentin without modes.
  bool DeformDentin(int tooth, const Eigen::Vector3d& weights);

  struct Geometry {
    GeometryInfo info;
    const TriangleMesh* mesh;                     // topology and UVs
    std::vector<Eigen::Vector3d> positions;       // current (deformed) positions, double
    std::vector<float> float_positions;           // Embree's copy (+ padding)
    std::vector<Eigen::Vector3d> vertex_normals;  // beauty-pass shading normals, or empty
    RTCGeometry handle = nullptr;
  };
  int AddMesh(const TriangleMesh& mesh, GeometryInfo info);

  // A second Embree geometry over the same vertex and index data, alone in a per-tooth scene:
  // closest-point queries then traverse the dentin only (in the shared scene they would visit
  // every enamel triangle within the cut-off radius).
  struct DentinQueryScene {
    RTCScene scene = nullptr;
    RTCGeometry geometry = nullptr;
    // No triangle of the current dentin is degenerate: the query's callback may then reject a
    // triangle by its squared distance alone (SquaredDistanceToTriangle). Kept with the
    // positions by SetDentinWeights.
    bool nondegenerate = false;
    // Lower bounds of the distance to each triangle (TriangleDistanceBound), kept with the
    // positions by SetDentinWeights.
    std::vector<TriangleDistanceBound> bounds;
    // Candidate lists for queries of radius grid_radius (EnableDentinCandidateGrids), rebuilt
    // empty whenever the dentin moves; null: every query traverses.
    std::unique_ptr<DentinCandidateGrid> grid;
    double grid_radius = 0;
    double grid_cell = 0;
  };
  void ResetDentinCandidateGrid(int tooth);
  // The query from `candidates` (a cell of centre `centre`), or by traversal when null.
  bool ClosestDentinPointFrom(int tooth, const Eigen::Vector3d& p, double radius,
                              const DentinCandidateGrid::Candidates* candidates,
                              const Eigen::Vector3d& centre, DentinClosestPoint* result,
                              DentinQueryCounts* counts) const;
  DentinCandidateGrid::Candidates CellCandidates(int tooth, int64_t cell) const;
  static void ComputeTriangleBounds(const Geometry& g, std::vector<TriangleDistanceBound>* bounds);
  static bool NoDegenerateTriangle(const Geometry& g);
  void BuildDentinQueryScene(int tooth);
  void LogRay(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir, double t_min, double t_max,
              int capacity) const;

  RTCDevice device_ = nullptr;
  RTCScene scene_ = nullptr;
  std::vector<DentinQueryScene> dentin_queries_;
  std::vector<Geometry> geometries_;
  std::vector<int> tooth_enamel_geometry_;
  std::vector<int> tooth_dentin_geometry_;
  std::vector<DentinBlendShape> blend_shapes_;
  RayLog* ray_log_ = nullptr;
};

}  // namespace ivory

#endif  // IVORY_RENDER_EMBREE_SCENE_H_
