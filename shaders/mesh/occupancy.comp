#version 460
#extension GL_GOOGLE_include_directive : require
#include "common/core.glsl"
// Marching cubes, step 1: each row's observed and inside masks.
#include "common/mesh_volume.glsl"

layout(local_size_x = 64) in;

uint bits_of(bvec4 v) { return uint(v.x) | (uint(v.y) << 1) | (uint(v.z) << 2) | (uint(v.w) << 3); }

void main() {
  uint item = flat_workgroup_index();
  if (item >= pc.block_count) return;
  uint b = pc.first_block + item;
  uint slot = mesh_blocks[b].slot;
  uint r = gl_LocalInvocationID.x;
  vec4 t0 = uintBitsToFloat(load_voxel_quad(slot, FIELD_TSDF, 2u * r));
  vec4 t1 = uintBitsToFloat(load_voxel_quad(slot, FIELD_TSDF, 2u * r + 1u));
  vec4 w0 = uintBitsToFloat(load_voxel_quad(slot, FIELD_WEIGHT, 2u * r));
  vec4 w1 = uintBitsToFloat(load_voxel_quad(slot, FIELD_WEIGHT, 2u * r + 1u));
  uint observed = bits_of(greaterThan(w0, vec4(0.0))) | (bits_of(greaterThan(w1, vec4(0.0))) << 4);
  uint inside = bits_of(lessThan(t0, vec4(0.0))) | (bits_of(lessThan(t1, vec4(0.0))) << 4);
  occupancy[b * 64u + r] = observed | (inside << 8);
}
