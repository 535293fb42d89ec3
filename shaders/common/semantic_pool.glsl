// Per-voxel semantic state (engine/fusion/semantic_fusion.h), in pages of
// blocks indexed by the block's pool slot, like the voxel pool. A block:
//   quads 0 .. 15          header: word r = the slot generation the state of
//                          x-row r (y = r % 8, z = r / 8) belongs to
//   then, for each quad q = 0 .. 127 of 4 voxels along x (local voxel
//   order, x fastest), its fields side by side (SEM_FIELDS quads):
//     SEM_W_OTHER          summed reliability weight of the other classes (float)
//     SEM_W_LAYOUT         the same for the layout classes, wall and floor (float)
//     SEM_COUNT            observations (float)
//     SEM_CLASSES + j      classes 2j (low half) and 2j+1 (high half) as 16-bit
//                          fixed point confidences, j = 0 .. ceil(C / 2) - 1
// A quad's fields together, not each field in its own 2 KiB run: an update
// touches all of a quad's fields, and so touches 3-4 cache lines of one
// memory page instead of one line in each of 13 pages (20 classes).
// Only two weights are needed: the reliability W_F = W^D * W^B differs from
// W^D only for the layout classes (seed 002, eq. 2-4).
//
// Before including, define SEMANTIC_PAGES_BINDING. Specialisation constants:
// 3 = class count, 4 = blocks per page, 5 = page count.

#ifndef SEMANTIC_POOL_GLSL
#define SEMANTIC_POOL_GLSL

#include "common/no_pixel.glsl"

const uint MAX_SEMANTIC_PAGES = 8u;
layout(constant_id = 3) const uint CLASS_COUNT = 20u;
layout(constant_id = 4) const uint SEMANTIC_BLOCKS_PER_PAGE = 1024u;
layout(constant_id = 5) const uint SEMANTIC_PAGE_COUNT = 1u;
const uint CLASS_PAIRS = (CLASS_COUNT + 1u) / 2u;
const uint SEM_HEADER_QUADS = 16u;
// Fields of a quad, in order.
const uint SEM_W_OTHER = 0u;
const uint SEM_W_LAYOUT = 1u;
const uint SEM_COUNT = 2u;
const uint SEM_CLASSES = 3u;
const uint SEM_FIELDS = SEM_CLASSES + CLASS_PAIRS;
const uint SEMANTIC_BLOCK_QUADS = SEM_HEADER_QUADS + 128u * SEM_FIELDS;

// The block's quad holding `field` of quad `quad` (voxels 4 quad .. 4 quad + 3).
uint semantic_field_quad(uint field, uint quad) { return SEM_HEADER_QUADS + quad * SEM_FIELDS + field; }

#ifdef SEMANTIC_POOL_READONLY
#define SEMANTIC_POOL_ACCESS readonly
#else
#define SEMANTIC_POOL_ACCESS
#endif

layout(std430, set = 0, binding = SEMANTIC_PAGES_BINDING) SEMANTIC_POOL_ACCESS buffer SemanticPages {
  uvec4 quads[];
} semantic_pages[MAX_SEMANTIC_PAGES];

#ifdef SEMANTIC_TEXELS_BINDING
// The pages again as uvec4 texels: a pass that reads a quad before it
// writes it (and no other invocation touches the quad) fetches the old
// value, faster on lavapipe than a storage-buffer gather.
layout(set = 0, binding = SEMANTIC_TEXELS_BINDING) uniform usamplerBuffer semantic_texels[MAX_SEMANTIC_PAGES];
#endif

uint semantic_quad_index(uint slot, uint quad) {
  return (slot % SEMANTIC_BLOCKS_PER_PAGE) * SEMANTIC_BLOCK_QUADS + quad;
}

// The page by a chain of constant indices cut at the page count (see
// voxel_pool.glsl for why).
#define SEMANTIC_PAGE_CHAIN(statement_for_page)                             \
  uint page = slot / SEMANTIC_BLOCKS_PER_PAGE;                              \
  if (SEMANTIC_PAGE_COUNT == 1u || page == 0u) { statement_for_page(0) }    \
  else if (SEMANTIC_PAGE_COUNT > 1u && page == 1u) { statement_for_page(1) } \
  else if (SEMANTIC_PAGE_COUNT > 2u && page == 2u) { statement_for_page(2) } \
  else if (SEMANTIC_PAGE_COUNT > 3u && page == 3u) { statement_for_page(3) } \
  else if (SEMANTIC_PAGE_COUNT > 4u && page == 4u) { statement_for_page(4) } \
  else if (SEMANTIC_PAGE_COUNT > 5u && page == 5u) { statement_for_page(5) } \
  else if (SEMANTIC_PAGE_COUNT > 6u && page == 6u) { statement_for_page(6) } \
  else if (SEMANTIC_PAGE_COUNT > 7u) { statement_for_page(7) }

uvec4 load_semantic_quad(uint slot, uint quad) {
  uint i = semantic_quad_index(slot, quad);
  uvec4 value = uvec4(0u);
#ifdef SEMANTIC_TEXELS_BINDING
#define LOAD_SEM(k) value = texelFetch(semantic_texels[k], int(i));
#else
#define LOAD_SEM(k) value = semantic_pages[k].quads[i];
#endif
  SEMANTIC_PAGE_CHAIN(LOAD_SEM)
#undef LOAD_SEM
  return value;
}

// One word of the block: component `component` of quad `quad`.
uint load_semantic_word(uint slot, uint quad, uint component) {
  uint i = semantic_quad_index(slot, quad);
  uint value = 0u;
#define LOAD_SEM_WORD(k) value = semantic_pages[k].quads[i][component];
  SEMANTIC_PAGE_CHAIN(LOAD_SEM_WORD)
#undef LOAD_SEM_WORD
  return value;
}

// The generation of x-row `row`'s state.
uint load_semantic_generation(uint slot, uint row) { return load_semantic_word(slot, row >> 2, row & 3u); }
// Field `field` of voxel `voxel` (local index) of the block.
uint load_semantic_field_word(uint slot, uint field, uint voxel) {
  return load_semantic_word(slot, semantic_field_quad(field, voxel >> 2), voxel & 3u);
}

// What a frame changes in x-row `row` of the block in `slot` (generation
// `generation`), whose voxels x = 0..3 see pixels pa and x = 4..7 pixels pb
// (NO_PIXEL: outside the band). A quad that sees a pixel is updated. A
// stale row that sees something is updated whole (its other quad starting
// from zero) and takes the slot's generation. A stale row that sees
// nothing is left alone: every reader of the state (meshing, download)
// checks the row's generation and reads a stale row as zero, so new
// blocks' rows beyond the band cost no stores. The in-place update
// (common/semantic_update.glsl) and the listing pass
// (common/tsdf_integration.glsl) both follow it.
struct SemanticRowChange {
  bool stale;             // the quads' state starts from zero
  bool quad_a, quad_b;    // quads 2 row and 2 row + 1 change
  bool takes_generation;  // the row's header word becomes `generation`
};
SemanticRowChange semantic_row_change(uint slot, uint generation, uint row, uvec4 pa, uvec4 pb) {
  SemanticRowChange c;
  c.stale = load_semantic_generation(slot, row) != generation;
  bool sees_a = any(notEqual(pa, uvec4(NO_PIXEL))), sees_b = any(notEqual(pb, uvec4(NO_PIXEL)));
  c.quad_a = sees_a || (c.stale && sees_b);
  c.quad_b = sees_b || (c.stale && sees_a);
  c.takes_generation = c.stale && (sees_a || sees_b);
  return c;
}

#ifndef SEMANTIC_POOL_READONLY
void store_semantic_generation(uint slot, uint row, uint generation) {
  uint i = semantic_quad_index(slot, row >> 2);
  uint c = row & 3u;
#define STORE_SEM_WORD(k) semantic_pages[k].quads[i][c] = generation;
  SEMANTIC_PAGE_CHAIN(STORE_SEM_WORD)
#undef STORE_SEM_WORD
}

void store_semantic_quad(uint slot, uint quad, uvec4 value) {
  uint i = semantic_quad_index(slot, quad);
#define STORE_SEM(k) semantic_pages[k].quads[i] = value;
  SEMANTIC_PAGE_CHAIN(STORE_SEM)
#undef STORE_SEM
}
#endif

#endif  // SEMANTIC_POOL_GLSL
