#version 460
#extension GL_GOOGLE_include_directive : require
#include "common/core.glsl"
// Marching cubes, step 5: write the mesh. Each row writes its voxels'
// vertices (position interpolated along the owned edge, normal from the TSDF
// gradient, interpolated colour) at its block's vertex offset plus the row's
// prefix, then the triangles of its complete cubes, whose edges map to the
// vertex of the voxel owning each edge, in this block or a neighbour. One
// dispatch covers a chunk of blocks; outputs are relative to its base.
#include "common/mesh_volume.glsl"

layout(local_size_x = 64) in;
layout(std430, set = 0, binding = 11) writeonly buffer Positions { float positions[]; };
layout(std430, set = 0, binding = 12) writeonly buffer Normals { float normals[]; };
layout(std430, set = 0, binding = 13) writeonly buffer Colors { uint colors[]; };
layout(std430, set = 0, binding = 14) writeonly buffer Indices { uint indices[]; };
// For semantic meshes, each vertex's edge: both voxels' slots and local
// indices and the interpolation parameter, which mesh/semantic_vertices
// reads to interpolate the class confidences (a variant, not a branch).
layout(constant_id = 9) const bool WRITE_EDGES = false;
layout(std430, set = 0, binding = 15) writeonly buffer VertexEdges { uvec4 vertex_edges[]; };

ivec3 unit_axis(uint a) { return ivec3(a == 0u ? 1 : 0, a == 1u ? 1 : 0, a == 2u ? 1 : 0); }

// The slot and local index of voxel l (relative to block b); false when its
// block is absent.
bool locate_voxel(uint b, ivec3 l, out uint slot, out uint index) {
  uvec3 local;
  uint nb = block_of(b, l, local);
  slot = nb == NO_BLOCK ? 0u : mesh_blocks[nb].slot;
  index = local_voxel_index(local);
  return nb != NO_BLOCK;
}

// TSDF of voxel l (relative to block b); false when unobserved.
bool sample_voxel(uint b, ivec3 l, out float tsdf) {
  uint slot, i;
  bool present = locate_voxel(b, l, slot, i);
  tsdf = uintBitsToFloat(load_voxel_word(slot, FIELD_TSDF, i));
  return present && uintBitsToFloat(load_voxel_word(slot, FIELD_WEIGHT, i)) > 0.0;
}

// D_k at voxel l: central difference where both neighbours are observed,
// doubled one-sided difference where one is, else 0 (as the CPU reference).
vec3 gradient_at(uint b, ivec3 l, float f) {
  precise vec3 d = vec3(0.0);
  for (uint k = 0u; k < 3u; ++k) {
    float plus, minus;
    bool has_plus = sample_voxel(b, l + unit_axis(k), plus);
    bool has_minus = sample_voxel(b, l - unit_axis(k), minus);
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
  // Both ends of a vertex's edge are observed voxels.
  uint slot_a, ia, slot_b, ib;
  locate_voxel(b, l, slot_a, ia);
  locate_voxel(b, l + unit_axis(axis), slot_b, ib);
  float fa = uintBitsToFloat(load_voxel_word(slot_a, FIELD_TSDF, ia));
  float fb = uintBitsToFloat(load_voxel_word(slot_b, FIELD_TSDF, ib));
  uint ca = load_voxel_word(slot_a, FIELD_COLOR, ia);
  uint cb = load_voxel_word(slot_b, FIELD_COLOR, ib);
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
  uint r = lerp_channel(ca & 0xFFu, cb & 0xFFu, t);
  uint gr = lerp_channel((ca >> 8) & 0xFFu, (cb >> 8) & 0xFFu, t);
  uint bl = lerp_channel((ca >> 16) & 0xFFu, (cb >> 16) & 0xFFu, t);
  colors[out_index] = r | (gr << 8) | (bl << 16) | 0xFF000000u;
  if (WRITE_EDGES) vertex_edges[out_index] = uvec4(slot_a, slot_b, ia | (ib << 16), floatBitsToUint(t));
}

// Global index of the vertex on edge e of the cube anchored at l in block b:
// edge e runs along axis e / 4 from the voxel at l + offset (engine/mesh/
// mc_table.h), whose row lists its vertices voxel by voxel, x, y, z.
uint edge_vertex(uint b, ivec3 l, uint e) {
  uint axis = e / 4u;
  uint k = e % 4u;
  uvec2 others = axis == 0u ? uvec2(1u, 2u) : (axis == 1u ? uvec2(0u, 2u) : uvec2(0u, 1u));
  ivec3 owner = l;
  owner[others.x] += int(k & 1u);
  owner[others.y] += int(k >> 1);
  uvec3 local;
  uint nb = block_of(b, owner, local);  // a complete cube's owners always exist
  uint r = local.y + 8u * local.z;
  uint masks = vertex_masks[nb * 64u + r];
  uint vx = masks & 0xFFu, vy = (masks >> 8) & 0xFFu, vz = (masks >> 16) & 0xFFu;
  uint x = local.x;
  uint before = bits_below(vx, x) + bits_below(vy, x) + bits_below(vz, x);
  uint rank = (axis > 0u ? (vx >> x) & 1u : 0u) + (axis > 1u ? (vy >> x) & 1u : 0u);
  uint prefix = row_prefix[nb * 16u + (r >> 2)][r & 3u] & 0xFFFFu;
  return block_offsets[nb].x + prefix + before + rank;
}

void main() {
  uint item = flat_workgroup_index();
  if (item >= pc.block_count) return;
  uint b = pc.first_block + item;
  uint r = gl_LocalInvocationID.x;
  int y = int(r & 7u), z = int(r >> 3);
  uint row = b * 64u + r;
  uint masks = vertex_masks[row];
  uint complete = cubes[row] & 0xFFu;
  if (masks == 0u && complete == 0u) return;
  uint prefix = row_prefix[b * 16u + (r >> 2)][r & 3u];
  uvec2 offsets = block_offsets[b];

  // Loops run over set bits only: lavapipe executes a loop body for every
  // lane until all are done, and a body skipped by an if costs as much as
  // one run, so iterating over all 24 possible vertices would run emit_vertex
  // 24 times per row. Bit 3x + a of `order` is edge a of voxel x: lowest
  // first is mesh order.
  uint order = 0u;
  for (uint x = 0u; x < 8u; ++x) {
    for (uint a = 0u; a < 3u; ++a) order |= ((masks >> (8u * a + x)) & 1u) << (3u * x + a);
  }
  uint vertex = offsets.x + (prefix & 0xFFFFu);
  while (order != 0u) {
    uint k = uint(findLSB(order));
    order &= order - 1u;
    emit_vertex(b, ivec3(int(k / 3u), y, z), k % 3u, vertex);
    ++vertex;
  }
  if (complete == 0u) return;
  uint i00, i10, i01, i11;
  cube_rows(b, y, z, i00, i10, i01, i11);
  uint triangle = offsets.y + (prefix >> 16) - pc.triangle_base;
  uint left = complete;
  while (left != 0u) {
    uint x = uint(findLSB(left));
    left &= left - 1u;
    uint config = cube_config(x, i00, i10, i01, i11);
    int count = mc_entry(config, 0u);
    for (int j = 0; j < count; ++j) {
      for (uint k = 0u; k < 3u; ++k) {
        indices[3u * triangle + k] = edge_vertex(b, ivec3(int(x), y, z), uint(mc_entry(config, 1u + 3u * uint(j) + k)));
      }
      ++triangle;
    }
  }
}
