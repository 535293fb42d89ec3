#pragma once
// CPU twin of the GPU marching-cubes stage: the mesh of a BlockMap's
// zero crossing, with the vertex and triangle order the GPU's two-pass
// compaction produces, so the two can be compared element by element.
//
// Rules (the shaders follow the same ones):
// - A voxel is observed iff its block exists and its weight > 0. Global voxel
//   coordinate g = block * 8 + local; its world position is g * voxel_size.
// - The cube at voxel v has corners v + corner offsets (engine/mesh/mc_table.h)
//   and is complete iff all 8 corners are observed. Only complete cubes emit
//   triangles, from engine::mc_cases().
// - The edge owned by voxel v along axis a gets a vertex iff v and v + e_a are
//   observed, (tsdf < 0) differs between them, and one of the 4 cubes that
//   contain the edge is complete.
// - Vertices: blocks in map order, voxels in local_index order, owned edges
//   in axis order x, y, z. Triangles: blocks and voxels in the same order,
//   then mc_cases() order.
// - t = fa / (fa - fb); position component a is (g_a + t) * voxel_size; color
//   channels lerp in float and round to nearest, ties to even; the normal
//   lerps the two endpoints' finite-difference gradients (central where both
//   neighbours are observed, else twice the one-sided difference, else 0)
//   and is normalised, or is e_a * sign(fb - fa) when |n|^2 < 1e-20.

#include "engine/mesh/triangle_mesh.h"
#include "tests/reference/block_map.h"

namespace semfuse::reference {

engine::TriangleMesh marching_cubes(const BlockMap& volume);

}  // namespace semfuse::reference
