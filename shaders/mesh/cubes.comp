#version 460
#extension GL_GOOGLE_include_directive : require
#include "common/core.glsl"
// Marching cubes, step 2: per row, which anchored cubes are complete and
// which owned edges cross the surface.
#include "common/mesh_volume.glsl"

layout(local_size_x = 64) in;

void row9(uint b, int y, int z, out uint observed, out uint inside) {
  uint here = ROW_WORD(occupancy, b, 0, y, z);
  uint next = ROW_WORD(occupancy, b, 1, y, z);
  observed = (here & 0xFFu) | ((next & 1u) << 8);
  inside = ((here >> 8) & 0xFFu) | (((next >> 8) & 1u) << 8);
}

void main() {
  uint item = flat_workgroup_index();
  if (item >= pc.block_count) return;
  uint b = pc.first_block + item;
  uint r = gl_LocalInvocationID.x;
  int y = int(r & 7u), z = int(r >> 3);
  // Rows (y + dy, z + dz) as 9-bit masks, bit 8 from the +x block.
  uint o00, o10, o01, o11, i00, i10, i01, i11;
  row9(b, y, z, o00, i00);
  row9(b, y + 1, z, o10, i10);
  row9(b, y, z + 1, o01, i01);
  row9(b, y + 1, z + 1, o11, i11);
  uint complete = o00 & (o00 >> 1) & o10 & (o10 >> 1) & o01 & (o01 >> 1) & o11 & (o11 >> 1);
  uint cross_x = o00 & (o00 >> 1) & (i00 ^ (i00 >> 1)) & 0xFFu;
  uint cross_y = o00 & o10 & (i00 ^ i10) & 0xFFu;
  uint cross_z = o00 & o01 & (i00 ^ i01) & 0xFFu;
  cubes[b * 64u + r] = (complete & 0xFFu) | (cross_x << 8) | (cross_y << 16) | (cross_z << 24);
}
