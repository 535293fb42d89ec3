// The voxel layers' row generations (engine/fusion/layer_work.h): a block
// pool of 64 words a block, word r the slot generation (SlotRecord::
// generation) the layers' state of x-row r (y = r % 8, z = r / 8) belongs
// to. A row whose word holds another generation is stale and reads as zero.
//
// Before including, define LAYER_ROWS_BINDING (the page table) and
// LAYER_ROWS_PAGE_BINDING (page 0 as a storage buffer). Specialisation
// constants 11 and 12: the pool's blocks per page and its access
// (common/block_pool.glsl; Bound up to 524,288 blocks on lavapipe; a word
// moves as one component, so the other accesses use addresses only).

#ifndef LAYER_ROWS_GLSL
#define LAYER_ROWS_GLSL

#include "common/block_pool.glsl"
#include "common/no_pixel.glsl"

layout(constant_id = 11) const uint LAYER_ROWS_BLOCKS_PER_PAGE = 65536u;
layout(constant_id = 12) const uint LAYER_ROWS_ACCESS = 0u;  // POOL_BOUND

const bool LAYER_ROWS_BOUND = LAYER_ROWS_ACCESS == POOL_BOUND;

DECLARE_BLOCK_POOL(LayerRows, LAYER_ROWS_BINDING, layer_rows_pages, layer_rows_page, LAYER_ROWS_BLOCKS_PER_PAGE,
                   LAYER_ROWS_ACCESS != POOL_ADDRESSES)
layout(std430, set = 0, binding = LAYER_ROWS_PAGE_BINDING) buffer LayerRowsPage { uint layer_row_words[]; };

uint layer_row_word(uint slot, uint row) { return (slot % LAYER_ROWS_BLOCKS_PER_PAGE) * 64u + row; }

// The generation x-row `row` of the block in `slot` belongs to.
uint load_row_generation(uint slot, uint row) {
  uint w = layer_row_word(slot, row);
  if (LAYER_ROWS_BOUND) return layer_row_words[w];
  return load_pool_word(layer_rows_page(slot), w);
}
void store_row_generation(uint slot, uint row, uint generation) {
  uint w = layer_row_word(slot, row);
  if (LAYER_ROWS_BOUND) {
    layer_row_words[w] = generation;
  } else {
    store_pool_word(layer_rows_page(slot), w, generation);
  }
}

// What a frame changes in x-row `row` of the block in `slot` (generation
// `generation`), whose voxels x = 0..3 see pixels pa and x = 4..7 pixels pb
// (NO_PIXEL: outside the band). A quad that sees a pixel changes. A stale
// row that sees something changes whole (its other quad starting from
// zero) and takes the slot's generation. A stale row that sees nothing is
// left alone: every reader of layer state (meshing, downloads) checks the
// row's generation and reads a stale row as zero, so new blocks' rows
// beyond the band cost no stores.
struct RowChange {
  bool stale;             // the quads' state starts from zero
  bool quad_a, quad_b;    // quads 2 row and 2 row + 1 change
  bool takes_generation;  // the row's word becomes `generation`
};
RowChange row_change(uint slot, uint generation, uint row, uvec4 pa, uvec4 pb) {
  RowChange c;
  c.stale = load_row_generation(slot, row) != generation;
  bool sees_a = any(notEqual(pa, uvec4(NO_PIXEL))), sees_b = any(notEqual(pb, uvec4(NO_PIXEL)));
  c.quad_a = sees_a || (c.stale && sees_b);
  c.quad_b = sees_b || (c.stale && sees_a);
  c.takes_generation = c.stale && (sees_a || sees_b);
  return c;
}

#endif  // LAYER_ROWS_GLSL
