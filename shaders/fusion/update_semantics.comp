#version 460
#extension GL_GOOGLE_include_directive : require
#include "common/core.glsl"
// Semantic fusion of the quads the TSDF integration pass listed
// (common/semantic_work.glsl), one invocation per quad of 4 voxels, from
// the pixels that pass's projection found: the class update of
// common/semantic_update.glsl. The row's generation was settled by the
// listing pass; the item says whether the quad's state starts over.
#define SEMANTIC_PAGES_BINDING 0
#define PIXELS_BINDING 1
#define SEMANTIC_TEXELS_BINDING 2
#include "common/semantic_update.glsl"
#define SEMANTIC_WORK_BINDING 3
#include "common/semantic_work.glsl"

layout(local_size_x = 64) in;

void main() {
  uint i = flat_invocation_index();
  if (i >= semantic_work.item_count) return;
  uvec4 item = semantic_work.items[i];
  uint slot = item.x >> 8, quad = item.x & SEMANTIC_ITEM_QUAD_MASK;
  bool stale = (item.x & SEMANTIC_ITEM_STALE) != 0u;
  update_semantic_quad(slot, quad, semantic_item_pixels(item), stale);
}
