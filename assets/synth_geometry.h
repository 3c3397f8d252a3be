#pragma once
// Mesh primitives for the synthetic scenes: subdivided icospheres, swept tubes with caps, capped cylinders, and
// small geometric queries. All meshes are closed and outward-oriented (counter-clockwise seen from outside), mm.
#include <Eigen/Core>
#include <functional>
#include <vector>

#include "core/mesh.h"

namespace twinlabel {

// Unit icosphere with `subdivisions` midpoint subdivisions: 20 * 4^subdivisions faces, vertices on the unit sphere.
TriangleMesh MakeIcosphere(int subdivisions);

// Replaces each vertex v of a unit sphere mesh by warp(v) (the warp must keep the surface embedded, e.g. a
// positive radius function along v).
void WarpVertices(TriangleMesh* mesh, const std::function<Eigen::Vector3f(const Eigen::Vector3f&)>& warp);

// Catmull-Rom spline through control points (mm), resampled to points about `spacing_mm` apart along its length.
std::vector<Eigen::Vector3d> SampleSpline(const std::vector<Eigen::Vector3d>& control_points, double spacing_mm);

// A closed tube swept along `centreline` (at least two points, mm) with radius radius_at(s) for arc-length
// fraction s in [0, 1]; `sides` vertices per ring, rotation-minimising frames, flat caps at both ends.
TriangleMesh MakeTube(const std::vector<Eigen::Vector3d>& centreline, const std::function<double(double)>& radius_at,
                      int sides = 16);

// A capped cylinder of `radius` along +x from x = 0 to x = length (mm).
TriangleMesh MakeCylinderX(double radius, double length, int sides = 24, int segments = 8);

// True when the point lies inside the closed mesh (ray-crossing parity along a fixed, generic direction).
bool PointInsideMesh(const TriangleMesh& mesh, const Eigen::Vector3d& point);

// Smallest distance (mm) from the point to any vertex of the mesh (a cheap upper bound of the surface distance).
double MinVertexDistance(const TriangleMesh& mesh, const Eigen::Vector3d& point);

// Translates every vertex by `offset` (mm).
void TranslateMesh(TriangleMesh* mesh, const Eigen::Vector3d& offset);

// Number of edges not shared by exactly two faces plus edges used twice in the same direction (0 for a closed,
// consistently oriented manifold).
size_t CountBadEdges(const TriangleMesh& mesh);

}  // namespace twinlabel
