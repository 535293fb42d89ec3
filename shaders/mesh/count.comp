#version 460
#extension GL_GOOGLE_include_directive : require
#include "common/core.glsl"
// Per voxel: which crossed edges get a vertex (those on at least one complete
// cube: a vertex no triangle uses is never made) and how many triangles its
// cube has. A workgroup prefix sum gives each voxel its first vertex within
// the block; the block's totals go to block_counts for the host's scan.
#define VOXEL_PAGE_TABLE_BINDING 0
#define MESH_BLOCKS_BINDING 1
#define NEIGHBORS_BINDING 2
#define SCRATCH_PAGE_TABLE_BINDING 3
#include "common/mesh_volume.glsl"

layout(local_size_x = 64) in;
layout(std430, set = 0, binding = 4) writeonly buffer BlockCounts { uvec2 block_counts[]; };
layout(std430, set = 0, binding = 5) readonly buffer McTable { int mc_table[]; };
layout(push_constant) uniform Push { uint block_count; } pc;

shared uvec2 scan[64];

uint vertex_bits(uint b, ivec3 l, uint info) {
  uint bits = 0u;
  for (uint a = 0u; a < 3u; ++a) {
    if ((info & (1u << (EDGE_CROSSED_SHIFT + a))) == 0u) continue;
    uvec2 o = other_axes(a);
    for (uint k = 0u; k < 4u; ++k) {
      ivec3 origin = l - int(k & 1u) * unit_axis(o.x) - int(k >> 1) * unit_axis(o.y);
      if ((cube_info_at(b, origin) & CUBE_COMPLETE) != 0u) {
        bits |= 1u << a;
        break;
      }
    }
  }
  return bits;
}

void main() {
  uint b = flat_workgroup_index();
  if (b >= pc.block_count) return;
  uint inv = gl_LocalInvocationID.x;
  uint bits[8];
  uvec2 sum = uvec2(0u);
  for (uint x = 0u; x < BLOCK_SIDE; ++x) {
    uvec3 l = voxel_of(inv, x);
    uint info = read_cube_info(b, l);
    bits[x] = vertex_bits(b, ivec3(l), info);
    sum.x += bitCount(bits[x]);
    if ((info & CUBE_COMPLETE) != 0u) sum.y += uint(mc_table[(info & CUBE_CONFIG_MASK) * 16u]);
  }
  // Inclusive scan over the 64 invocations (Hillis-Steele).
  scan[inv] = sum;
  barrier();
  for (uint offset = 1u; offset < 64u; offset <<= 1) {
    uvec2 add = inv >= offset ? scan[inv - offset] : uvec2(0u);
    barrier();
    scan[inv] += add;
    barrier();
  }
  uint prefix = scan[inv].x - sum.x;
  ScratchPage page = scratch_page(b);
  for (uint x = 0u; x < BLOCK_SIDE; ++x) {
    uvec3 l = voxel_of(inv, x);
    page.words[vertex_info_index(b, local_voxel_index(l))] = uint16_t(bits[x] | (prefix << VERTEX_PREFIX_SHIFT));
    prefix += bitCount(bits[x]);
  }
  if (inv == 63u) block_counts[b] = scan[63];
}
