#version 460
#extension GL_GOOGLE_include_directive : require
#include "common/core.glsl"
// Marching cubes, step 5: one invocation per vertex of the chunk, as
// mesh/emit listed them: position interpolated along the owned edge, normal
// from the interpolated central-difference TSDF gradient at both ends,
// colour interpolated. One vertex per lane keeps every lane busy; a loop
// over a row's vertices ran as often as the row with the most. TSDF values
// come from the samples array (one load, UNOBSERVED built in) or, for lists
// too long for it, from the pool (SAMPLES_IN_POOL); colours from the pool.
#include "common/mesh_volume.glsl"

layout(local_size_x = 64) in;
layout(std430, set = 0, binding = 13) readonly buffer VertexList { uint vertex_list[]; };
// Per vertex: position (float bits) and RGBA8 colour; the normal and a pad.
layout(std430, set = 0, binding = 14) writeonly buffer Vertices { uvec4 vertices_out[]; };
layout(std430, set = 0, binding = 15) writeonly buffer Normals { vec4 normals_out[]; };
// For semantic meshes, each vertex's edge: both voxels' slots and local
// indices and the interpolation parameter, which mesh/semantic_vertices
// reads to interpolate the class confidences (a variant, not a branch).
layout(constant_id = 9) const bool WRITE_EDGES = false;
layout(std430, set = 0, binding = 16) writeonly buffer VertexEdges { uvec4 vertex_edges[]; };

ivec3 unit_axis(uint a) { return ivec3(a == 0u ? 1 : 0, a == 1u ? 1 : 0, a == 2u ? 1 : 0); }

uint local_index_of(ivec3 p) {
  uvec3 q = uvec3(p & 7);
  return q.x + 8u * (q.y + 8u * q.z);
}

// The sample of voxel p (relative to block b, each component in -1 .. 9)
// and the list index of its block.
float sample_at(uint b, ivec3 p, out uint block) {
  block = neighbor_of(b, p >> 3);  // arithmetic shift: -1 >> 3 == -1
  return sample_of(block, local_index_of(p));
}
float sample_at(uint b, ivec3 p) {
  uint block;
  return sample_at(b, p, block);
}

// D_k at a voxel of value f from its neighbours along k: central difference
// where both are observed, doubled one-sided difference where one is, else
// 0 (as the CPU reference).
float difference(float minus, float f, float plus) {
  bool has_plus = is_observed(plus), has_minus = is_observed(minus);
  precise float central = plus - minus;
  precise float forward = 2.0 * (plus - f);
  precise float backward = 2.0 * (f - minus);
  return has_plus ? (has_minus ? central : forward) : (has_minus ? backward : 0.0);
}

vec3 place(uint axis, float along, float first, float second) {
  // `first` and `second`: the other two axes in increasing order.
  return axis == 0u ? vec3(along, first, second) : (axis == 1u ? vec3(first, along, second) : vec3(first, second, along));
}

uint lerp_channel(uint a, uint b, float t) {
  precise float ca = float(a);
  precise float c = ca + t * (float(b) - ca);
  return uint(clamp(roundEven(c), 0.0, 255.0));
}

void main() {
  uint v = flat_invocation_index();
  if (v >= pc.block_count) return;
  uint d = vertex_list[v];
  uint b = d >> 11, axis = (d >> 9) & 3u, ia = d & 511u;
  ivec3 l = ivec3(ia & 7u, (ia >> 3) & 7u, ia >> 6);
  ivec3 e = unit_axis(axis);
  ivec3 u1 = unit_axis(axis == 0u ? 1u : 0u), u2 = unit_axis(axis == 2u ? 1u : 2u);
  ivec3 m = l + e;  // the edge's other end
  uint block_m;
  float fa = sample_of(b, ia);
  float fb = sample_at(b, m, block_m);
  uint ib = local_index_of(m);
  // Both ends' gradients: along the edge they share fa and fb.
  vec3 da = place(axis, difference(sample_at(b, l - e), fa, fb),
                  difference(sample_at(b, l - u1), fa, sample_at(b, l + u1)),
                  difference(sample_at(b, l - u2), fa, sample_at(b, l + u2)));
  vec3 db = place(axis, difference(fa, fb, sample_at(b, m + e)),
                  difference(sample_at(b, m - u1), fb, sample_at(b, m + u1)),
                  difference(sample_at(b, m - u2), fb, sample_at(b, m + u2)));

  uvec4 block_a = mesh_blocks[b];
  uint slot_a = block_a.w, slot_b = mesh_blocks[block_m].w;
  uint ca = load_voxel_word(slot_a, FIELD_COLOR, ia);
  uint cb = load_voxel_word(slot_b, FIELD_COLOR, ib);
  precise float t = fa / (fa - fb);
  ivec3 g = ivec3(block_a.xyz) * int(BLOCK_SIDE) + l;
  precise vec3 p;
  for (uint i = 0u; i < 3u; ++i) {
    precise float gi = float(g[i]);
    p[i] = (i == axis ? gi + t : gi) * pc.voxel_size;
  }
  precise vec3 n = (1.0 - t) * da + t * db;
  precise float len2 = n.x * n.x + n.y * n.y + n.z * n.z;
  if (len2 < 1e-20) {
    n = place(axis, fb - fa > 0.0 ? 1.0 : -1.0, 0.0, 0.0);
  } else {
    precise float len = sqrt(len2);
    n = n / len;
  }
  uint r = lerp_channel(ca & 0xFFu, cb & 0xFFu, t);
  uint gr = lerp_channel((ca >> 8) & 0xFFu, (cb >> 8) & 0xFFu, t);
  uint bl = lerp_channel((ca >> 16) & 0xFFu, (cb >> 16) & 0xFFu, t);
  vertices_out[v] = uvec4(floatBitsToUint(p), r | (gr << 8) | (bl << 16) | 0xFF000000u);
  normals_out[v] = vec4(n, 0.0);
  if (WRITE_EDGES) vertex_edges[v] = uvec4(slot_a, slot_b, ia | (ib << 16), floatBitsToUint(t));
}
