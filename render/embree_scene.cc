#include "render/embree_scene.h"

#include <glog/logging.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "model/constants.h"
#include "render/shading_normals.h"
#include "render/triangle_geometry.h"

namespace ivory {
namespace {

void EmbreeErrorHandler(void*, RTCError code, const char* message) {
  LOG(FATAL) << "Embree error " << static_cast<int>(code) << ": " << (message ? message : "");
}

struct PointQueryState {
  const std::vector<Eigen::Vector3d>* positions;
  bool nondegenerate = false;
  const TriangleMesh* mesh;
  unsigned geometry;
  Eigen::Vector3d p;
  const TriangleDistanceBound* bounds;
  DentinClosestPoint* result;
  double best;  // the nearest distance so far (the query radius at the start)
  bool found = false;
  DentinQueryCounts* counts = nullptr;
};

// Tests triangle `prim` against the nearest so far; true when it is nearer (state updated).
bool ConsiderDentinTriangle(PointQueryState* state, unsigned prim) {
  DentinQueryCounts* counts = state->counts;
  if (counts) ++counts->callbacks;
  const Eigen::Vector3i& tri = state->mesh->triangles[prim];
  const auto& pos = *state->positions;
  // Most triangles a query visits are farther than the nearest so far (the leaves' boxes stand
  // off the curved surface). First a lower bound of the distance from 32 bytes per triangle
  // (TriangleDistanceBound) rejects most of them without reading the vertices; the squared
  // distance, which is the full function's bit for bit, rejects most of the rest before forming
  // the closest point, its direction and barycentrics.
  // The margin keeps every triangle the full test below could accept (sqrt is monotone and
  // correctly rounded), so the result is exactly that of testing every triangle fully.
  if (state->bounds[prim].CannotBeNearer(state->p, state->best)) {
    if (counts) ++counts->rejected_by_bound;
    return false;
  }
  if (state->nondegenerate) {
    const double best = state->best;
    if (SquaredDistanceToTriangle(state->p, pos[tri[0]], pos[tri[1]], pos[tri[2]]) >=
        best * best * (1 + 1e-12)) {
      if (counts) ++counts->rejected_by_squared_distance;
      return false;
    }
  }
  const ClosestPointResult r =
      ClosestPointOnTriangle(state->p, pos[tri[0]], pos[tri[1]], pos[tri[2]]);
  if (r.distance >= state->best) return false;
  state->best = r.distance;
  DentinClosestPoint* out = state->result;
  out->distance = r.distance;
  out->point = r.point;
  out->direction = r.direction;
  out->triangle = static_cast<int>(prim);
  out->b[0] = r.b0;
  out->b[1] = r.b1;
  out->b[2] = r.b2;
  state->found = true;
  return true;
}

bool DentinPointQueryCallback(RTCPointQueryFunctionArguments* args) {
  auto* state = static_cast<PointQueryState*>(args->userPtr);
  if (args->geomID != state->geometry) return false;
  if (!ConsiderDentinTriangle(state, args->primID)) return false;
  // Round up so that float rounding never culls a triangle nearer by less than an ulp.
  args->query->radius = std::nextafter(static_cast<float>(state->best), 1e30f);
  return true;
}

// A candidate-grid cell's fill: every dentin triangle within `radius` of `p`, exactly.
struct GatherState {
  const std::vector<Eigen::Vector3d>* positions;
  const TriangleMesh* mesh;
  unsigned geometry;
  Eigen::Vector3d p;
  double radius;
  struct Within {
    double distance;
    int triangle;
    Eigen::Vector3d closest;
    bool operator<(const Within& o) const {
      return distance < o.distance || (distance == o.distance && triangle < o.triangle);
    }
  };
  std::vector<Within> within;
};

bool GatherDentinTriangles(RTCPointQueryFunctionArguments* args) {
  auto* state = static_cast<GatherState*>(args->userPtr);
  if (args->geomID != state->geometry) return false;
  const Eigen::Vector3i& tri = state->mesh->triangles[args->primID];
  const auto& pos = *state->positions;
  const ClosestPointResult r =
      ClosestPointOnTriangle(state->p, pos[tri[0]], pos[tri[1]], pos[tri[2]]);
  if (r.distance <= state->radius) {
    state->within.push_back({r.distance, static_cast<int>(args->primID), r.point});
  }
  return false;  // the radius stays: every triangle within it is wanted
}

// The float ray of origin + t dir, t in (t_min, t_max), with no hit yet.
RTCRayHit MakeRayHit(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir, double t_min,
                     double t_max) {
  RTCRayHit rh;
  rh.ray.org_x = static_cast<float>(origin.x());
  rh.ray.org_y = static_cast<float>(origin.y());
  rh.ray.org_z = static_cast<float>(origin.z());
  rh.ray.dir_x = static_cast<float>(dir.x());
  rh.ray.dir_y = static_cast<float>(dir.y());
  rh.ray.dir_z = static_cast<float>(dir.z());
  rh.ray.tnear = static_cast<float>(t_min);
  rh.ray.tfar = t_max >= std::numeric_limits<float>::max() ? std::numeric_limits<float>::infinity()
                                                           : static_cast<float>(t_max);
  rh.ray.time = 0.f;
  rh.ray.mask = 0xFFFFFFFFu;
  rh.ray.id = 0;
  rh.ray.flags = 0;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  return rh;
}

// IntersectAll's context: Embree hands the filter the context it was given, so the hit list
// rides behind the RTCIntersectContext it starts with.
struct AllHitsContext {
  RTCIntersectContext base;
  EmbreeScene::RawHit* hits = nullptr;
  int capacity = 0;
  int count = 0;  // hits seen (more than capacity: the list overflowed)
};

// Records the hit and rejects it, so that the traversal goes on to the ray's end.
void CollectEveryHit(const RTCFilterFunctionNArguments* args) {
  CHECK_EQ(args->N, 1u) << "IntersectAll traces single rays";
  auto* context =
      reinterpret_cast<AllHitsContext*>(const_cast<RTCIntersectContext*>(args->context));
  if (args->valid[0] == 0) return;
  if (context->count < context->capacity) {
    EmbreeScene::RawHit& h = context->hits[context->count];
    h.t = RTCRayN_tfar(args->ray, 1, 0);
    h.geometry = RTCHitN_geomID(args->hit, 1, 0);
    h.triangle = RTCHitN_primID(args->hit, 1, 0);
    h.u = RTCHitN_u(args->hit, 1, 0);
    h.v = RTCHitN_v(args->hit, 1, 0);
  }
  ++context->count;
  args->valid[0] = 0;
}

}  // namespace

EmbreeScene::EmbreeScene(const Scene& scene) {
  // MediumState and RegionResolver index fixed bit sets by geometry id: more meshes would write
  // past them. LoadScene rejects such scenes; a scene built in code must respect it too.
  CHECK_LE(2 * scene.teeth.size() + scene.gums.size() + scene.diffuse.size(),
           size_t(kMaxSceneMeshes))
      << "too many meshes for the renderer (LoadScene rejects such scenes)";
  // No "threads=N": Debian's Embree runs on TBB, and a thread count there becomes a process-wide
  // tbb::global_control that caps every arena of ours too (issue 12). Left unset, Embree shares
  // the process's TBB and our tile arenas decide the parallelism.
  device_ = rtcNewDevice(nullptr);
  CHECK(device_ != nullptr) << "rtcNewDevice failed: " << rtcGetDeviceError(nullptr);
  rtcSetDeviceErrorFunction(device_, EmbreeErrorHandler, nullptr);
  scene_ = rtcNewScene(device_);
  rtcSetSceneBuildQuality(scene_, RTC_BUILD_QUALITY_MEDIUM);
  rtcSetSceneFlags(scene_, RTC_SCENE_FLAG_ROBUST | RTC_SCENE_FLAG_CONTEXT_FILTER_FUNCTION);
  geometries_.reserve(2 * scene.teeth.size() + scene.gums.size() + scene.diffuse.size());
  blend_shapes_.resize(scene.teeth.size());
  for (int i = 0; i < static_cast<int>(scene.teeth.size()); ++i) {
    const Tooth& tooth = scene.teeth[i];
    tooth_enamel_geometry_.push_back(AddMesh(tooth.enamel_mesh, {SurfaceKind::kEnamel, i}));
    tooth_dentin_geometry_.push_back(AddMesh(tooth.dentin_mesh, {SurfaceKind::kDentin, i}));
    if (!tooth.dentin_modes.empty()) {
      std::vector<std::vector<Eigen::Vector3d>> modes;
      for (const TriangleMesh& m : tooth.dentin_modes) modes.push_back(m.positions);
      std::string error;
      CHECK(blend_shapes_[i].Init(tooth.dentin_mesh.positions, modes, &error))
          << "tooth " << tooth.name << ": " << error << " (the scene loader checks this)";
      // (Committed with the whole scene below.)
      if (tooth.dentin_weights.squaredNorm() > 0) DeformDentin(i, tooth.dentin_weights);
    }
  }
  for (int i = 0; i < static_cast<int>(scene.gums.size()); ++i) {
    AddMesh(scene.gums[i].mesh, {SurfaceKind::kGums, i});
  }
  for (int i = 0; i < static_cast<int>(scene.diffuse.size()); ++i) {
    AddMesh(scene.diffuse[i].mesh, {SurfaceKind::kDiffuse, i});
  }
  rtcCommitScene(scene_);
  dentin_queries_.resize(scene.teeth.size());
  for (int i = 0; i < static_cast<int>(scene.teeth.size()); ++i) BuildDentinQueryScene(i);
}

void EmbreeScene::BuildDentinQueryScene(int tooth) {
  Geometry& g = geometries_[tooth_dentin_geometry_[tooth]];
  DentinQueryScene& q = dentin_queries_[tooth];
  q.scene = rtcNewScene(device_);
  q.geometry = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_TRIANGLE);
  rtcSetSharedGeometryBuffer(q.geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                             g.float_positions.data(), 0, 3 * sizeof(float), g.positions.size());
  unsigned* indices = static_cast<unsigned*>(
      rtcSetNewGeometryBuffer(q.geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                              3 * sizeof(unsigned), g.mesh->triangles.size()));
  for (size_t t = 0; t < g.mesh->triangles.size(); ++t) {
    for (int k = 0; k < 3; ++k) indices[3 * t + k] = static_cast<unsigned>(g.mesh->triangles[t][k]);
  }
  q.nondegenerate = NoDegenerateTriangle(g);
  ComputeTriangleBounds(g, &q.bounds);
  rtcSetGeometryBuildQuality(q.geometry, RTC_BUILD_QUALITY_REFIT);
  rtcCommitGeometry(q.geometry);
  rtcAttachGeometryByID(q.scene, q.geometry, static_cast<unsigned>(tooth_dentin_geometry_[tooth]));
  rtcCommitScene(q.scene);
}

bool EmbreeScene::NoDegenerateTriangle(const Geometry& g) {
  for (const Eigen::Vector3i& t : g.mesh->triangles) {
    if (IsDegenerateTriangle(g.positions[t[0]], g.positions[t[1]], g.positions[t[2]])) {
      return false;
    }
  }
  return true;
}

void EmbreeScene::ComputeTriangleBounds(const Geometry& g,
                                        std::vector<TriangleDistanceBound>* bounds) {
  bounds->resize(g.mesh->triangles.size());
  for (size_t t = 0; t < bounds->size(); ++t) {
    const Eigen::Vector3i& tri = g.mesh->triangles[t];
    const Eigen::Vector3d& a = g.positions[tri[0]];
    const Eigen::Vector3d& b = g.positions[tri[1]];
    const Eigen::Vector3d& c = g.positions[tri[2]];
    (*bounds)[t] = TriangleDistanceBound(a, b, c);
  }
}

EmbreeScene::~EmbreeScene() {
  for (DentinQueryScene& q : dentin_queries_) {
    if (q.geometry) rtcReleaseGeometry(q.geometry);
    if (q.scene) rtcReleaseScene(q.scene);
  }
  for (Geometry& g : geometries_) rtcReleaseGeometry(g.handle);
  if (scene_) rtcReleaseScene(scene_);
  if (device_) rtcReleaseDevice(device_);
}

int EmbreeScene::AddMesh(const TriangleMesh& mesh, GeometryInfo info) {
  Geometry g;
  g.info = info;
  g.mesh = &mesh;
  g.positions = mesh.positions;
  // Embree may read 16 bytes at the last vertex: one float of padding.
  g.float_positions.resize(3 * mesh.positions.size() + 1, 0.f);
  for (size_t v = 0; v < mesh.positions.size(); ++v) {
    for (int k = 0; k < 3; ++k) {
      g.float_positions[3 * v + k] = static_cast<float>(mesh.positions[v][k]);
    }
  }
  g.handle = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_TRIANGLE);
  rtcSetSharedGeometryBuffer(g.handle, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                             g.float_positions.data(), 0, 3 * sizeof(float), mesh.positions.size());
  unsigned* indices = static_cast<unsigned*>(
      rtcSetNewGeometryBuffer(g.handle, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                              3 * sizeof(unsigned), mesh.triangles.size()));
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    for (int k = 0; k < 3; ++k) indices[3 * t + k] = static_cast<unsigned>(mesh.triangles[t][k]);
  }
  if (info.kind == SurfaceKind::kDentin) {
    rtcSetGeometryBuildQuality(g.handle, RTC_BUILD_QUALITY_REFIT);
  }
  // The thin dielectric layers reflect the beauty pass's highlights: smooth them. (The dentin
  // is index-matched, so nothing there is shaded; diffuse proxies keep their facets.)
  if (info.kind == SurfaceKind::kEnamel || info.kind == SurfaceKind::kGums) {
    g.vertex_normals = AngleWeightedVertexNormals(mesh.positions, mesh.triangles);
  }
  rtcCommitGeometry(g.handle);
  const unsigned id = rtcAttachGeometry(scene_, g.handle);
  CHECK_EQ(id, geometries_.size()) << "Embree geometry IDs must be consecutive";
  geometries_.push_back(std::move(g));
  return static_cast<int>(id);
}

void EmbreeScene::SetDentinWeights(int tooth, const Eigen::Vector3d& weights) {
  SetDentinWeights({{tooth, weights}});
}

void EmbreeScene::SetDentinWeights(const std::vector<std::pair<int, Eigen::Vector3d>>& moves) {
  bool moved = false;
  for (const auto& [tooth, weights] : moves) moved = DeformDentin(tooth, weights) || moved;
  if (moved && scene_ != nullptr) rtcCommitScene(scene_);
}

bool EmbreeScene::DeformDentin(int tooth, const Eigen::Vector3d& weights) {
  Geometry& g = geometries_[tooth_dentin_geometry_[tooth]];
  const DentinBlendShape& shape = blend_shapes_[tooth];
  if (shape.num_modes() == 0) return false;
  shape.Deform(weights, &g.positions);
  for (size_t v = 0; v < g.positions.size(); ++v) {
    for (int k = 0; k < 3; ++k) {
      g.float_positions[3 * v + k] = static_cast<float>(g.positions[v][k]);
    }
  }
  rtcUpdateGeometryBuffer(g.handle, RTC_BUFFER_TYPE_VERTEX, 0);
  rtcCommitGeometry(g.handle);
  if (tooth < static_cast<int>(dentin_queries_.size()) && dentin_queries_[tooth].scene) {
    DentinQueryScene& q = dentin_queries_[tooth];
    q.nondegenerate = NoDegenerateTriangle(g);
    ComputeTriangleBounds(g, &q.bounds);
    rtcUpdateGeometryBuffer(q.geometry, RTC_BUFFER_TYPE_VERTEX, 0);
    rtcCommitGeometry(q.geometry);
    rtcCommitScene(q.scene);
    if (q.grid) ResetDentinCandidateGrid(tooth);
  }
  return true;
}

void EmbreeScene::EnableDentinCandidateGrids(double radius, double cell) {
  if (cell <= 0) cell = kDefaultGridCellPerRadius * radius;
  CHECK(radius > 0) << "radius " << radius;
  for (int tooth = 0; tooth < static_cast<int>(dentin_queries_.size()); ++tooth) {
    DentinQueryScene& q = dentin_queries_[tooth];
    if (geometries_[tooth_dentin_geometry_[tooth]].mesh->triangles.empty()) continue;
    q.grid_radius = radius;
    q.grid_cell = cell;
    ResetDentinCandidateGrid(tooth);
  }
}

void EmbreeScene::ResetDentinCandidateGrid(int tooth) {
  DentinQueryScene& q = dentin_queries_[tooth];
  const Geometry& g = geometries_[tooth_dentin_geometry_[tooth]];
  Eigen::AlignedBox3d box;
  for (const Eigen::Vector3d& v : g.positions) box.extend(v);
  // Beyond the radius of the dentin's box no query finds a triangle (they traverse, and Embree
  // culls at once).
  const double grow = q.grid_radius * (1 + 1e-6) + 1e-6;
  box.min().array() -= grow;
  box.max().array() += grow;
  // At most 512 cells along the longest side (2 MB of brick pointers), and 2^22 listed triangles
  // (50 MB; a cell lists ~100–200 and the ball's 2 mm shell has ~7,000 cells of 0.4 mm).
  const double cell = std::max(q.grid_cell, box.sizes().maxCoeff() / 512);
  q.grid = std::make_unique<DentinCandidateGrid>(box, cell, int64_t{1} << 22);
}

bool EmbreeScene::Intersect(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir, double t_min,
                            double t_max, SurfaceHit* hit) const {
  if (ray_log_) LogRay(origin, dir, t_min, t_max, 0);
  RawHit raw;
  if (!IntersectUnrefined(origin, dir, t_min, t_max, &raw)) return false;
  RefineHit(origin, dir, raw, hit);
  return true;
}

bool EmbreeScene::IntersectUnrefined(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir,
                                     double t_min, double t_max, RawHit* raw) const {
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  RTCRayHit rh = MakeRayHit(origin, dir, t_min, t_max);
  rtcIntersect1(scene_, &context, &rh);
  if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return false;
  *raw = RawHit{rh.ray.tfar, rh.hit.geomID, rh.hit.primID, rh.hit.u, rh.hit.v};
  return true;
}

void EmbreeScene::LogRay(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir, double t_min,
                         double t_max, int capacity) const {
  std::lock_guard<std::mutex> lock(ray_log_->mutex);
  ray_log_->rays.push_back(LoggedRay{origin, dir, t_min, t_max, capacity});
}

int EmbreeScene::IntersectAll(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir,
                              double t_min, double t_max, RawHit* hits, int capacity) const {
  if (ray_log_) LogRay(origin, dir, t_min, t_max, capacity);
  AllHitsContext context;
  rtcInitIntersectContext(&context.base);
  context.base.filter = CollectEveryHit;
  context.hits = hits;
  context.capacity = capacity;
  RTCRayHit rh = MakeRayHit(origin, dir, t_min, t_max);
  rtcIntersect1(scene_, &context.base, &rh);
  return context.count > capacity ? -1 : context.count;
}

void EmbreeScene::RefineHit(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir,
                            const RawHit& raw, SurfaceHit* hit) const {
  const Geometry& g = geometries_[raw.geometry];
  const Eigen::Vector3i& tri = g.mesh->triangles[raw.triangle];
  const Eigen::Vector3d& v0 = g.positions[tri[0]];
  const Eigen::Vector3d& v1 = g.positions[tri[1]];
  const Eigen::Vector3d& v2 = g.positions[tri[2]];
  RayTriangleHit refined;
  // Re-intersect the hit triangle in double precision. A float hit on an edge may fall just
  // outside the triangle in double arithmetic: then intersect its plane, so that t stays a
  // smooth function of the vertices, and clamp the barycentrics.
  const double slack = 1e-3 * (1.0 + raw.t);
  if (!IntersectRayTriangle(origin, dir, v0, v1, v2, raw.t - slack, raw.t + slack, &refined)) {
    if (!IntersectRayTrianglePlane(origin, dir, v0, v1, v2, &refined)) {
      refined.t = raw.t;
      refined.b1 = raw.u;
      refined.b2 = raw.v;
      refined.b0 = 1.0 - raw.u - raw.v;
    }
    refined.b0 = std::max(0.0, refined.b0);
    refined.b1 = std::max(0.0, refined.b1);
    refined.b2 = std::max(0.0, refined.b2);
    const double sum = refined.b0 + refined.b1 + refined.b2;
    refined.b0 /= sum;
    refined.b1 /= sum;
    refined.b2 /= sum;
  }
  hit->t = refined.t;
  hit->b[0] = refined.b0;
  hit->b[1] = refined.b1;
  hit->b[2] = refined.b2;
  hit->position = origin + hit->t * dir;
  hit->normal = TriangleNormal(v0, v1, v2).normalized();
  hit->geometry = static_cast<int>(raw.geometry);
  hit->triangle = static_cast<int>(raw.triangle);
  if (g.mesh->has_uvs()) {
    hit->uv = hit->b[0] * g.mesh->uvs[tri[0]] + hit->b[1] * g.mesh->uvs[tri[1]] +
              hit->b[2] * g.mesh->uvs[tri[2]];
  } else {
    hit->uv.setZero();
  }
}

Eigen::Vector3d EmbreeScene::ShadingNormal(const SurfaceHit& hit) const {
  const Geometry& g = geometries_[hit.geometry];
  if (g.vertex_normals.empty()) return hit.normal;
  return InterpolateVertexNormal(g.vertex_normals, g.mesh->triangles[hit.triangle], hit.b,
                                 hit.normal);
}

void EmbreeScene::SetVertexNormals(int geometry, std::vector<Eigen::Vector3d> normals) {
  Geometry& g = geometries_[geometry];
  CHECK(normals.empty() || normals.size() == g.positions.size())
      << "geometry " << geometry << ": " << normals.size() << " vertex normals for "
      << g.positions.size() << " vertices";
  g.vertex_normals = std::move(normals);
}

bool EmbreeScene::ClosestDentinPoint(int tooth, const Eigen::Vector3d& p, double radius,
                                     DentinClosestPoint* result, DentinQueryCounts* counts) const {
  const DentinQueryScene& q = dentin_queries_[tooth];
  if (q.grid && radius == q.grid_radius) {
    const int64_t cell = q.grid->CellIndex(p);
    if (cell >= 0) {
      const DentinCandidateGrid::Candidates* list = q.grid->Find(cell);
      DentinCandidateGrid::Candidates own;
      if (!list) {
        own = CellCandidates(tooth, cell);
        if (counts) ++counts->grid_fills;
        list = q.grid->Insert(cell, &own);
        if (!list) list = &own;  // over the budget: this query's own
      }
      if (counts) ++counts->grid_queries;
      return ClosestDentinPointFrom(tooth, p, radius, list, q.grid->CellCentre(cell), result,
                                    counts);
    }
  }
  return ClosestDentinPointFrom(tooth, p, radius, nullptr, p, result, counts);
}

DentinCandidateGrid::Candidates EmbreeScene::CellCandidates(int tooth, int64_t cell) const {
  const DentinQueryScene& q = dentin_queries_[tooth];
  const Eigen::Vector3d c = q.grid->CellCentre(cell);
  const double h = q.grid->half_diagonal();
  // d(c), if any point of the cell can be within the radius: d(p) ≤ R means d(c) ≤ R + h.
  DentinClosestPoint nearest;
  const double reach = (q.grid_radius + h) * (1 + 1e-6) + 1e-5 * (1 + c.cwiseAbs().maxCoeff());
  if (!ClosestDentinPointFrom(tooth, c, reach, nullptr, c, &nearest, nullptr)) return {};
  // The nearest triangle of any p in the cell with d(p) ≤ R is within min(d(c) + h, R) + h of c
  // (dentin_candidate_grid.h). Embree culls in float: its radius gets a margin, the exact test
  // below none but rounding's.
  const double gather = (std::min(nearest.distance + h, q.grid_radius) + h) * (1 + 1e-9) + 1e-12;
  const int geometry = tooth_dentin_geometry_[tooth];
  GatherState state;
  state.positions = &geometries_[geometry].positions;
  state.mesh = geometries_[geometry].mesh;
  state.geometry = static_cast<unsigned>(geometry);
  state.p = c;
  state.radius = gather;
  RTCPointQuery query;
  query.x = static_cast<float>(c.x());
  query.y = static_cast<float>(c.y());
  query.z = static_cast<float>(c.z());
  query.radius = static_cast<float>(gather * (1 + 1e-5) + 1e-5 * (1 + c.cwiseAbs().maxCoeff()));
  query.time = 0.f;
  RTCPointQueryContext context;
  rtcInitPointQueryContext(&context);
  rtcPointQuery(q.scene, &query, &context, GatherDentinTriangles, &state);
  // Nearest the centre first: the query's nearest so far then shrinks at once and the distance
  // bounds reject most of the rest. (The order is fixed by the centre alone: deterministic.)
  std::sort(state.within.begin(), state.within.end());
  DentinCandidateGrid::Candidates list;
  list.triangles.resize(state.within.size());
  list.bounds.resize(state.within.size());
  for (size_t i = 0; i < state.within.size(); ++i) {
    const GatherState::Within& w = state.within[i];
    const float f = static_cast<float>(w.distance);
    DentinCandidateGrid::Candidate& b = list.bounds[i];
    b.distance = f > w.distance ? std::nextafter(f, 0.f) : f;
    const Eigen::Vector3d n = w.closest - c;
    const double norm = n.norm();
    // Nearer than 1e-5 of the coordinates the direction could be rounding's (and the bound,
    // |c − T| ≈ 0, is of no use): no half-space. Its distance is stored as 0, for with a zero
    // direction the query's test reads |c − T| − 0, which is not a bound (|c − T| − |p − c| is):
    // 0 is one, and the stop stays valid (it needs stored ≤ true distances, true ones ascending).
    if (norm > 1e-5 * (1 + c.cwiseAbs().maxCoeff())) {
      for (int k = 0; k < 3; ++k) b.direction[k] = static_cast<float>(n[k] / norm);
    } else {
      b.distance = 0;
    }
    list.triangles[i] = w.triangle;
  }
  // The cone of the directions: about their mean, as wide as the widest (in double from the
  // float directions, with 1e-6 for their rounding); none if an entry has no direction.
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  bool every = !list.bounds.empty();
  for (const DentinCandidateGrid::Candidate& b : list.bounds) {
    const Eigen::Vector3d n(b.direction[0], b.direction[1], b.direction[2]);
    if (n.squaredNorm() == 0) every = false;
    mean += n;
  }
  if (every && mean.norm() > 1e-3 * list.bounds.size()) {
    list.axis = mean.normalized();
    double widest = 0;
    for (const DentinCandidateGrid::Candidate& b : list.bounds) {
      const Eigen::Vector3d n =
          Eigen::Vector3d(b.direction[0], b.direction[1], b.direction[2]).normalized();
      widest = std::max(widest, std::acos(std::clamp(n.dot(list.axis), -1.0, 1.0)));
    }
    list.cos_angle = std::cos(std::min(kPi, widest + 1e-6));
  }
  return list;
}

bool EmbreeScene::ClosestDentinPointFrom(int tooth, const Eigen::Vector3d& p, double radius,
                                         const DentinCandidateGrid::Candidates* candidates,
                                         const Eigen::Vector3d& centre, DentinClosestPoint* result,
                                         DentinQueryCounts* counts) const {
  const int geometry = tooth_dentin_geometry_[tooth];
  PointQueryState state;
  state.positions = &geometries_[geometry].positions;
  state.nondegenerate = dentin_queries_[tooth].nondegenerate;
  state.mesh = geometries_[geometry].mesh;
  state.geometry = static_cast<unsigned>(geometry);
  state.p = p;
  state.bounds = dentin_queries_[tooth].bounds.data();
  state.result = result;
  state.best = radius;
  state.counts = counts;
  if (counts) ++counts->queries;
  if (candidates) {
    // |p − T| ≥ |c − T| − |p − c|, or − reach with the directions' cone: past the first
    // candidate whose bound reaches the nearest so far, none can be nearer (the margins cover the
    // rounding of both distances; the cone cuts the entries read by a third on the ball). Before
    // that, the half-space bound |p − T| ≥ |c − T| − u·n (Candidate) passes over ~90 % of the
    // listed triangles without reading them (bench/README.md). Its dot product is in float: u and n
    // are rounded to float (relative 6e-8; n is unit to 2e-7 and, from a closest point exact to
    // 1e-12 of the coordinates at |c − T| > 1e-5 of them, in direction to 1e-7) and the dot
    // product adds 3 roundings, which 4e-6 |u| covers.
    const Eigen::Vector3d u = p - centre;
    const double offset = u.norm() * (1 + 1e-12) + 1e-12;
    const float ux = static_cast<float>(u.x()), uy = static_cast<float>(u.y()),
                uz = static_cast<float>(u.z());
    const double slack = 4e-6 * offset + 1e-12 * (1 + centre.cwiseAbs().maxCoeff());
    // The stop: every remaining entry's half-space bound is at least its |c − T| − reach, with
    // reach = max over the directions' cone of u·n (≤ |u|), rounded up.
    double reach = offset;
    if (candidates->cos_angle > -1 && offset > 0) {
      const double cos_phi = std::clamp(u.dot(candidates->axis) / offset, -1.0, 1.0);
      if (cos_phi < candidates->cos_angle) {  // u outside the cone: the nearest direction in it
        const double sin_phi = std::sqrt(std::max(0.0, 1 - cos_phi * cos_phi));
        const double cos_a = candidates->cos_angle;
        const double sin_a = std::sqrt(std::max(0.0, 1 - cos_a * cos_a));
        reach = std::min(offset, offset * (cos_phi * cos_a + sin_phi * sin_a) + 1e-9 * offset);
      }
    }
    reach += slack;
    const size_t n = candidates->triangles.size();
    const DentinCandidateGrid::Candidate* bounds = candidates->bounds.data();
    for (size_t i = 0; i < n; ++i) {
      const DentinCandidateGrid::Candidate& b = bounds[i];
      const double d = b.distance * (1 - 1e-12);
      if (d - reach >= state.best * (1 + 1e-12)) break;
      const float along = b.direction[0] * ux + b.direction[1] * uy + b.direction[2] * uz;
      if (d - along - slack >= state.best * (1 + 1e-12)) {
        if (counts) ++counts->rejected_by_half_space;
        continue;
      }
      ConsiderDentinTriangle(&state, static_cast<unsigned>(candidates->triangles[i]));
    }
    return state.found;
  }
  RTCPointQuery query;
  query.x = static_cast<float>(p.x());
  query.y = static_cast<float>(p.y());
  query.z = static_cast<float>(p.z());
  query.radius = static_cast<float>(radius);
  query.time = 0.f;
  RTCPointQueryContext context;
  rtcInitPointQueryContext(&context);
  rtcPointQuery(dentin_queries_[tooth].scene, &query, &context, DentinPointQueryCallback, &state);
  return state.found;
}

}  // namespace ivory
