#version 460
#extension GL_GOOGLE_include_directive : require
#include "common/core.glsl"
// Marching cubes, step 1: each row's observed and inside masks, and the
// row's TSDF samples (UNOBSERVED where the weight is 0), which the vertex
// pass reads instead of the pool's two fields through the slot (unless the
// samples of the whole list would not fit one binding: SAMPLES_IN_POOL). The empty
// stand-in block (pc.empty_block) comes out unobserved.
#include "common/mesh_volume.glsl"

// Four blocks a workgroup: lavapipe pays per workgroup too.
layout(local_size_x = 256) in;

uint bits_of(bvec4 v) { return uint(v.x) | (uint(v.y) << 1) | (uint(v.z) << 2) | (uint(v.w) << 3); }

void main() {
  uint item = flat_workgroup_index() * 4u + gl_LocalInvocationID.x / 64u;
  if (item >= pc.block_count) return;
  uint b = pc.first_block + item;
  bool real = b != pc.empty_block;
  uint slot = real ? mesh_blocks[b].w : 0u;
  uint r = gl_LocalInvocationID.x % 64u;
  uvec4 s0 = load_voxel_quad(slot, FIELD_SAMPLE, 2u * r), s1 = load_voxel_quad(slot, FIELD_SAMPLE, 2u * r + 1u);
  vec4 t0 = sample_tsdf(s0), t1 = sample_tsdf(s1);
  vec4 w0 = sample_weight(s0), w1 = sample_weight(s1);
  bvec4 o0 = greaterThan(w0, vec4(0.0)), o1 = greaterThan(w1, vec4(0.0));
  if (!real) {
    o0 = bvec4(false);
    o1 = bvec4(false);
  }
  uint observed = bits_of(o0) | (bits_of(o1) << 4);
  uint inside = bits_of(lessThan(t0, vec4(0.0))) | (bits_of(lessThan(t1, vec4(0.0))) << 4);
  store_occupancy(b * 64u + r, observed | ((inside & observed) << 8));
  if (!SAMPLES_IN_POOL) {
    samples[b * 128u + 2u * r] = mix(vec4(UNOBSERVED), t0, o0);
    samples[b * 128u + 2u * r + 1u] = mix(vec4(UNOBSERVED), t1, o1);
  }
}
