#version 460
#extension GL_GOOGLE_include_directive : require
#include "common/core.glsl"
// Marching cubes, step 4: per row, list the row's vertices (which voxel and
// axis each is, for mesh/emit_vertices) at its block's vertex offset plus
// the row's prefix, and write the triangles of its cubes that have any,
// whose edges map to the vertex of the voxel owning each edge, in this
// block or a neighbour: one shared vertex per edge, no cracks at seams. One
// dispatch covers a chunk of blocks; outputs are relative to its base.
#include "common/mesh_volume.glsl"

// Four blocks a workgroup: lavapipe pays per workgroup too.
layout(local_size_x = 256) in;
layout(std430, set = 0, binding = 13) writeonly buffer VertexList { uint vertex_list[]; };
// Per triangle: its three vertex indices and a pad, one store (the host
// drops the pad).
layout(std430, set = 0, binding = 14) writeonly buffer Triangles { uvec4 triangles_out[]; };
// The blocks that have vertices or triangles, in mesh order (the host
// knows them from the counts); pc.first_block and block_count index it.
layout(std430, set = 0, binding = 15) readonly buffer EmitBlocks { uint emit_blocks[]; };

// Global index of the vertex on edge e of the cube anchored at (x, y, z) in
// block b: edge e runs along axis e / 4 from the voxel at the cube origin
// plus the edge's offset (engine/mesh/mc_table.h), whose row lists its
// vertices voxel by voxel, x, y, z.
uint edge_vertex(uint b, uvec3 l, uint e) {
  uint axis = e / 4u;
  uint k = e % 4u;
  // The other two axes, in increasing order, step by bits 0 and 1 of k.
  uint lo_bit = k & 1u, hi_bit = k >> 1;
  uvec3 owner = l + uvec3(axis == 0u ? 0u : lo_bit, axis == 0u ? lo_bit : (axis == 1u ? 0u : hi_bit),
                          axis == 2u ? 0u : hi_bit);
  uint nb = neighbor_of(b, ivec3(owner >> 3));  // a complete cube's owners always exist
  uvec3 local = owner & 7u;
  uvec2 row = load_vertex_row(nb * 64u + local.y + 8u * local.z);
  uint vx = row.x & 0xFFu, vy = (row.x >> 8) & 0xFFu, vz = (row.x >> 16) & 0xFFu;
  uint x = local.x;
  uint before = bits_below(vx, x) + bits_below(vy, x) + bits_below(vz, x);
  uint rank = (axis > 0u ? (vx >> x) & 1u : 0u) + (axis > 1u ? (vy >> x) & 1u : 0u);
  return block_offsets[nb].x + (row.y & 0xFFFFu) + before + rank;
}

void main() {
  uint item = flat_workgroup_index() * 4u + gl_LocalInvocationID.x / 64u;
  if (item >= pc.block_count) return;
  uint b = emit_blocks[pc.first_block + item];
  uint r = gl_LocalInvocationID.x % 64u;
  uint y = r & 7u, z = r >> 3;
  uvec2 row = load_vertex_row(b * 64u + r);
  uint meshed = load_cube_mask(b * 64u + r).y >> 8;
  uvec2 configs = load_cube_config(b * 64u + r);
  uvec2 offsets = block_offsets[b];

  // Loops run over set bits only: lavapipe executes a loop body for every
  // lane until all are done, so iterating over all 24 possible vertices
  // would cost 24 bodies per row. Bit 3x + a of `order` is edge a of voxel
  // x: lowest first is mesh order.
  uint order = 0u;
  for (uint x = 0u; x < 8u; ++x) {
    for (uint a = 0u; a < 3u; ++a) order |= ((row.x >> (8u * a + x)) & 1u) << (3u * x + a);
  }
  uint vertex = offsets.x + (row.y & 0xFFFFu) - pc.vertex_base;
  uint voxel_base = (b << 11) | (r << 3);
  while (order != 0u) {
    uint k = uint(findLSB(order));
    order &= order - 1u;
    // Descriptor: block, axis, local voxel index (x + 8 row).
    vertex_list[vertex] = voxel_base | ((k % 3u) << 9) | (k / 3u);
    ++vertex;
  }

  // One flat loop over the row's triangles (cube by cube, each cube's in
  // table order), so the loop runs as often as the busiest lane has
  // triangles, not cubes times triangles.
  uint left = meshed & 0xFFu;
  uint triangle = offsets.y + (row.y >> 16) - pc.triangle_base;
  uint x = uint(findLSB(left)) & 7u;
  uint config = ((x < 4u ? configs.x : configs.y) >> (8u * (x & 3u))) & 0xFFu;
  int j = 0;
  int count = mc_entry(config, 0u);
  while (left != 0u) {
    uvec3 l = uvec3(x, y, z);
    uint e = 1u + 3u * uint(j);
    triangles_out[triangle] = uvec4(edge_vertex(b, l, uint(mc_entry(config, e))),
                                    edge_vertex(b, l, uint(mc_entry(config, e + 1u))),
                                    edge_vertex(b, l, uint(mc_entry(config, e + 2u))), 0u);
    ++triangle;
    if (++j == count) {
      left &= left - 1u;
      x = uint(findLSB(left)) & 7u;
      config = ((x < 4u ? configs.x : configs.y) >> (8u * (x & 3u))) & 0xFFu;
      j = 0;
      count = mc_entry(config, 0u);
    }
  }
}
