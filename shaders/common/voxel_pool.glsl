// The block pool's voxels (engine/map/sparse_volume.h). A block is 8x8x8
// voxels stored field by field: 512 samples (TSDF and weight in one word),
// 512 RGBA8 colours, each in local order (x fastest), read and written as
// quads of 4 voxels along x, since lavapipe pays per memory access, not per
// byte: one word for TSDF and weight is one access fewer per quad than two.
// Blocks live in a block pool (common/block_pool.glsl).
//
// Before including, define VOXEL_POOL_BINDING (the page table),
// VOXEL_PAGE_BINDING (page 0 as a storage buffer) and VOXEL_TEXELS_BINDING
// (page 0 as uvec4 texels). Specialization constant 0 is the blocks per
// page, 2 the pool's access (common/block_pool.glsl).

#ifndef VOXEL_POOL_GLSL
#define VOXEL_POOL_GLSL

const uint BLOCK_SIDE = 8u;
const uint BLOCK_VOXELS = 512u;
const uint BLOCK_QUADS = 256u;      // 2 fields x 128 quads
const uint FIELD_SAMPLE = 0u;       // quad offset of each field in a block
const uint FIELD_COLOR = 128u;

// A voxel's sample word (engine/map/map_types.h mirrors it): the TSDF in
// [-1, 1] as 16-bit fixed point in the low half (two's complement, 32767 =
// 1), the weight, a whole number up to 65535, in the high half.
const float TSDF_STEPS = 32767.0;

float sample_tsdf(uint word) { return float(int(word << 16) >> 16) / TSDF_STEPS; }
vec4 sample_tsdf(uvec4 words) { return vec4(ivec4(words << 16) >> 16) / TSDF_STEPS; }
float sample_weight(uint word) { return float(word >> 16); }
vec4 sample_weight(uvec4 words) { return vec4(words >> 16); }
// The TSDF rounds to the nearest step (ties to even), as the CPU reference.
uvec4 pack_samples(vec4 tsdf, vec4 weight) {
  precise vec4 steps = clamp(tsdf, vec4(-1.0), vec4(1.0)) * TSDF_STEPS;
  return (uvec4(ivec4(roundEven(steps))) & 0xFFFFu) | (uvec4(weight) << 16);
}

#include "common/block_pool.glsl"

layout(constant_id = 0) const uint BLOCKS_PER_PAGE = 4096u;
// How the passes reach the pool now (SparseVolume::voxel_access; users
// rebuild their pipelines when it changes).
layout(constant_id = 2) const uint VOXEL_POOL_ACCESS = POOL_BOUND;
const bool VOXEL_READ_TEXELS = VOXEL_POOL_ACCESS != POOL_ADDRESSES;

DECLARE_BLOCK_POOL(VoxelPool, VOXEL_POOL_BINDING, voxel_pool_pages, voxel_page, BLOCKS_PER_PAGE,
                   VOXEL_POOL_ACCESS != POOL_ADDRESSES)
layout(std430, set = 0, binding = VOXEL_PAGE_BINDING) buffer VoxelPage { uvec4 voxel_quads[]; };
// Read a quad through the texel view only where no other invocation of the
// pass writes it (each pass gives a block to one workgroup).
layout(set = 0, binding = VOXEL_TEXELS_BINDING) uniform usamplerBuffer voxel_texels;

uint local_voxel_index(uvec3 v) { return v.x + BLOCK_SIDE * (v.y + BLOCK_SIDE * v.z); }

uint voxel_quad_index(uint slot, uint field, uint quad) {
  return (slot % BLOCKS_PER_PAGE) * BLOCK_QUADS + field + quad;
}

// `quad` is local_voxel_index / 4: voxels 4q .. 4q+3 of the block.
// (The access is a specialisation constant: the pipeline keeps one side of
// each test.)
uvec4 load_voxel_quad(uint slot, uint field, uint quad) {
  uint i = voxel_quad_index(slot, field, quad);
  if (VOXEL_READ_TEXELS) return texelFetch(voxel_texels, int(i));
  return load_pool_quad(voxel_page(slot), i);
}

uint load_voxel_word(uint slot, uint field, uint voxel) {
  uint i = voxel_quad_index(slot, field, voxel >> 2);
  if (VOXEL_READ_TEXELS) return texelFetch(voxel_texels, int(i))[voxel & 3u];
  return load_pool_word(voxel_page(slot), 4u * i + (voxel & 3u));
}

void store_voxel_quad(uint slot, uint field, uint quad, uvec4 value) {
  uint i = voxel_quad_index(slot, field, quad);
  if (VOXEL_POOL_ACCESS == POOL_BOUND) {
    voxel_quads[i] = value;
  } else {
    store_pool_quad(voxel_page(slot), i, value);
  }
}

#endif  // VOXEL_POOL_GLSL
