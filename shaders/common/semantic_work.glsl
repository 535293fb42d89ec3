// The per-frame work list of semantic fusion (engine/fusion/semantic_fusion.h:
// SemanticWorkHeader mirrors the counters). The TSDF integration pass lists
// every quad of 4 voxels whose class state this frame changes, one uvec4
// each: word 0 = slot << 8 | stale << 7 | quad (quad: 0 .. 127 in the
// block, 2 per x-row; stale: the row's state belongs to an earlier block in
// the slot and starts from zero), words 1-3 = the four voxels' pixels as
// 24-bit indices (0xFFFFFF: outside the band), as its projection found them.
// fusion/update_semantics.comp then updates just those quads, one
// invocation each. So the semantic update's code runs for the listed quads
// only: lavapipe runs all of a shader's code for every SIMD group, whatever
// its lanes' masks, and more than half of the rows a frame integrates have no
// voxel within the semantic band.
//
// fusion/plan_semantics.comp picks, per frame, between that path and the
// update inside the integration pass (for a frame touching more blocks than
// the list holds), by giving one of the two integration dispatches no
// workgroups.
// Before including, define SEMANTIC_WORK_BINDING.

#ifndef SEMANTIC_WORK_GLSL
#define SEMANTIC_WORK_GLSL

#include "common/no_pixel.glsl"

layout(std430, set = 0, binding = SEMANTIC_WORK_BINDING) coherent buffer SemanticWork {
  uint item_count;        // quads listed this frame
  uint lost_items;        // quads that found the list full (never: it is sized for the frame)
  uint pad0, pad1;
  uint list_args[3];      // the integration pass that lists quads
  uint inplace_args[3];   // the integration pass that updates them itself
  uint update_args[3];    // fusion/update_semantics.comp, 64 items a workgroup (plan_semantic_update.comp)
  uint pad2, pad3, pad4;
  uvec4 items[];          // from byte 64; its length is the list's capacity
} semantic_work;

const uint SEMANTIC_ITEM_QUAD_MASK = 127u;
const uint SEMANTIC_ITEM_STALE = 128u;
// A voxel outside the band in an item (NO_PIXEL cut to 24 bits); frames of
// that many pixels or more fuse in place (TsdfIntegrator).
const uint SEMANTIC_ITEM_NO_PIXEL = 0xFFFFFFu;

uvec4 pack_semantic_item(uint slot, uint quad, bool stale, uvec4 pixels) {
  uvec4 p = min(pixels, uvec4(SEMANTIC_ITEM_NO_PIXEL));
  return uvec4((slot << 8) | (stale ? SEMANTIC_ITEM_STALE : 0u) | quad, p.x | (p.y << 24), (p.y >> 8) | (p.z << 16),
               (p.z >> 16) | (p.w << 8));
}

// The four pixels of an item, NO_PIXEL outside the band.
uvec4 semantic_item_pixels(uvec4 item) {
  uvec4 p = uvec4(item.y, (item.y >> 24) | (item.z << 8), (item.z >> 16) | (item.w << 16), item.w >> 8) &
            uvec4(SEMANTIC_ITEM_NO_PIXEL);
  return mix(p, uvec4(NO_PIXEL), equal(p, uvec4(SEMANTIC_ITEM_NO_PIXEL)));
}

#endif  // SEMANTIC_WORK_GLSL
