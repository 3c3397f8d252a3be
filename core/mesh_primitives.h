#pragma once
// Closed test and demo meshes (mm), centred at the origin, counter-clockwise faces seen from outside.
#include <Eigen/Core>

#include "core/mesh.h"

namespace twinlabel {

// Axis-aligned box with edge lengths size (mm): 8 shared vertices, 12 faces, watertight.
TriangleMesh MakeBox(const Eigen::Vector3d& size);

// Latitude-longitude sphere of a radius (mm) with slices >= 3 around the z axis and stacks >= 2 from pole to
// pole: 2 + slices * (stacks - 1) vertices and 2 * slices * (stacks - 1) faces, watertight.
TriangleMesh MakeUvSphere(double radius, int slices, int stacks);

// Geodesic ellipsoid with semi-axes radii (mm): an icosahedron whose faces are split into frequency^2
// triangles, projected on the unit sphere, then scaled per axis. 20 * frequency^2 faces, watertight.
TriangleMesh MakeEllipsoid(const Eigen::Vector3d& radii, int frequency);

}  // namespace twinlabel
