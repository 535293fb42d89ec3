// The block pool's voxels (engine/map/sparse_volume.h). A block is 8x8x8
// voxels stored field by field: 512 samples (TSDF and weight in one word),
// 512 RGBA8 colours, each in local order (x fastest), read and written as
// quads of 4 voxels along x, since lavapipe pays per memory access, not per
// byte: one word for TSDF and weight is one access fewer per quad than two.
// Blocks live in up to MAX_VOXEL_PAGES pages, each its own buffer within
// the binding limit (128 MiB on lavapipe), bound as an array and indexed with
// constants only (lavapipe has no non-uniform descriptor indexing).
//
// Before including, define VOXEL_PAGES_BINDING, VOXEL_POOL_READONLY for
// passes that only read, and VOXEL_TEXELS_BINDING for passes that fetch
// quads through the pages' texel views. Specialization constant 0 is the
// blocks per page.

#ifndef VOXEL_POOL_GLSL
#define VOXEL_POOL_GLSL

const uint BLOCK_SIDE = 8u;
const uint BLOCK_VOXELS = 512u;
const uint MAX_VOXEL_PAGES = 8u;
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

layout(constant_id = 0) const uint BLOCKS_PER_PAGE = 4096u;
// Pages the pool has now (1 .. MAX_VOXEL_PAGES): users rebuild their
// pipelines when it grows (SparseVolume::page_count).
layout(constant_id = 2) const uint VOXEL_PAGE_COUNT = 1u;

#ifdef VOXEL_POOL_READONLY
#define VOXEL_POOL_ACCESS readonly
#else
#define VOXEL_POOL_ACCESS
#endif

layout(std430, set = 0, binding = VOXEL_PAGES_BINDING) VOXEL_POOL_ACCESS buffer VoxelPages {
  uvec4 quads[];
} voxel_pages[MAX_VOXEL_PAGES];

#ifdef VOXEL_TEXELS_BINDING
// The pages again as uvec4 texels, for a pass that only reads the pool or
// reads a quad before it writes it (no other invocation touching that
// quad): a fetch is faster on lavapipe than a storage-buffer gather.
layout(set = 0, binding = VOXEL_TEXELS_BINDING) uniform usamplerBuffer voxel_texels[MAX_VOXEL_PAGES];
#endif

uint local_voxel_index(uvec3 v) { return v.x + BLOCK_SIDE * (v.y + BLOCK_SIDE * v.z); }

uint voxel_quad_index(uint slot, uint field, uint quad) {
  return (slot % BLOCKS_PER_PAGE) * BLOCK_QUADS + field + quad;
}

// The page of a slot is chosen by a chain of tests against constant page
// indices, cut at VOXEL_PAGE_COUNT when the pipeline is built: lavapipe runs
// every branch of an if or switch (masked), so each page present costs one
// masked access, and a one-page pool costs none.
#define VOXEL_PAGE_CHAIN(statement_for_page)                         \
  uint page = slot / BLOCKS_PER_PAGE;                                \
  if (VOXEL_PAGE_COUNT == 1u || page == 0u) { statement_for_page(0) } \
  else if (VOXEL_PAGE_COUNT > 1u && page == 1u) { statement_for_page(1) } \
  else if (VOXEL_PAGE_COUNT > 2u && page == 2u) { statement_for_page(2) } \
  else if (VOXEL_PAGE_COUNT > 3u && page == 3u) { statement_for_page(3) } \
  else if (VOXEL_PAGE_COUNT > 4u && page == 4u) { statement_for_page(4) } \
  else if (VOXEL_PAGE_COUNT > 5u && page == 5u) { statement_for_page(5) } \
  else if (VOXEL_PAGE_COUNT > 6u && page == 6u) { statement_for_page(6) } \
  else if (VOXEL_PAGE_COUNT > 7u) { statement_for_page(7) }

// `quad` is local_voxel_index / 4: voxels 4q .. 4q+3 of the block.
uvec4 load_voxel_quad(uint slot, uint field, uint quad) {
  uint i = voxel_quad_index(slot, field, quad);
  uvec4 value = uvec4(0u);
#ifdef VOXEL_TEXELS_BINDING
#define LOAD_QUAD(k) value = texelFetch(voxel_texels[k], int(i));
#else
#define LOAD_QUAD(k) value = voxel_pages[k].quads[i];
#endif
  VOXEL_PAGE_CHAIN(LOAD_QUAD)
#undef LOAD_QUAD
  return value;
}

uint load_voxel_word(uint slot, uint field, uint voxel) {
  uint i = voxel_quad_index(slot, field, voxel >> 2);
  uint c = voxel & 3u;
  uint value = 0u;
#ifdef VOXEL_TEXELS_BINDING
#define LOAD_WORD(k) value = texelFetch(voxel_texels[k], int(i))[c];
#else
#define LOAD_WORD(k) value = voxel_pages[k].quads[i][c];
#endif
  VOXEL_PAGE_CHAIN(LOAD_WORD)
#undef LOAD_WORD
  return value;
}

#ifndef VOXEL_POOL_READONLY
void store_voxel_quad(uint slot, uint field, uint quad, uvec4 value) {
  uint i = voxel_quad_index(slot, field, quad);
#define STORE_QUAD(k) voxel_pages[k].quads[i] = value;
  VOXEL_PAGE_CHAIN(STORE_QUAD)
#undef STORE_QUAD
}
#endif

#endif  // VOXEL_POOL_GLSL
