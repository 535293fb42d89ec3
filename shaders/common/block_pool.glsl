// Block pools (engine/map/block_pool.h): per-block state in pages of whole
// blocks, a block a run of 16-byte quads at (slot % blocks per page) *
// quads per block in its page. A pool's include (voxel_pool.glsl,
// semantic_pool.glsl, layer_rows.glsl) reaches it as its access, a
// specialisation constant (PoolAccess), says:
//   - POOL_BOUND, one page within one storage binding: read through the
//     page's texel view, written through its storage binding (a fetch is
//     lavapipe's fastest read; a storage-buffer access runs one lane loop
//     however many components it has);
//   - POOL_TEXELS_AND_ADDRESSES, one larger page: read through its texel
//     view, written through its device address;
//   - POOL_ADDRESSES, several pages: read and written through each page's
//     device address, which the shader reads from the pool's page table, a
//     uniform buffer of 64-bit page addresses (two a uvec4, as std140 lays
//     them out).
// lavapipe runs a device-address access as one lane loop per component
// (docs/lavapipe.md), so a quad moves as two 64-bit components, not four
// 32-bit ones; the pages present cost nothing more per access, where a
// chain of bindings cost a masked access per page.

#ifndef BLOCK_POOL_GLSL
#define BLOCK_POOL_GLSL

const uint MAX_POOL_PAGES = 2048u;  // BlockPool::kMaxPages
// PoolAccess.
const uint POOL_BOUND = 0u;
const uint POOL_TEXELS_AND_ADDRESSES = 1u;
const uint POOL_ADDRESSES = 2u;

layout(buffer_reference, std430, buffer_reference_align = 16) buffer PoolQuads { u64vec2 quads[]; };
layout(buffer_reference, std430, buffer_reference_align = 4) buffer PoolWords { uint words[]; };

// Page `page`'s address from the uvec4 of the table that holds it.
uvec2 pool_page_address(uvec4 table_entry, uint page) { return (page & 1u) == 0u ? table_entry.xy : table_entry.zw; }

// Quad `quad` of the page at `page` (a quad index within the page).
uvec4 load_pool_quad(uvec2 page, uint quad) {
  u64vec2 q = PoolQuads(page).quads[quad];
  return uvec4(unpack32(q.x), unpack32(q.y));
}
void store_pool_quad(uvec2 page, uint quad, uvec4 value) {
  PoolQuads(page).quads[quad] = u64vec2(pack64(value.xy), pack64(value.zw));
}
// Word `word` of the page at `page` (4 words a quad).
uint load_pool_word(uvec2 page, uint word) { return PoolWords(page).words[word]; }
void store_pool_word(uvec2 page, uint word, uint value) { PoolWords(page).words[word] = value; }

// Declares a pool's page table at `binding` as the uniform block `Block`
// with its array `pages`, and `page_fn(slot)`, the address of the page that
// holds `slot`, given the pool's blocks per page and whether it has one
// page only (a constant index: one load for every lane).
#define DECLARE_BLOCK_POOL(Block, binding_, pages, page_fn, blocks_per_page, one_page) \
  layout(std140, set = 0, binding = binding_) uniform Block { uvec4 pages[MAX_POOL_PAGES / 2u]; }; \
  uvec2 page_fn(uint slot) {                                                         \
    uint page = (one_page) ? 0u : slot / (blocks_per_page);                          \
    return pool_page_address(pages[page >> 1], page);                                \
  }

#endif  // BLOCK_POOL_GLSL
