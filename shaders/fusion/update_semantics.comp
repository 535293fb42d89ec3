#version 460
#extension GL_GOOGLE_include_directive : require
#include "common/core.glsl"
// Semantic fusion of the quads the TSDF integration pass listed
// (common/layer_work.glsl), one invocation per quad of 4 voxels, from the
// pixels that pass's projection found: the class update of
// common/semantic_update.glsl. The item says whether the quad's state
// starts over (its row held an earlier block's state).
#define SEMANTIC_POOL_BINDING 0
#define PIXELS_BINDING 1
#define SEMANTIC_PAGE_BINDING 3
#define SEMANTIC_TEXELS_BINDING 4
#include "common/semantic_update.glsl"
#define LAYER_WORK_BINDING 2
#include "common/layer_work.glsl"

layout(local_size_x = 64) in;

void main() {
  uint i = flat_invocation_index();
  if (i >= layer_work.item_count) return;
  uvec4 item = layer_work.items[i];
  update_semantic_quad(layer_item_slot(item), layer_item_quad(item), layer_item_pixels(item), layer_item_stale(item));
}
