#version 460
#extension GL_GOOGLE_include_directive : require
#include "common/core.glsl"
// Marching cubes, step 4: per block, the vertices and triangles of the rows
// before each row (one invocation walks the block's 64 rows, four at a
// time), and the block's totals for the host's scan over blocks.
#include "common/mesh_volume.glsl"

layout(local_size_x = 64) in;

void main() {
  uint b = pc.first_block + flat_invocation_index();
  if (b >= pc.first_block + pc.block_count) return;
  uint vertices = 0u, triangles = 0u;
  for (uint k = 0u; k < 16u; ++k) {
    uvec4 counts = row_counts[b * 16u + k];
    uvec4 before;
    for (uint j = 0u; j < 4u; ++j) {
      before[j] = vertices | (triangles << 16);
      vertices += counts[j] & 0xFFu;
      triangles += counts[j] >> 8;
    }
    row_prefix[b * 16u + k] = before;
  }
  block_totals[b] = uvec2(vertices, triangles);
}
