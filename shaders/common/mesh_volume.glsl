// What the marching-cubes passes share (engine/mesh/marching_cubes.h): the
// sorted list of blocks being meshed, each block's 27 neighbours (as indices
// into that list), the voxels through the pool's page table, and per-voxel
// scratch in pages of their own (uint16 words: cube info, then vertex info).
//
// Before including, define VOXEL_PAGE_TABLE_BINDING, MESH_BLOCKS_BINDING,
// NEIGHBORS_BINDING and SCRATCH_PAGE_TABLE_BINDING. Specialization constant 1
// is the scratch's blocks per page.

#ifndef MESH_VOLUME_GLSL
#define MESH_VOLUME_GLSL

#extension GL_EXT_shader_16bit_storage : require
#extension GL_EXT_shader_explicit_arithmetic_types_int16 : require

#include "common/voxel_pool.glsl"

const uint NO_BLOCK = 0xFFFFFFFFu;

// cube info: the cube whose lowest corner is this voxel, and the edges the
// voxel owns (to +x, +y, +z).
const uint CUBE_CONFIG_MASK = 0xFFu;  // bit c: corner c inside (tsdf < 0)
const uint CUBE_COMPLETE = 0x100u;    // all 8 corners observed
const uint EDGE_CROSSED_SHIFT = 9u;   // 3 bits: both ends observed, signs differ
// vertex info: which owned edges carry a vertex, and the block-local index of
// the voxel's first vertex.
const uint VERTEX_BITS_MASK = 0x7u;
const uint VERTEX_PREFIX_SHIFT = 3u;

struct MeshBlock {
  ivec3 coord;
  uint slot;
};

layout(constant_id = 1) const uint SCRATCH_BLOCKS_PER_PAGE = 1024u;

layout(std430, set = 0, binding = MESH_BLOCKS_BINDING) readonly buffer MeshBlocks { MeshBlock mesh_blocks[]; };
layout(std430, set = 0, binding = NEIGHBORS_BINDING) readonly buffer Neighbors { uint neighbors[]; };

layout(buffer_reference, std430, buffer_reference_align = 2) buffer ScratchPage { uint16_t words[]; };
layout(std430, set = 0, binding = SCRATCH_PAGE_TABLE_BINDING) readonly buffer ScratchPageTable {
  uint64_t scratch_pages[];
};

uint neighbor_of(uint b, ivec3 d) {
  if (d == ivec3(0)) return b;
  return neighbors[b * 27u + uint((d.x + 1) + 3 * (d.y + 1) + 9 * (d.z + 1))];
}

// The block and local coordinate of voxel `l` given relative to block `b`
// (each component in -8 .. 15); false when that block is not allocated.
bool locate_voxel(uint b, ivec3 l, out uint nb, out uvec3 nl) {
  nb = neighbor_of(b, l >> 3);  // arithmetic shift: -1 >> 3 == -1
  nl = uvec3(l & 7);
  return nb != NO_BLOCK;
}

// The voxel at `l` relative to block `b`; false when it is not observed.
bool observed_voxel(uint b, ivec3 l, out Voxel v) {
  uint nb;
  uvec3 nl;
  v = Voxel(0.0, 0.0, 0u);
  if (!locate_voxel(b, l, nb, nl)) return false;
  uint slot = mesh_blocks[nb].slot;
  v = voxel_page(slot).voxels[voxel_index_in_page(slot, local_voxel_index(nl))];
  return v.weight > 0.0;
}

ScratchPage scratch_page(uint b) { return ScratchPage(scratch_pages[b / SCRATCH_BLOCKS_PER_PAGE]); }
uint cube_info_index(uint b, uint local) { return (b % SCRATCH_BLOCKS_PER_PAGE) * 1024u + local; }
uint vertex_info_index(uint b, uint local) { return (b % SCRATCH_BLOCKS_PER_PAGE) * 1024u + 512u + local; }

uint read_cube_info(uint b, uvec3 l) {
  return uint(scratch_page(b).words[cube_info_index(b, local_voxel_index(l))]);
}
uint read_vertex_info(uint b, uvec3 l) {
  return uint(scratch_page(b).words[vertex_info_index(b, local_voxel_index(l))]);
}

// Cube info of the voxel at `l` relative to `b`; 0 (incomplete, no crossings)
// when its block is absent.
uint cube_info_at(uint b, ivec3 l) {
  uint nb;
  uvec3 nl;
  if (!locate_voxel(b, l, nb, nl)) return 0u;
  return read_cube_info(nb, nl);
}

ivec3 unit_axis(uint a) { return ivec3(a == 0u ? 1 : 0, a == 1u ? 1 : 0, a == 2u ? 1 : 0); }

// The two axes other than `a`, in increasing order.
uvec2 other_axes(uint a) { return a == 0u ? uvec2(1u, 2u) : (a == 1u ? uvec2(0u, 2u) : uvec2(0u, 1u)); }

// Edge e of a cube (engine/mesh/mc_table.h): axis e / 4, owner voxel at the
// offset given by the bits of e % 4 along the other two axes.
ivec3 edge_owner_offset(uint e, out uint axis) {
  axis = e / 4u;
  uint k = e % 4u;
  uvec2 o = other_axes(axis);
  ivec3 off = ivec3(0);
  off[o.x] = int(k & 1u);
  off[o.y] = int(k >> 1);
  return off;
}

// The workgroup layout all mesh passes share: 64 invocations per block, each
// taking 8 voxels that are consecutive in local-index order (x = 0..7 at
// y = i % 8, z = i / 8), so per-invocation prefix sums compose in mesh order.
uvec3 voxel_of(uint invocation, uint x) { return uvec3(x, invocation & 7u, invocation >> 3); }

#endif  // MESH_VOLUME_GLSL
