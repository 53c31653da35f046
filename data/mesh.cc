#include "data/mesh.h"

#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <assimp/Importer.hpp>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <numeric>
#include <string_view>
#include <unordered_map>

#include "data/file_util.h"

namespace ivory {
namespace {

// ---------------------------------------------------------------------------------------------
// Exact-value keys, for welding vertices and for the topology check.

template <int N>
struct ExactKey {
  std::array<uint64_t, N> bits;
  bool operator==(const ExactKey& o) const { return bits == o.bits; }
};

template <int N>
struct ExactKeyHash {
  size_t operator()(const ExactKey<N>& k) const {
    uint64_t h = 0x9e3779b97f4a7c15ull;
    for (uint64_t b : k.bits) {
      h ^= b + 0x9e3779b97f4a7c15ull + (h << 6) + (h >> 2);
      h *= 0xff51afd7ed558ccdull;
    }
    return static_cast<size_t>(h ^ (h >> 33));
  }
};

uint64_t Bits(double v) {
  v += 0.0;  // -0 and +0 are the same position: adding +0 turns -0 into +0.
  uint64_t b;
  std::memcpy(&b, &v, sizeof b);
  return b;
}

ExactKey<3> PositionKey(const Eigen::Vector3d& p) {
  return {{Bits(p.x()), Bits(p.y()), Bits(p.z())}};
}

ExactKey<5> PositionUvKey(const Eigen::Vector3d& p, const Eigen::Vector2d& uv) {
  return {{Bits(p.x()), Bits(p.y()), Bits(p.z()), Bits(uv.x()), Bits(uv.y())}};
}

// canon[v] = the smallest vertex index at exactly the position of v. Topology is judged on these
// indices so that UV seams (same position, different UV) do not open the surface.
std::vector<int> CanonicalPositionIndices(const TriangleMesh& mesh) {
  std::unordered_map<ExactKey<3>, int, ExactKeyHash<3>> first;
  first.reserve(mesh.positions.size() * 2);
  std::vector<int> canon(mesh.positions.size());
  for (int v = 0; v < mesh.num_vertices(); ++v) {
    canon[v] = first.emplace(PositionKey(mesh.positions[v]), v).first->second;
  }
  return canon;
}

// Joins vertices with identical position (and UV when the mesh has UVs), keeping the first
// occurrence of each, so a mesh without duplicates keeps its vertex order exactly.
void WeldVertices(TriangleMesh* mesh) {
  const int n = mesh->num_vertices();
  std::vector<int> remap(n);
  std::vector<Eigen::Vector3d> positions;
  std::vector<Eigen::Vector2d> uvs;
  positions.reserve(n);
  if (mesh->has_uvs()) {
    std::unordered_map<ExactKey<5>, int, ExactKeyHash<5>> first;
    first.reserve(n * 2);
    for (int v = 0; v < n; ++v) {
      auto [it, inserted] = first.emplace(PositionUvKey(mesh->positions[v], mesh->uvs[v]),
                                          static_cast<int>(positions.size()));
      if (inserted) {
        positions.push_back(mesh->positions[v]);
        uvs.push_back(mesh->uvs[v]);
      }
      remap[v] = it->second;
    }
  } else {
    std::unordered_map<ExactKey<3>, int, ExactKeyHash<3>> first;
    first.reserve(n * 2);
    for (int v = 0; v < n; ++v) {
      auto [it, inserted] =
          first.emplace(PositionKey(mesh->positions[v]), static_cast<int>(positions.size()));
      if (inserted) positions.push_back(mesh->positions[v]);
      remap[v] = it->second;
    }
  }
  if (static_cast<int>(positions.size()) == n) return;  // nothing to join
  for (Eigen::Vector3i& t : mesh->triangles) {
    for (int k = 0; k < 3; ++k) t[k] = remap[t[k]];
  }
  mesh->positions = std::move(positions);
  mesh->uvs = std::move(uvs);
}

std::string FormatPoint(const Eigen::Vector3d& p) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "(%.9g, %.9g, %.9g)", p.x(), p.y(), p.z());
  return buf;
}

std::string LowerExtension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

// ---------------------------------------------------------------------------------------------
// OBJ reader. Our own rather than Assimp's: Assimp stores positions as float (they would not
// survive a round trip) and renumbers vertices in face-corner order, while the dentin blend
// shapes need the file's vertex order kept.

bool ParseDouble(std::string_view s, double* v) {
  if (!s.empty() && s[0] == '+') s.remove_prefix(1);
  const char* end = s.data() + s.size();
  auto [ptr, ec] = std::from_chars(s.data(), end, *v);
  return ec == std::errc() && ptr == end && std::isfinite(*v);
}

bool ParseInt(std::string_view s, long long* v) {
  if (!s.empty() && s[0] == '+') s.remove_prefix(1);
  const char* end = s.data() + s.size();
  auto [ptr, ec] = std::from_chars(s.data(), end, *v);
  return ec == std::errc() && ptr == end;
}

void SplitWhitespace(std::string_view line, std::vector<std::string_view>* tokens) {
  tokens->clear();
  size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && std::isspace(static_cast<unsigned char>(line[i]))) ++i;
    size_t j = i;
    while (j < line.size() && !std::isspace(static_cast<unsigned char>(line[j]))) ++j;
    if (j > i) tokens->push_back(line.substr(i, j - i));
    i = j;
  }
}

bool ReadObj(const std::string& path, const std::string& text, TriangleMesh* mesh,
             std::string* error) {
  struct Corner {
    long long v, vt;  // 0-based; vt = -1 when absent
  };
  std::vector<Eigen::Vector3d> v;
  std::vector<Eigen::Vector2d> vt;
  std::vector<std::array<Corner, 3>> faces;
  std::vector<int> face_line;
  std::vector<std::string_view> tokens;
  std::vector<Corner> polygon;
  int line_number = 0;
  auto fail = [&](const std::string& what) {
    *error = path + ":" + std::to_string(line_number) + ": " + what;
    return false;
  };
  size_t pos = 0;
  while (pos < text.size()) {
    size_t eol = text.find('\n', pos);
    if (eol == std::string::npos) eol = text.size();
    std::string_view line(text.data() + pos, eol - pos);
    pos = eol + 1;
    ++line_number;
    const size_t hash = line.find('#');
    if (hash != std::string_view::npos) line = line.substr(0, hash);
    SplitWhitespace(line, &tokens);
    if (tokens.empty()) continue;
    const std::string_view kind = tokens[0];
    if (kind == "v") {
      // x y z, optionally followed by w or a vertex colour, which we do not use.
      Eigen::Vector3d p;
      if (tokens.size() < 4) return fail("vertex needs 3 coordinates");
      for (int k = 0; k < 3; ++k) {
        if (!ParseDouble(tokens[k + 1], &p[k])) {
          return fail("bad vertex coordinate '" + std::string(tokens[k + 1]) + "'");
        }
      }
      v.push_back(p);
    } else if (kind == "vt") {
      Eigen::Vector2d t(0, 0);
      if (tokens.size() < 2) return fail("texture coordinate needs at least u");
      for (int k = 0; k < 2 && k + 1 < static_cast<int>(tokens.size()); ++k) {
        if (!ParseDouble(tokens[k + 1], &t[k])) {
          return fail("bad texture coordinate '" + std::string(tokens[k + 1]) + "'");
        }
      }
      vt.push_back(t);
    } else if (kind == "f") {
      if (tokens.size() < 4) return fail("face needs at least 3 vertices");
      polygon.clear();
      for (size_t k = 1; k < tokens.size(); ++k) {
        const std::string_view tok = tokens[k];
        const size_t s1 = tok.find('/');
        long long iv = 0, ivt = 0;
        if (!ParseInt(tok.substr(0, s1), &iv) || iv == 0) {
          return fail("bad face vertex '" + std::string(tok) + "'");
        }
        Corner c{iv > 0 ? iv - 1 : static_cast<long long>(v.size()) + iv, -1};
        if (s1 != std::string_view::npos) {
          const size_t s2 = tok.find('/', s1 + 1);
          const std::string_view t = tok.substr(
              s1 + 1, s2 == std::string_view::npos ? std::string_view::npos : s2 - s1 - 1);
          if (!t.empty()) {
            if (!ParseInt(t, &ivt) || ivt == 0) {
              return fail("bad face texture index '" + std::string(tok) + "'");
            }
            c.vt = ivt > 0 ? ivt - 1 : static_cast<long long>(vt.size()) + ivt;
            if (c.vt < 0)
              return fail("face texture index out of range in '" + std::string(tok) + "'");
          }
        }
        if (c.v < 0) return fail("face vertex index out of range in '" + std::string(tok) + "'");
        polygon.push_back(c);
      }
      // Fan triangulation, as Assimp's aiProcess_Triangulate does for convex polygons.
      for (size_t k = 1; k + 1 < polygon.size(); ++k) {
        faces.push_back({polygon[0], polygon[k], polygon[k + 1]});
        face_line.push_back(line_number);
      }
    }
    // Everything else (vn, o, g, s, usemtl, mtllib, l, p, ...) does not affect the surface.
  }
  // Indices may refer forward, so their range is checked once every vertex is known.
  bool all_have_uv = !faces.empty();
  for (size_t f = 0; f < faces.size(); ++f) {
    for (const Corner& c : faces[f]) {
      if (c.v >= static_cast<long long>(v.size())) {
        line_number = face_line[f];
        return fail("face refers to vertex " + std::to_string(c.v + 1) + " but the file has " +
                    std::to_string(v.size()) + " vertices");
      }
      if (c.vt >= static_cast<long long>(vt.size())) {
        line_number = face_line[f];
        return fail("face refers to texture coordinate " + std::to_string(c.vt + 1) +
                    " but the file has " + std::to_string(vt.size()));
      }
      if (c.vt < 0) all_have_uv = false;
    }
  }
  if (faces.empty()) {
    *error = path + ": no triangles";
    return false;
  }
  mesh->positions = v;
  mesh->uvs.clear();
  mesh->triangles.clear();
  mesh->triangles.reserve(faces.size());
  if (!all_have_uv) {
    // UVs on only some faces cannot be per-vertex attributes of the whole mesh: ignored.
    for (const auto& f : faces) mesh->triangles.emplace_back(f[0].v, f[1].v, f[2].v);
    return true;
  }
  // Vertex i keeps index i with the first UV it is used with; a position used with another UV
  // (a seam) gets an extra vertex at the end.
  mesh->uvs.assign(v.size(), Eigen::Vector2d::Zero());
  std::vector<char> assigned(v.size(), 0);
  std::unordered_map<ExactKey<5>, int, ExactKeyHash<5>> split;
  for (const auto& f : faces) {
    Eigen::Vector3i t;
    for (int k = 0; k < 3; ++k) {
      const Corner& c = f[k];
      const Eigen::Vector2d& uv = vt[c.vt];
      if (!assigned[c.v]) {
        assigned[c.v] = 1;
        mesh->uvs[c.v] = uv;
        t[k] = static_cast<int>(c.v);
      } else if (PositionUvKey(v[c.v], mesh->uvs[c.v]) == PositionUvKey(v[c.v], uv)) {
        t[k] = static_cast<int>(c.v);
      } else {
        auto [it, inserted] =
            split.emplace(PositionUvKey(v[c.v], uv), static_cast<int>(mesh->positions.size()));
        if (inserted) {
          mesh->positions.push_back(v[c.v]);
          mesh->uvs.push_back(uv);
        }
        t[k] = it->second;
      }
    }
    mesh->triangles.push_back(t);
  }
  return true;
}

// PLY and STL through Assimp (float precision is inherent in both formats in practice).
// From memory (the bytes of `path`, format named by `ext`), so that files and fuzzed inputs take
// the same path.
bool ReadWithAssimp(const std::string& path, const std::string& bytes, const std::string& ext,
                    TriangleMesh* mesh, std::string* error) {
  if (bytes.empty()) {
    *error = path + ": empty mesh file";
    return false;
  }
  Assimp::Importer importer;
  // No normal generation, no winding flip: the file's orientation is the contract.
  const aiScene* scene = importer.ReadFileFromMemory(
      bytes.data(), bytes.size(), aiProcess_Triangulate | aiProcess_JoinIdenticalVertices,
      ext.c_str() + 1);
  if (scene == nullptr) {
    *error = path + ": cannot read mesh: " + importer.GetErrorString();
    return false;
  }
  if (scene->mFlags & AI_SCENE_FLAGS_INCOMPLETE) {
    *error = path + ": incomplete mesh file";
    return false;
  }
  bool all_uv = scene->mNumMeshes > 0;
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
    if (!scene->mMeshes[m]->HasTextureCoords(0)) all_uv = false;
  }
  mesh->positions.clear();
  mesh->triangles.clear();
  mesh->uvs.clear();
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
    const aiMesh* am = scene->mMeshes[m];
    const int base = static_cast<int>(mesh->positions.size());
    for (unsigned i = 0; i < am->mNumVertices; ++i) {
      const aiVector3D& p = am->mVertices[i];
      mesh->positions.emplace_back(p.x, p.y, p.z);
      if (all_uv) {
        const aiVector3D& t = am->mTextureCoords[0][i];
        mesh->uvs.emplace_back(t.x, t.y);
      }
    }
    for (unsigned f = 0; f < am->mNumFaces; ++f) {
      const aiFace& face = am->mFaces[f];
      if (face.mNumIndices != 3) continue;  // points and lines are not surface
      mesh->triangles.emplace_back(base + static_cast<int>(face.mIndices[0]),
                                   base + static_cast<int>(face.mIndices[1]),
                                   base + static_cast<int>(face.mIndices[2]));
    }
  }
  for (size_t i = 0; i < mesh->positions.size(); ++i) {
    if (!mesh->positions[i].allFinite()) {
      *error = path + ": vertex " + std::to_string(i) + " has a non-finite coordinate";
      return false;
    }
  }
  if (mesh->triangles.empty()) {
    *error = path + ": no triangles";
    return false;
  }
  return true;
}

// ---------------------------------------------------------------------------------------------
// Geometry predicates for the nesting test. Plain double arithmetic: nested tooth surfaces are
// separated by far more than rounding, and touching counts as crossing (conservative).

double Orient3d(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                const Eigen::Vector3d& d) {
  return (b - a).cross(c - a).dot(d - a);
}

double Orient2d(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c) {
  return (b.x() - a.x()) * (c.y() - a.y()) - (b.y() - a.y()) * (c.x() - a.x());
}

bool SameSignOrZero(double a, double b, double c) {
  return (a >= 0 && b >= 0 && c >= 0) || (a <= 0 && b <= 0 && c <= 0);
}

// Segment pq against triangle abc, for p and q not both on its plane.
bool SegmentHitsTriangle(const Eigen::Vector3d& p, const Eigen::Vector3d& q,
                         const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                         const Eigen::Vector3d& c) {
  const double dp = Orient3d(a, b, c, p), dq = Orient3d(a, b, c, q);
  if ((dp > 0 && dq > 0) || (dp < 0 && dq < 0) || (dp == 0 && dq == 0)) return false;
  return SameSignOrZero(Orient3d(p, q, a, b), Orient3d(p, q, b, c), Orient3d(p, q, c, a));
}

bool Segments2dIntersect(const Eigen::Vector2d& p, const Eigen::Vector2d& q,
                         const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  const double d1 = Orient2d(a, b, p), d2 = Orient2d(a, b, q);
  const double d3 = Orient2d(p, q, a), d4 = Orient2d(p, q, b);
  if (((d1 > 0 && d2 < 0) || (d1 < 0 && d2 > 0)) && ((d3 > 0 && d4 < 0) || (d3 < 0 && d4 > 0))) {
    return true;
  }
  auto on_segment = [](const Eigen::Vector2d& s, const Eigen::Vector2d& t,
                       const Eigen::Vector2d& x) {
    return std::min(s.x(), t.x()) <= x.x() && x.x() <= std::max(s.x(), t.x()) &&
           std::min(s.y(), t.y()) <= x.y() && x.y() <= std::max(s.y(), t.y());
  };
  return (d1 == 0 && on_segment(a, b, p)) || (d2 == 0 && on_segment(a, b, q)) ||
         (d3 == 0 && on_segment(p, q, a)) || (d4 == 0 && on_segment(p, q, b));
}

bool PointInTriangle2d(const Eigen::Vector2d& p, const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                       const Eigen::Vector2d& c) {
  return SameSignOrZero(Orient2d(a, b, p), Orient2d(b, c, p), Orient2d(c, a, p));
}

bool CoplanarTrianglesIntersect(const std::array<Eigen::Vector3d, 3>& t,
                                const std::array<Eigen::Vector3d, 3>& u) {
  // Project along the dominant axis of the normal.
  const Eigen::Vector3d n = (t[1] - t[0]).cross(t[2] - t[0]).cwiseAbs();
  int drop = 0;
  if (n.y() > n[drop]) drop = 1;
  if (n.z() > n[drop]) drop = 2;
  const int i0 = (drop + 1) % 3, i1 = (drop + 2) % 3;
  std::array<Eigen::Vector2d, 3> a, b;
  for (int k = 0; k < 3; ++k) {
    a[k] = Eigen::Vector2d(t[k][i0], t[k][i1]);
    b[k] = Eigen::Vector2d(u[k][i0], u[k][i1]);
  }
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      if (Segments2dIntersect(a[i], a[(i + 1) % 3], b[j], b[(j + 1) % 3])) return true;
    }
  }
  return PointInTriangle2d(a[0], b[0], b[1], b[2]) || PointInTriangle2d(b[0], a[0], a[1], a[2]);
}

// Two non-coplanar triangles meet in a segment whose end points lie on edges of one or the
// other, so testing the six edges against the opposite triangle decides intersection.
bool TrianglesIntersect(const std::array<Eigen::Vector3d, 3>& t,
                        const std::array<Eigen::Vector3d, 3>& u) {
  double du[3], dt[3];
  for (int k = 0; k < 3; ++k) du[k] = Orient3d(t[0], t[1], t[2], u[k]);
  if ((du[0] > 0 && du[1] > 0 && du[2] > 0) || (du[0] < 0 && du[1] < 0 && du[2] < 0)) return false;
  for (int k = 0; k < 3; ++k) dt[k] = Orient3d(u[0], u[1], u[2], t[k]);
  if ((dt[0] > 0 && dt[1] > 0 && dt[2] > 0) || (dt[0] < 0 && dt[1] < 0 && dt[2] < 0)) return false;
  if (du[0] == 0 && du[1] == 0 && du[2] == 0) return CoplanarTrianglesIntersect(t, u);
  for (int k = 0; k < 3; ++k) {
    if (SegmentHitsTriangle(t[k], t[(k + 1) % 3], u[0], u[1], u[2])) return true;
    if (SegmentHitsTriangle(u[k], u[(k + 1) % 3], t[0], t[1], t[2])) return true;
  }
  return false;
}

std::array<Eigen::Vector3d, 3> Corners(const TriangleMesh& mesh, int t) {
  const Eigen::Vector3i& f = mesh.triangles[t];
  return {mesh.positions[f[0]], mesh.positions[f[1]], mesh.positions[f[2]]};
}

// Uniform grid over a mesh's triangles (each listed in every cell its bounding box touches).
class TriangleGrid {
 public:
  explicit TriangleGrid(const TriangleMesh& mesh) {
    Bounds(mesh, &lo_, &hi_);
    Eigen::Vector3d extent = hi_ - lo_;
    const double max_extent = std::max(extent.maxCoeff(), 1e-300);
    // Pad so that boxes on the boundary stay inside, and flat meshes get a nonzero thickness.
    const Eigen::Vector3d pad = Eigen::Vector3d::Constant(1e-9 * max_extent);
    lo_ -= pad;
    hi_ += pad;
    extent = (hi_ - lo_).cwiseMax(1e-3 * max_extent);
    const double target_cells = std::clamp(2.0 * mesh.num_triangles(), 1.0, double(1 << 21));
    const double cell = std::cbrt(extent.prod() / target_cells);
    for (int k = 0; k < 3; ++k) {
      dims_[k] = std::clamp(static_cast<int>(std::ceil(extent[k] / cell)), 1, 256);
      const double width = hi_[k] - lo_[k];
      inv_cell_[k] = width > 0 ? dims_[k] / width : 0.0;  // all in one cell on a zero-width axis
    }
    const size_t num_cells = size_t(dims_[0]) * dims_[1] * dims_[2];
    start_.assign(num_cells + 1, 0);
    for (int pass = 0; pass < 2; ++pass) {
      std::vector<int> fill;
      if (pass == 1) {
        std::partial_sum(start_.begin(), start_.end(), start_.begin());
        items_.resize(start_.back());
        fill.assign(start_.begin(), start_.end() - 1);
      }
      for (int t = 0; t < mesh.num_triangles(); ++t) {
        const auto c = Corners(mesh, t);
        const Eigen::Vector3d blo = c[0].cwiseMin(c[1]).cwiseMin(c[2]);
        const Eigen::Vector3d bhi = c[0].cwiseMax(c[1]).cwiseMax(c[2]);
        ForEachCell(blo, bhi, [&](size_t cell_index) {
          if (pass == 0) {
            ++start_[cell_index + 1];
          } else {
            items_[fill[cell_index]++] = t;
          }
        });
      }
    }
  }

  // Calls f(triangle) for every triangle listed in a cell the box [blo, bhi] touches (a
  // triangle may come more than once).
  template <typename F>
  void ForEachCandidate(const Eigen::Vector3d& blo, const Eigen::Vector3d& bhi, F f) const {
    if ((blo.array() > hi_.array()).any() || (bhi.array() < lo_.array()).any()) return;
    ForEachCell(blo, bhi, [&](size_t cell) {
      for (int i = start_[cell]; i < start_[cell + 1]; ++i) f(items_[i]);
    });
  }

 private:
  int CellCoord(double x, int k) const {
    return std::clamp(static_cast<int>(std::floor((x - lo_[k]) * inv_cell_[k])), 0, dims_[k] - 1);
  }

  template <typename F>
  void ForEachCell(const Eigen::Vector3d& blo, const Eigen::Vector3d& bhi, F f) const {
    int a[3], b[3];
    for (int k = 0; k < 3; ++k) {
      a[k] = CellCoord(blo[k], k);
      b[k] = CellCoord(bhi[k], k);
    }
    for (int z = a[2]; z <= b[2]; ++z) {
      for (int y = a[1]; y <= b[1]; ++y) {
        for (int x = a[0]; x <= b[0]; ++x) f((size_t(z) * dims_[1] + y) * dims_[0] + x);
      }
    }
  }

  Eigen::Vector3d lo_, hi_;
  int dims_[3];
  double inv_cell_[3];
  std::vector<int> start_;  // cell c holds items_[start_[c] .. start_[c + 1])
  std::vector<int> items_;
};

int FindRoot(std::vector<int>* parent, int v) {
  while ((*parent)[v] != v) {
    (*parent)[v] = (*parent)[(*parent)[v]];
    v = (*parent)[v];
  }
  return v;
}

}  // namespace

bool LoadMesh(const std::string& path, TriangleMesh* mesh, std::string* error) {
  const std::string ext = LowerExtension(path);
  if (ext != ".obj" && ext != ".ply" && ext != ".stl") {
    *error = path + ": unsupported mesh format '" + ext + "' (expected .obj, .ply or .stl)";
    return false;
  }
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) {
    *error = path + ": no such file";
    return false;
  }
  if (std::filesystem::is_directory(path, ec)) {
    *error = path + ": is a directory, not a mesh file";
    return false;
  }
  std::string bytes;
  if (!ReadFile(path, &bytes, error)) return false;
  return ParseMesh(path, bytes, mesh, error);
}

bool ParseMesh(const std::string& path, const std::string& bytes, TriangleMesh* mesh,
               std::string* error) {
  const std::string ext = LowerExtension(path);
  TriangleMesh m;
  if (ext == ".obj") {
    if (!ReadObj(path, bytes, &m, error)) return false;
  } else if (ext == ".ply" || ext == ".stl") {
    if (!ReadWithAssimp(path, bytes, ext, &m, error)) return false;
  } else {
    *error = path + ": unsupported mesh format '" + ext + "' (expected .obj, .ply or .stl)";
    return false;
  }
  WeldVertices(&m);
  *mesh = std::move(m);
  return true;
}

bool WriteObj(const std::string& path, const TriangleMesh& mesh, std::string* error) {
  const int n = mesh.num_vertices();
  if (mesh.has_uvs() && mesh.uvs.size() != mesh.positions.size()) {
    *error = "cannot write " + path + ": mesh has " + std::to_string(mesh.uvs.size()) +
             " UVs for " + std::to_string(n) + " vertices";
    return false;
  }
  for (int t = 0; t < mesh.num_triangles(); ++t) {
    for (int k = 0; k < 3; ++k) {
      if (mesh.triangles[t][k] < 0 || mesh.triangles[t][k] >= n) {
        *error = "cannot write " + path + ": triangle " + std::to_string(t) + " refers to vertex " +
                 std::to_string(mesh.triangles[t][k]) + " of " + std::to_string(n);
        return false;
      }
    }
  }
  std::string out;
  out.reserve(size_t(n) * 64 + size_t(mesh.num_triangles()) * 32 + 64);
  out += "# ivory mesh: " + std::to_string(n) + " vertices, " +
         std::to_string(mesh.num_triangles()) + " triangles\n";
  // Shortest representation that parses back to the same double: exact round trip.
  char buf[32];
  auto append_number = [&](double x) {
    out += ' ';
    auto [ptr, ec] = std::to_chars(buf, buf + sizeof buf, x);
    out.append(buf, ptr);
  };
  for (const Eigen::Vector3d& p : mesh.positions) {
    out += 'v';
    for (int k = 0; k < 3; ++k) append_number(p[k]);
    out += '\n';
  }
  for (const Eigen::Vector2d& uv : mesh.uvs) {
    out += "vt";
    append_number(uv.x());
    append_number(uv.y());
    out += '\n';
  }
  for (const Eigen::Vector3i& t : mesh.triangles) {
    out += 'f';
    for (int k = 0; k < 3; ++k) {
      const std::string i = std::to_string(t[k] + 1);
      out += ' ';
      out += i;
      if (mesh.has_uvs()) {
        out += '/';
        out += i;
      }
    }
    out += '\n';
  }
  return WriteFileAtomic(path, out, error);
}

bool IsClosedAndConsistentlyOriented(const TriangleMesh& mesh, std::string* why) {
  std::string scratch;
  if (why == nullptr) why = &scratch;
  why->clear();
  const int n = mesh.num_vertices();
  if (mesh.triangles.empty()) {
    *why = "mesh has no triangles";
    return false;
  }
  for (int t = 0; t < mesh.num_triangles(); ++t) {
    for (int k = 0; k < 3; ++k) {
      const int v = mesh.triangles[t][k];
      if (v < 0 || v >= n) {
        *why = "triangle " + std::to_string(t) + " refers to vertex " + std::to_string(v) +
               " but the mesh has " + std::to_string(n) + " vertices";
        return false;
      }
    }
  }
  const std::vector<int> canon = CanonicalPositionIndices(mesh);
  auto tri = [&](int t) {
    const Eigen::Vector3i& f = mesh.triangles[t];
    return Eigen::Vector3i(canon[f[0]], canon[f[1]], canon[f[2]]);
  };
  auto edge_name = [&](int a, int b) {
    return "edge (" + std::to_string(a) + ", " + std::to_string(b) + ") from " +
           FormatPoint(mesh.positions[a]) + " to " + FormatPoint(mesh.positions[b]);
  };

  struct EdgeUse {
    int count = 0;
    int tri[2] = {-1, -1};
    bool forward[2] = {false, false};  // traversed from the smaller to the larger index
  };
  std::unordered_map<uint64_t, EdgeUse> edges;
  edges.reserve(size_t(mesh.num_triangles()) * 3);
  auto edge_key = [](int a, int b) {
    return (uint64_t(uint32_t(std::min(a, b))) << 32) | uint32_t(std::max(a, b));
  };
  for (int t = 0; t < mesh.num_triangles(); ++t) {
    const Eigen::Vector3i f = tri(t);
    if (f[0] == f[1] || f[1] == f[2] || f[2] == f[0]) {
      const Eigen::Vector3i& o = mesh.triangles[t];
      *why = "triangle " + std::to_string(t) + " (vertices " + std::to_string(o[0]) + ", " +
             std::to_string(o[1]) + ", " + std::to_string(o[2]) +
             ") is degenerate: two of its corners are at the same position";
      return false;
    }
    for (int k = 0; k < 3; ++k) {
      const int a = f[k], b = f[(k + 1) % 3];
      EdgeUse& e = edges[edge_key(a, b)];
      if (e.count < 2) {
        e.tri[e.count] = t;
        e.forward[e.count] = a < b;
      }
      ++e.count;
    }
  }
  // Report in triangle order so the message points at the first bad triangle.
  for (int t = 0; t < mesh.num_triangles(); ++t) {
    const Eigen::Vector3i f = tri(t);
    for (int k = 0; k < 3; ++k) {
      const int a = f[k], b = f[(k + 1) % 3];
      const EdgeUse& e = edges[edge_key(a, b)];
      if (e.count == 1) {
        *why = edge_name(a, b) + " is used by 1 triangle (" + std::to_string(t) +
               ") (boundary: mesh not closed)";
        return false;
      }
      if (e.count > 2) {
        *why = edge_name(a, b) + " is used by " + std::to_string(e.count) +
               " triangles (non-manifold), e.g. " + std::to_string(e.tri[0]) + " and " +
               std::to_string(e.tri[1]);
        return false;
      }
      if (e.forward[0] == e.forward[1]) {
        *why = edge_name(a, b) + " is traversed twice in the same direction by triangles " +
               std::to_string(e.tri[0]) + " and " + std::to_string(e.tri[1]) +
               " (inconsistent orientation)";
        return false;
      }
    }
  }
  // Two triangles on the same three vertices (a doubled face) pass the edge test when their
  // orientations are opposite, but enclose nothing.
  std::unordered_map<ExactKey<3>, int, ExactKeyHash<3>> seen_faces;  // sorted triple -> triangle
  for (int t = 0; t < mesh.num_triangles(); ++t) {
    Eigen::Vector3i f = tri(t);
    std::sort(f.data(), f.data() + 3);
    auto [it, inserted] = seen_faces.emplace(
        ExactKey<3>{{uint64_t(uint32_t(f[0])), uint64_t(uint32_t(f[1])), uint64_t(uint32_t(f[2]))}},
        t);
    if (!inserted) {
      *why = "triangles " + std::to_string(it->second) + " and " + std::to_string(t) +
             " have the same three vertices (" + std::to_string(f[0]) + ", " +
             std::to_string(f[1]) + ", " + std::to_string(f[2]) + ") (doubled face)";
      return false;
    }
  }
  return true;
}

double SignedVolume(const TriangleMesh& mesh) {
  if (mesh.positions.empty()) return 0.0;
  // Relative to a point near the mesh: same value for a closed mesh, less cancellation.
  Eigen::Vector3d lo, hi;
  Bounds(mesh, &lo, &hi);
  const Eigen::Vector3d c = 0.5 * (lo + hi);
  double six_v = 0.0;
  for (const Eigen::Vector3i& t : mesh.triangles) {
    const Eigen::Vector3d a = mesh.positions[t[0]] - c;
    const Eigen::Vector3d b = mesh.positions[t[1]] - c;
    const Eigen::Vector3d d = mesh.positions[t[2]] - c;
    six_v += a.dot(b.cross(d));
  }
  return six_v / 6.0;
}

void Bounds(const TriangleMesh& mesh, Eigen::Vector3d* lo, Eigen::Vector3d* hi) {
  // An empty mesh gives the empty box (lo = +inf, hi = -inf).
  *lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  *hi = -*lo;
  for (const Eigen::Vector3d& p : mesh.positions) {
    *lo = lo->cwiseMin(p);
    *hi = hi->cwiseMax(p);
  }
}

bool IsInside(const TriangleMesh& mesh, const Eigen::Vector3d& p) {
  // Generalised winding number: sum of the signed solid angles of the triangles seen from p
  // (Van Oosterom & Strackee 1983), divided by 4 pi.
  double omega = 0.0;
  for (const Eigen::Vector3i& t : mesh.triangles) {
    const Eigen::Vector3d a = mesh.positions[t[0]] - p;
    const Eigen::Vector3d b = mesh.positions[t[1]] - p;
    const Eigen::Vector3d c = mesh.positions[t[2]] - p;
    const double la = a.norm(), lb = b.norm(), lc = c.norm();
    const double num = a.dot(b.cross(c));
    const double den = la * lb * lc + a.dot(b) * lc + a.dot(c) * lb + b.dot(c) * la;
    omega += 2.0 * std::atan2(num, den);
  }
  return omega / (4.0 * M_PI) > 0.5;
}

bool IsNestedInside(const TriangleMesh& inner, const TriangleMesh& outer, std::string* why) {
  std::string scratch;
  if (why == nullptr) why = &scratch;
  why->clear();
  if (outer.triangles.empty()) {
    *why = "outer mesh has no triangles";
    return false;
  }
  if (inner.positions.empty()) {
    *why = "inner mesh has no vertices";
    return false;
  }
  auto outside_message = [&](int v) {
    return "vertex " + std::to_string(v) + " of the inner mesh at " +
           FormatPoint(inner.positions[v]) + " is not inside the outer mesh";
  };

  // 1. Crossings between triangles, culled by a grid over the outer triangles.
  const TriangleGrid grid(outer);
  std::vector<int> stamp(outer.triangles.size(), -1);
  std::vector<std::pair<int, int>> crossings;  // (inner, outer) triangle
  constexpr size_t kMaxCrossings = 64;
  for (int i = 0; i < inner.num_triangles() && crossings.size() < kMaxCrossings; ++i) {
    const auto ti = Corners(inner, i);
    const Eigen::Vector3d blo = ti[0].cwiseMin(ti[1]).cwiseMin(ti[2]);
    const Eigen::Vector3d bhi = ti[0].cwiseMax(ti[1]).cwiseMax(ti[2]);
    int hit = -1;
    grid.ForEachCandidate(blo, bhi, [&](int o) {
      if (hit >= 0 || stamp[o] == i) return;
      stamp[o] = i;
      const auto to = Corners(outer, o);
      const Eigen::Vector3d olo = to[0].cwiseMin(to[1]).cwiseMin(to[2]);
      const Eigen::Vector3d ohi = to[0].cwiseMax(to[1]).cwiseMax(to[2]);
      if ((olo.array() > bhi.array()).any() || (ohi.array() < blo.array()).any()) return;
      if (TrianglesIntersect(ti, to)) hit = o;
    });
    if (hit >= 0) crossings.emplace_back(i, hit);
  }
  if (!crossings.empty()) {
    // Name a vertex that is outside when one of the crossing triangles has one; otherwise the
    // crossing itself (a thin part of the outer surface cuts through an inner triangle).
    std::vector<int> candidates;
    for (const auto& c : crossings) {
      for (int k = 0; k < 3; ++k) candidates.push_back(inner.triangles[c.first][k]);
    }
    std::sort(candidates.begin(), candidates.end());
    candidates.erase(std::unique(candidates.begin(), candidates.end()), candidates.end());
    const std::string crossing = "inner triangle " + std::to_string(crossings[0].first) +
                                 " crosses outer triangle " + std::to_string(crossings[0].second);
    for (int v : candidates) {
      if (!IsInside(outer, inner.positions[v])) {
        *why = outside_message(v) + " (" + crossing + ")";
        return false;
      }
    }
    const Eigen::Vector3i& f = inner.triangles[crossings[0].first];
    *why = crossing + " although its vertices " + std::to_string(f[0]) + ", " +
           std::to_string(f[1]) + ", " + std::to_string(f[2]) +
           " are inside the outer mesh (the surfaces intersect)";
    return false;
  }

  // 2. Without crossings, a connected piece of the inner surface is entirely on one side of the
  // (closed) outer surface, so one winding-number test per piece decides all its vertices.
  const std::vector<int> canon = CanonicalPositionIndices(inner);
  std::vector<int> parent(inner.positions.size());
  std::iota(parent.begin(), parent.end(), 0);
  for (const Eigen::Vector3i& t : inner.triangles) {
    const int r0 = FindRoot(&parent, canon[t[0]]);
    for (int k = 1; k < 3; ++k) {
      const int r = FindRoot(&parent, canon[t[k]]);
      if (r != r0) parent[r] = r0;
    }
  }
  std::vector<signed char> inside(inner.positions.size(), -1);  // per root: -1 unknown
  for (int v = 0; v < inner.num_vertices(); ++v) {
    const int r = FindRoot(&parent, canon[v]);
    if (inside[r] < 0) inside[r] = IsInside(outer, inner.positions[v]) ? 1 : 0;
    if (inside[r] == 0) {
      *why = outside_message(v);
      return false;
    }
  }
  return true;
}

}  // namespace ivory
