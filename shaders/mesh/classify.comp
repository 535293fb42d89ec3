#version 460
#extension GL_GOOGLE_include_directive : require
#include "common/core.glsl"
// Per voxel: whether the cube it anchors has all 8 corners observed, and if
// so which corners are inside; which of its three owned edges cross the
// surface (both ends observed, signs differ).
#define VOXEL_PAGE_TABLE_BINDING 0
#define MESH_BLOCKS_BINDING 1
#define NEIGHBORS_BINDING 2
#define SCRATCH_PAGE_TABLE_BINDING 3
#include "common/mesh_volume.glsl"

layout(local_size_x = 64) in;
layout(push_constant) uniform Push { uint block_count; } pc;

void main() {
  uint b = flat_workgroup_index();
  if (b >= pc.block_count) return;
  ScratchPage page = scratch_page(b);
  for (uint x = 0u; x < BLOCK_SIDE; ++x) {
    uvec3 l = voxel_of(gl_LocalInvocationID.x, x);
    bool observed[8];
    float tsdf[8];
    bool complete = true;
    uint config = 0u;
    for (uint c = 0u; c < 8u; ++c) {
      ivec3 corner = ivec3(l) + ivec3(c & 1u, (c >> 1) & 1u, (c >> 2) & 1u);
      Voxel v;
      observed[c] = observed_voxel(b, corner, v);
      tsdf[c] = v.tsdf;
      complete = complete && observed[c];
      if (observed[c] && v.tsdf < 0.0) config |= 1u << c;
    }
    uint info = complete ? (config | CUBE_COMPLETE) : 0u;
    for (uint a = 0u; a < 3u; ++a) {
      uint other = 1u << a;  // the corner one step along axis a
      if (observed[0] && observed[other] && ((tsdf[0] < 0.0) != (tsdf[other] < 0.0))) {
        info |= 1u << (EDGE_CROSSED_SHIFT + a);
      }
    }
    page.words[cube_info_index(b, local_voxel_index(l))] = uint16_t(info);
  }
}
