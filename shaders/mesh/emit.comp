#version 460
#extension GL_GOOGLE_include_directive : require
#include "common/core.glsl"
// Writes the mesh: each voxel's vertices (position interpolated on its owned
// edge, normal from the TSDF gradient, interpolated colour) at its block's
// vertex offset plus its prefix, and its cube's triangles, whose edges map to
// the vertex of the voxel owning each edge, in this block or a neighbour.
// One dispatch covers a chunk of blocks; outputs are relative to its base.
#define VOXEL_PAGE_TABLE_BINDING 0
#define MESH_BLOCKS_BINDING 1
#define NEIGHBORS_BINDING 2
#define SCRATCH_PAGE_TABLE_BINDING 3
#include "common/mesh_volume.glsl"

layout(local_size_x = 64) in;
layout(std430, set = 0, binding = 4) readonly buffer McTable { int mc_table[]; };
layout(std430, set = 0, binding = 5) readonly buffer BlockOffsets { uvec2 block_offsets[]; };
layout(std430, set = 0, binding = 6) writeonly buffer Positions { float positions[]; };
layout(std430, set = 0, binding = 7) writeonly buffer Normals { float normals[]; };
layout(std430, set = 0, binding = 8) writeonly buffer Colors { uint colors[]; };
layout(std430, set = 0, binding = 9) writeonly buffer Indices { uint indices[]; };
layout(push_constant) uniform Push {
  uint first_block;
  uint block_count;
  uint vertex_base;
  uint triangle_base;
  float voxel_size;
} pc;

shared uint scan[64];

float tsdf_or(uint b, ivec3 l, out bool ok) {
  Voxel v;
  ok = observed_voxel(b, l, v);
  return v.tsdf;
}

// D_k at voxel l: central difference where both neighbours are observed,
// doubled one-sided difference where one is, else 0.
vec3 gradient_at(uint b, ivec3 l, float f) {
  precise vec3 d = vec3(0.0);
  for (uint k = 0u; k < 3u; ++k) {
    bool has_plus, has_minus;
    float plus = tsdf_or(b, l + unit_axis(k), has_plus);
    float minus = tsdf_or(b, l - unit_axis(k), has_minus);
    if (has_plus && has_minus) {
      d[k] = plus - minus;
    } else if (has_plus) {
      d[k] = 2.0 * (plus - f);
    } else if (has_minus) {
      d[k] = 2.0 * (f - minus);
    }
  }
  return d;
}

uint lerp_channel(uint a, uint b, float t) {
  precise float ca = float(a);
  precise float c = ca + t * (float(b) - ca);
  return uint(clamp(roundEven(c), 0.0, 255.0));
}

void emit_vertex(uint b, ivec3 l, uint axis, uint index) {
  Voxel va, vb;
  observed_voxel(b, l, va);
  observed_voxel(b, l + unit_axis(axis), vb);
  precise float fa = va.tsdf;
  precise float fb = vb.tsdf;
  precise float t = fa / (fa - fb);
  ivec3 g = mesh_blocks[b].coord * int(BLOCK_SIDE) + l;
  uint out_index = index - pc.vertex_base;
  for (uint i = 0u; i < 3u; ++i) {
    precise float gi = float(g[i]);
    precise float p = (i == axis ? gi + t : gi) * pc.voxel_size;
    positions[3u * out_index + i] = p;
  }
  vec3 da = gradient_at(b, l, fa);
  vec3 db = gradient_at(b, l + unit_axis(axis), fb);
  precise vec3 n = (1.0 - t) * da + t * db;
  precise float len2 = n.x * n.x + n.y * n.y + n.z * n.z;
  if (len2 < 1e-20) {
    n = vec3(0.0);
    n[axis] = fb - fa > 0.0 ? 1.0 : -1.0;
  } else {
    precise float len = sqrt(len2);
    n = n / len;
  }
  for (uint i = 0u; i < 3u; ++i) normals[3u * out_index + i] = n[i];
  uint r = lerp_channel(va.rgba & 0xFFu, vb.rgba & 0xFFu, t);
  uint gr = lerp_channel((va.rgba >> 8) & 0xFFu, (vb.rgba >> 8) & 0xFFu, t);
  uint bl = lerp_channel((va.rgba >> 16) & 0xFFu, (vb.rgba >> 16) & 0xFFu, t);
  colors[out_index] = r | (gr << 8) | (bl << 16) | 0xFF000000u;
}

// Global index of the vertex on cube edge e of the cube at l in block b.
uint edge_vertex(uint b, ivec3 l, uint e) {
  uint axis;
  ivec3 owner = l + edge_owner_offset(e, axis);
  uint nb;
  uvec3 nl;
  locate_voxel(b, owner, nb, nl);  // a complete cube's owners always exist
  uint vinfo = read_vertex_info(nb, nl);
  uint rank = bitCount(vinfo & VERTEX_BITS_MASK & ((1u << axis) - 1u));
  return block_offsets[nb].x + (vinfo >> VERTEX_PREFIX_SHIFT) + rank;
}

void main() {
  uint item = flat_workgroup_index();
  if (item >= pc.block_count) return;
  uint b = pc.first_block + item;
  uint inv = gl_LocalInvocationID.x;

  uint triangles = 0u;
  for (uint x = 0u; x < BLOCK_SIDE; ++x) {
    uint info = read_cube_info(b, voxel_of(inv, x));
    if ((info & CUBE_COMPLETE) != 0u) triangles += uint(mc_table[(info & CUBE_CONFIG_MASK) * 16u]);
  }
  scan[inv] = triangles;
  barrier();
  for (uint offset = 1u; offset < 64u; offset <<= 1) {
    uint add = inv >= offset ? scan[inv - offset] : 0u;
    barrier();
    scan[inv] += add;
    barrier();
  }
  uint triangle = block_offsets[b].y + scan[inv] - triangles;

  for (uint x = 0u; x < BLOCK_SIDE; ++x) {
    uvec3 l = voxel_of(inv, x);
    uint vinfo = read_vertex_info(b, l);
    uint vertex = block_offsets[b].x + (vinfo >> VERTEX_PREFIX_SHIFT);
    for (uint a = 0u; a < 3u; ++a) {
      if ((vinfo & (1u << a)) == 0u) continue;
      emit_vertex(b, ivec3(l), a, vertex);
      ++vertex;
    }
    uint info = read_cube_info(b, l);
    if ((info & CUBE_COMPLETE) == 0u) continue;
    uint row = (info & CUBE_CONFIG_MASK) * 16u;
    int count = mc_table[row];
    for (int j = 0; j < count; ++j) {
      uint out_tri = triangle - pc.triangle_base;
      for (int k = 0; k < 3; ++k) {
        indices[3u * out_tri + uint(k)] = edge_vertex(b, ivec3(l), uint(mc_table[row + 1u + uint(3 * j + k)]));
      }
      ++triangle;
    }
  }
}
