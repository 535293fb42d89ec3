// Per-voxel semantic state (engine/fusion/semantic_fusion.h), a block pool
// (common/block_pool.glsl) indexed by the block's slot. A block holds, for
// each quad q = 0 .. 127 of 4 voxels along x (local voxel order, x
// fastest), its fields side by side (SEM_FIELDS quads):
//   SEM_W_OTHER          summed reliability weight of the other classes (float)
//   SEM_W_LAYOUT         the same for the layout classes, wall and floor (float)
//   SEM_COUNT            observations (float)
//   SEM_CLASSES + j      classes 2j (low half) and 2j+1 (high half) as 16-bit
//                        fixed point confidences, j = 0 .. ceil(C / 2) - 1
// A quad's fields together, not each field in its own 2 KiB run: an update
// touches all of a quad's fields, and so touches 3-4 cache lines of one
// memory page instead of one line in each of 13 pages (20 classes).
// Only two weights are needed: the reliability W_F = W^D * W^B differs from
// W^D only for the layout classes (seed 002, eq. 2-4). Which rows' state is
// current is the voxel layers' row generations' business
// (common/layer_rows.glsl).
//
// Before including, define SEMANTIC_POOL_BINDING (the page table),
// SEMANTIC_PAGE_BINDING (page 0 as a storage buffer) and
// SEMANTIC_TEXELS_BINDING (page 0 as uvec4 texels). Specialisation
// constants: 3 = class count, 4 = blocks per page, 5 = the pool's access
// (common/block_pool.glsl).

#ifndef SEMANTIC_POOL_GLSL
#define SEMANTIC_POOL_GLSL

#include "common/block_pool.glsl"

layout(constant_id = 3) const uint CLASS_COUNT = 20u;
layout(constant_id = 4) const uint SEMANTIC_BLOCKS_PER_PAGE = 1024u;
layout(constant_id = 5) const uint SEMANTIC_POOL_ACCESS = 0u;  // POOL_BOUND
const uint CLASS_PAIRS = (CLASS_COUNT + 1u) / 2u;
// Fields of a quad, in order.
const uint SEM_W_OTHER = 0u;
const uint SEM_W_LAYOUT = 1u;
const uint SEM_COUNT = 2u;
const uint SEM_CLASSES = 3u;
const uint SEM_FIELDS = SEM_CLASSES + CLASS_PAIRS;
const uint SEMANTIC_BLOCK_QUADS = 128u * SEM_FIELDS;

const bool SEMANTIC_READ_TEXELS = SEMANTIC_POOL_ACCESS != POOL_ADDRESSES;

DECLARE_BLOCK_POOL(SemanticPool, SEMANTIC_POOL_BINDING, semantic_pool_pages, semantic_page, SEMANTIC_BLOCKS_PER_PAGE,
                   SEMANTIC_POOL_ACCESS != POOL_ADDRESSES)
layout(std430, set = 0, binding = SEMANTIC_PAGE_BINDING) buffer SemanticPage { uvec4 semantic_quads[]; };
// Read a quad through the texel view only where no other invocation of the
// pass writes it (the update passes give a quad to one invocation).
layout(set = 0, binding = SEMANTIC_TEXELS_BINDING) uniform usamplerBuffer semantic_texels;

// The block's quad holding `field` of quad `quad` (voxels 4 quad .. 4 quad + 3).
uint semantic_field_quad(uint field, uint quad) { return quad * SEM_FIELDS + field; }

uint semantic_quad_index(uint slot, uint quad) {
  return (slot % SEMANTIC_BLOCKS_PER_PAGE) * SEMANTIC_BLOCK_QUADS + quad;
}

// (The access is a specialisation constant: the pipeline keeps one side of
// each test.)
uvec4 load_semantic_quad(uint slot, uint quad) {
  uint i = semantic_quad_index(slot, quad);
  if (SEMANTIC_READ_TEXELS) return texelFetch(semantic_texels, int(i));
  return load_pool_quad(semantic_page(slot), i);
}

void store_semantic_quad(uint slot, uint quad, uvec4 value) {
  uint i = semantic_quad_index(slot, quad);
  if (SEMANTIC_POOL_ACCESS == POOL_BOUND) {
    semantic_quads[i] = value;
  } else {
    store_pool_quad(semantic_page(slot), i, value);
  }
}

// Field `field` of voxel `voxel` (local index) of the block.
uint load_semantic_field_word(uint slot, uint field, uint voxel) {
  uint i = semantic_quad_index(slot, semantic_field_quad(field, voxel >> 2));
  if (SEMANTIC_POOL_ACCESS == POOL_BOUND) return semantic_quads[i][voxel & 3u];
  if (SEMANTIC_READ_TEXELS) return texelFetch(semantic_texels, int(i))[voxel & 3u];
  return load_pool_word(semantic_page(slot), 4u * i + (voxel & 3u));
}

#endif  // SEMANTIC_POOL_GLSL
