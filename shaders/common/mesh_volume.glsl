// What the marching-cubes passes share (engine/mesh/marching_cubes.h). The
// volume is meshed block by block, one invocation per x-row of 8 voxels
// (row r = y + 8z), and the passes speak in 8-bit row masks, so a row's
// cubes are classified with a handful of bit operations rather than 64 voxel
// reads:
//   occupancy  bits 0-7 observed (weight > 0), bits 8-15 inside (tsdf < 0)
//   cubes      bits 0-7 the cube anchored at x is complete (8 observed
//              corners); bits 8-15, 16-23, 24-31: the voxel's owned edge
//              along x, y, z crosses the surface (ends observed, signs differ)
//   vertices   bits 0-7, 8-15, 16-23: that owned edge carries a vertex (it
//              crosses and lies on a complete cube)
//   counts     bits 0-7 the row's vertices, bits 8-15 its triangles
//   prefix     bits 0-15 vertices, bits 16-31 triangles in earlier rows of
//              the block
// Every pass binds the same list (engine/mesh/marching_cubes.cpp).

#ifndef MESH_VOLUME_GLSL
#define MESH_VOLUME_GLSL

#define VOXEL_PAGES_BINDING 0
#define VOXEL_POOL_READONLY
#include "common/voxel_pool.glsl"

const uint NO_BLOCK = 0xFFFFFFFFu;

struct MeshBlock {
  ivec3 coord;
  uint slot;
};

layout(std430, set = 0, binding = 1) readonly buffer MeshBlocks { MeshBlock mesh_blocks[]; };
layout(std430, set = 0, binding = 2) readonly buffer Neighbors { uint neighbors[]; };
layout(std430, set = 0, binding = 3) buffer Occupancy { uint occupancy[]; };
layout(std430, set = 0, binding = 4) buffer Cubes { uint cubes[]; };
layout(std430, set = 0, binding = 5) buffer Vertices { uint vertex_masks[]; };
layout(std430, set = 0, binding = 6) buffer Counts { uvec4 row_counts[]; };   // 16 per block
layout(std430, set = 0, binding = 7) buffer Prefix { uvec4 row_prefix[]; };   // 16 per block
layout(std430, set = 0, binding = 8) readonly buffer BlockOffsets { uvec2 block_offsets[]; };
layout(std430, set = 0, binding = 9) writeonly buffer BlockTotals { uvec2 block_totals[]; };
// Triangle count and edges per configuration (engine/mesh/mc_table.h), 16
// ints a row, as ivec4s: a uniform buffer, read with one gather per lane.
layout(std140, set = 0, binding = 10) uniform McTable { ivec4 mc_table[1024]; };

layout(push_constant) uniform Push {
  uint first_block;
  uint block_count;
  uint vertex_base;
  uint triangle_base;
  float voxel_size;
} pc;

uint neighbor_of(uint b, ivec3 d) {
  if (d == ivec3(0)) return b;
  return neighbors[b * 27u + uint((d.x + 1) + 3 * (d.y + 1) + 9 * (d.z + 1))];
}

// The block holding voxel `l`, given relative to block b (each component
// in -8 .. 15), and its local coordinate there; NO_BLOCK when absent.
uint block_of(uint b, ivec3 l, out uvec3 local) {
  local = uvec3(l & 7);
  return neighbor_of(b, l >> 3);  // arithmetic shift: -1 >> 3 == -1
}

// Global index of the row holding voxel `l` relative to b, or NO_BLOCK.
uint row_index(uint b, ivec3 l) {
  uvec3 local;
  uint nb = block_of(b, l, local);
  return nb == NO_BLOCK ? NO_BLOCK : nb * 64u + local.y + 8u * local.z;
}

// The row mask word of row (dy, dz) relative to (y, z) in the block dx
// along x, from `buffer_name`; 0 where the block is absent.
#define ROW_WORD(buffer_name, b, dx, y, z)                               \
  (row_index((b), ivec3(8 * (dx), (y), (z))) == NO_BLOCK                 \
       ? 0u                                                              \
       : buffer_name[row_index((b), ivec3(8 * (dx), (y), (z)))])

uint cube_config(uint x, uint i00, uint i10, uint i01, uint i11) {
  // Corner c = (dx, dy, dz) sits in row (dy, dz) at bit x + dx; 9-bit rows.
  return ((i00 >> x) & 1u) | (((i00 >> (x + 1u)) & 1u) << 1) | (((i10 >> x) & 1u) << 2) |
         (((i10 >> (x + 1u)) & 1u) << 3) | (((i01 >> x) & 1u) << 4) | (((i01 >> (x + 1u)) & 1u) << 5) |
         (((i11 >> x) & 1u) << 6) | (((i11 >> (x + 1u)) & 1u) << 7);
}

int mc_entry(uint config, uint k) { return mc_table[config * 4u + (k >> 2)][k & 3u]; }

// The 9-bit inside masks of the four rows a row's cubes span: row (y+dy,
// z+dz), with bit 8 the first voxel of the same row in the +x block.
void cube_rows(uint b, int y, int z, out uint i00, out uint i10, out uint i01, out uint i11) {
  uint r00 = ROW_WORD(occupancy, b, 0, y, z), p00 = ROW_WORD(occupancy, b, 1, y, z);
  uint r10 = ROW_WORD(occupancy, b, 0, y + 1, z), p10 = ROW_WORD(occupancy, b, 1, y + 1, z);
  uint r01 = ROW_WORD(occupancy, b, 0, y, z + 1), p01 = ROW_WORD(occupancy, b, 1, y, z + 1);
  uint r11 = ROW_WORD(occupancy, b, 0, y + 1, z + 1), p11 = ROW_WORD(occupancy, b, 1, y + 1, z + 1);
  i00 = ((r00 >> 8) & 0xFFu) | (((p00 >> 8) & 1u) << 8);
  i10 = ((r10 >> 8) & 0xFFu) | (((p10 >> 8) & 1u) << 8);
  i01 = ((r01 >> 8) & 0xFFu) | (((p01 >> 8) & 1u) << 8);
  i11 = ((r11 >> 8) & 0xFFu) | (((p11 >> 8) & 1u) << 8);
}

uint bits_below(uint mask, uint x) { return bitCount(mask & ((1u << x) - 1u)); }

#endif  // MESH_VOLUME_GLSL
