#version 460
#extension GL_GOOGLE_include_directive : require
#include "common/core.glsl"
// Semantic fusion of the quads the TSDF integration pass listed
// (common/semantic_work.glsl), one invocation per quad of 4 voxels: the
// voxels' projection again (common/voxel_sampling.glsl, the same answer as
// the integration pass's, bit for bit), then the class update of
// common/semantic_update.glsl. The row's generation was settled by the
// listing pass; the item says whether the quad's state starts over.
#define FRAME_BINDING 0
#define PIXEL_SAMPLES_BINDING 1
#include "common/frame.glsl"
#include "common/voxel_sampling.glsl"
#define SEMANTIC_WORK_BINDING 2
#include "common/semantic_work.glsl"
#define MAP_COUNTERS_BINDING 3
#include "common/map_state.glsl"
#define SEMANTIC_PAGES_BINDING 5
#define PIXELS_BINDING 6
#define SEMANTIC_TEXELS_BINDING 7
#include "common/semantic_update.glsl"

layout(local_size_x = 64) in;
layout(std430, set = 0, binding = 4) readonly buffer Slots { SlotRecord slots[]; };
layout(push_constant) uniform Push {
  float band;  // semantic band half-width, metres
} pc;

void main() {
  uint i = flat_invocation_index();
  if (i >= semantic_work.item_count) return;
  uint item = semantic_work.items[i];
  uint slot = item >> 8, quad = item & SEMANTIC_ITEM_QUAD_MASK;
  bool stale = (item & SEMANTIC_ITEM_STALE) != 0u;
  uint row = quad >> 1;  // y = row % 8, z = row / 8; quad & 1: x = 0..3 or 4..7
  ivec3 g = slots[slot].coord * 8 + ivec3(4 * int(quad & 1u), int(row & 7u), int(row >> 3));
  update_semantic_quad(slot, quad, sample_quad(g, pc.band).pixel, stale);
}
