#version 460
#extension GL_GOOGLE_include_directive : require
#include "common/core.glsl"
// Marching cubes, step 3: per row, which crossing edges carry a vertex (a
// vertex no triangle uses is never made: the edge must lie on a complete
// cube), and the row's vertex and triangle counts.
#include "common/mesh_volume.glsl"

layout(local_size_x = 64) in;

uint complete_at(uint b, int dx, int y, int z) { return ROW_WORD(cubes, b, dx, y, z) & 0xFFu; }

// Cubes anchored at x or at x - 1 (bit 7 of the -x block's row) complete.
uint complete_here_or_left(uint b, int y, int z) {
  uint c = complete_at(b, 0, y, z);
  return (c | (c << 1) | (complete_at(b, -1, y, z) >> 7)) & 0xFFu;
}

void main() {
  uint item = flat_workgroup_index();
  if (item >= pc.block_count) return;
  uint b = pc.first_block + item;
  uint r = gl_LocalInvocationID.x;
  int y = int(r & 7u), z = int(r >> 3);
  uint own = cubes[b * 64u + r];
  // Cubes sharing an x-edge: anchored at (x, y - dy, z - dz).
  uint near_x = complete_at(b, 0, y, z) | complete_at(b, 0, y - 1, z) | complete_at(b, 0, y, z - 1) |
                complete_at(b, 0, y - 1, z - 1);
  // Sharing a y-edge: (x - dx, y, z - dz); a z-edge: (x - dx, y - dy, z).
  uint near_y = complete_here_or_left(b, y, z) | complete_here_or_left(b, y, z - 1);
  uint near_z = complete_here_or_left(b, y, z) | complete_here_or_left(b, y - 1, z);
  uint vx = (own >> 8) & 0xFFu & near_x;
  uint vy = (own >> 16) & 0xFFu & near_y;
  uint vz = (own >> 24) & 0xFFu & near_z;
  vertex_masks[b * 64u + r] = vx | (vy << 8) | (vz << 16);

  uint triangles = 0u;
  uint complete = own & 0xFFu;
  if (complete != 0u) {
    uint i00, i10, i01, i11;
    cube_rows(b, y, z, i00, i10, i01, i11);
    for (uint x = 0u; x < 8u; ++x) {
      if ((complete & (1u << x)) != 0u) triangles += uint(mc_entry(cube_config(x, i00, i10, i01, i11), 0u));
    }
  }
  uint vertices = bitCount(vx) + bitCount(vy) + bitCount(vz);
  row_counts[b * 16u + (r >> 2)][r & 3u] = vertices | (triangles << 8);
}
