#pragma once
// A coarse level of detail of a triangle mesh by vertex clustering: vertices are merged per cell of a regular grid
// over the mesh's bounding box (each cluster at the mean of its vertices), and faces whose corners fall into fewer
// than three cells are dropped. Fast (linear) and shape-preserving to about a cell, which is what a preview drawn
// while the user drags the twin needs; not a substitute for quadric simplification.
#include <cstddef>

#include "core/mesh.h"

namespace twinlabel {

struct MeshDecimationOptions {
  // The coarse mesh has at most about this many faces (the grid is refined until it is just under).
  size_t target_faces = 50000;
  // Grid refinements tried to approach the target.
  int max_rounds = 6;
  bool Check() const { return target_faces >= 4 && max_rounds >= 1; }
};

struct MeshDecimationResult {
  TriangleMesh mesh;      // positions, area-weighted vertex normals and faces (no colours or uv)
  int grid_cells = 0;     // cells along the longest side of the bounding box
  double cell_mm = 0.0;   // cell size (mesh units): the coarse surface lies within about this of the original
  int rounds = 0;         // clusterings run
};

// The coarse mesh of `mesh` (a copy of positions, normals and faces when it already has at most target_faces).
MeshDecimationResult DecimateByClustering(const TriangleMesh& mesh, const MeshDecimationOptions& options = {});

}  // namespace twinlabel
