// Smooth shading normals of a triangle mesh for the beauty pass (its GGX highlight and Fresnel
// terms): per-vertex normals, computed once per mesh at scene build, interpolated over a hit
// triangle with the hit's barycentrics. The image and gradient passes never use them (the fit's
// derivatives are those of the faceted surface with geometric normals).
#ifndef IVORY_RENDER_SHADING_NORMALS_H_
#define IVORY_RENDER_SHADING_NORMALS_H_

#include <Eigen/Core>
#include <vector>

namespace ivory {

// Unit per-vertex normals: the mean of the normals of the triangles around each vertex, each
// weighted by the triangle's angle at that vertex (Thürmer and Wüthrich 1998), so that the
// result depends on the surface and not on how its neighbourhood is split into triangles.
// Vertices at identical positions share one normal (a seam of duplicated vertices gets no
// crease). Counter-clockwise triangles give outward normals on a closed mesh. Degenerate
// triangles add nothing; a vertex that only they touch gets (0, 0, 0).
std::vector<Eigen::Vector3d> AngleWeightedVertexNormals(
    const std::vector<Eigen::Vector3d>& positions, const std::vector<Eigen::Vector3i>& triangles);

// The unit normal b0 n0 + b1 n1 + b2 n2 (normalised) of triangle `triangle` at barycentrics b.
// Falls back to `fallback` where the interpolated normal vanishes (opposite vertex normals).
Eigen::Vector3d InterpolateVertexNormal(const std::vector<Eigen::Vector3d>& vertex_normals,
                                        const Eigen::Vector3i& triangle, const double b[3],
                                        const Eigen::Vector3d& fallback);

}  // namespace ivory

#endif  // IVORY_RENDER_SHADING_NORMALS_H_
