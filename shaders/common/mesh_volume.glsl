// What the marching-cubes passes share (engine/mesh/marching_cubes.h). The
// volume is meshed block by block; a block's rows are x-rows of 8 voxels
// (row r = y + 8z), and the passes speak in 8-bit row masks, so a row's
// cubes are classified with a handful of bit operations rather than 64 voxel
// reads. Per-mesh arrays are indexed by the block's place in the mesh list;
// one extra block at index pc.empty_block (= the list's length) stands for
// every absent neighbour: nothing observed, no cubes, no vertices. So a
// neighbour lookup never needs a test, and lavapipe, which runs both sides
// of every branch, pays for one load, not for a load and a select chain.
//
//   occupancy    per row: bits 0-7 observed (weight > 0), bits 8-15 inside
//   samples      per voxel: the TSDF where observed, else UNOBSERVED (quads);
//                only with SAMPLES_IN_POOL false (below)
//   cube_masks   per row, uvec2: x = bits 0-7 the cube anchored at x is
//                complete (8 observed corners), bits 8-15, 16-23, 24-31 the
//                voxel's owned edge along x, y, z crosses (ends observed,
//                signs differ); y = bits 0-7 the row's triangles, bits 8-15
//                the cubes that have triangles
//   cube_configs per row, uvec2: the 8 cubes' configurations, a byte each
//   vertex_rows  per row, uvec2: x = bits 0-23 the owned edges along x, y, z
//                that carry a vertex (they cross and lie on a complete cube),
//                bits 24-31 how many; y = vertices (bits 0-15) and triangles
//                (bits 16-31) in earlier rows of the block
// Every pass binds these (bindings 0-12, engine/mesh/mesh_passes.h); emit
// and emit_vertices bind their outputs after them. The per-block arrays fit
// one binding (128 MiB on lavapipe) up to 262,143 blocks (512 bytes a block
// at most); past that the passes run the ARRAYS_BY_ADDRESS variant, which
// reaches the row arrays and the neighbour lists through the device
// addresses in the push constants (a binding of each array's first part
// is still bound, unread). The samples (2 KiB a block) fit 65,535 blocks,
// so past that the passes run the SAMPLES_IN_POOL variant, which reads TSDF
// and weight from the pool instead.

#ifndef MESH_VOLUME_GLSL
#define MESH_VOLUME_GLSL

#define VOXEL_POOL_BINDING 0
#define VOXEL_PAGE_BINDING 11
#define VOXEL_TEXELS_BINDING 12
#include "common/voxel_pool.glsl"

// What samples hold for an unobserved voxel; observed TSDF values lie in
// [-1, 1].
const float UNOBSERVED = 1.0e30;
bool is_observed(float sample_value) { return sample_value < 1.0e29; }

// xyz: block coordinate (int bits), w: the block's pool slot.
layout(std430, set = 0, binding = 1) readonly buffer MeshBlocks { uvec4 mesh_blocks[]; };
// 27 per block: list index of the block at offset (dx, dy, dz) in -1 .. 1,
// at (dx + 1) + 3 (dy + 1) + 9 (dz + 1); pc.empty_block where absent.
layout(std430, set = 0, binding = 2) readonly buffer Neighbors { uint neighbors[]; };
layout(std430, set = 0, binding = 3) buffer Occupancy { uint occupancy[]; };
layout(std430, set = 0, binding = 4) buffer Samples { vec4 samples[]; };  // 128 per block
layout(std430, set = 0, binding = 5) buffer CubeMasks { uvec2 cube_masks[]; };
layout(std430, set = 0, binding = 10) buffer CubeConfigs { uvec2 cube_configs[]; };
layout(constant_id = 10) const bool SAMPLES_IN_POOL = false;
layout(std430, set = 0, binding = 6) buffer VertexRows { uvec2 vertex_rows[]; };
layout(std430, set = 0, binding = 7) readonly buffer BlockOffsets { uvec2 block_offsets[]; };
layout(std430, set = 0, binding = 8) writeonly buffer BlockTotals { uvec2 block_totals[]; };
// Triangle count and edges per configuration (engine/mesh/mc_table.h), 16
// ints a row, as ivec4s: a uniform buffer, read with one gather per lane.
layout(std140, set = 0, binding = 9) uniform McTable { ivec4 mc_table[1024]; };

layout(push_constant) uniform Push {
  uint first_block;   // the first block (or vertex) this dispatch covers
  uint block_count;   // how many
  uint empty_block;   // index of the stand-in for absent blocks
  uint vertex_base;   // the chunk's first vertex and triangle
  uint triangle_base;
  float voxel_size;
  // The arrays' device addresses, read with ARRAYS_BY_ADDRESS only.
  uvec2 occupancy_address, neighbors_address, cube_masks_address, cube_configs_address, vertex_rows_address;
} pc;

layout(constant_id = 15) const bool ARRAYS_BY_ADDRESS = false;
layout(buffer_reference, std430, buffer_reference_align = 4) buffer MeshWords { uint words[]; };
// A uvec2 record as one 64-bit component: one lane loop a load on lavapipe.
layout(buffer_reference, std430, buffer_reference_align = 8) buffer MeshPairs { uint64_t pairs[]; };

// (ARRAYS_BY_ADDRESS is a specialisation constant: the pipeline keeps one
// side of each test.)
uint load_occupancy(uint i) {
  if (ARRAYS_BY_ADDRESS) return MeshWords(pc.occupancy_address).words[i];
  return occupancy[i];
}
void store_occupancy(uint i, uint v) {
  if (ARRAYS_BY_ADDRESS) {
    MeshWords(pc.occupancy_address).words[i] = v;
  } else {
    occupancy[i] = v;
  }
}
uvec2 load_cube_mask(uint i) {
  if (ARRAYS_BY_ADDRESS) return unpack32(MeshPairs(pc.cube_masks_address).pairs[i]);
  return cube_masks[i];
}
void store_cube_mask(uint i, uvec2 v) {
  if (ARRAYS_BY_ADDRESS) {
    MeshPairs(pc.cube_masks_address).pairs[i] = pack64(v);
  } else {
    cube_masks[i] = v;
  }
}
uvec2 load_cube_config(uint i) {
  if (ARRAYS_BY_ADDRESS) return unpack32(MeshPairs(pc.cube_configs_address).pairs[i]);
  return cube_configs[i];
}
void store_cube_config(uint i, uvec2 v) {
  if (ARRAYS_BY_ADDRESS) {
    MeshPairs(pc.cube_configs_address).pairs[i] = pack64(v);
  } else {
    cube_configs[i] = v;
  }
}
uvec2 load_vertex_row(uint i) {
  if (ARRAYS_BY_ADDRESS) return unpack32(MeshPairs(pc.vertex_rows_address).pairs[i]);
  return vertex_rows[i];
}
void store_vertex_row(uint i, uvec2 v) {
  if (ARRAYS_BY_ADDRESS) {
    MeshPairs(pc.vertex_rows_address).pairs[i] = pack64(v);
  } else {
    vertex_rows[i] = v;
  }
}

// The sample of voxel i (local index) of list block `block`: UNOBSERVED for
// the empty stand-in and where the weight is 0, else the TSDF.
float sample_of(uint block, uint i) {
  if (!SAMPLES_IN_POOL) return samples[block * 128u + (i >> 2)][i & 3u];
  uint slot = mesh_blocks[block].w;
  uint word = load_voxel_word(slot, FIELD_SAMPLE, i);
  return block == pc.empty_block || !(sample_weight(word) > 0.0) ? UNOBSERVED : sample_tsdf(word);
}

uint neighbor_code(ivec3 d) { return uint((d.x + 1) + 3 * (d.y + 1) + 9 * (d.z + 1)); }
uint neighbor_of(uint b, ivec3 d) {
  uint i = b * 27u + neighbor_code(d);
  if (ARRAYS_BY_ADDRESS) return MeshWords(pc.neighbors_address).words[i];
  return neighbors[i];
}

int mc_entry(uint config, uint k) { return mc_table[config * 4u + (k >> 2)][k & 3u]; }

uint bits_below(uint mask, uint x) { return bitCount(mask & ((1u << x) - 1u)); }

#endif  // MESH_VOLUME_GLSL
