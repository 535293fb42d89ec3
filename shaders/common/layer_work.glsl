// The per-frame work list of the voxel layers (engine/fusion/layer_work.h:
// LayerWorkHeader mirrors the header). The TSDF integration pass lists
// every quad of 4 voxels whose layer state this frame changes, one uvec4
// each: word 0 = slot << 8 | stale << 7 | quad (quad: 0 .. 127 in the
// block, 2 per x-row; stale: the row's state belongs to an earlier block in
// the slot and starts from zero), words 1-3 = the four voxels' pixels as
// 24-bit indices (0xFFFFFF: outside the band), as its projection found them.
// Each layer's update pass then updates just those quads, one invocation
// each. So a layer's update code runs for the listed quads only: lavapipe
// runs all of a shader's code for every SIMD group, whatever its lanes'
// masks, and more than half of the rows a frame integrates have no voxel
// within the band.
//
// fusion/plan_layers.comp decides, per frame, whether the list holds 128
// quads for every block the frame touches: if so the listing integration
// pass gets the frame's workgroups; if not the plain one does, and the
// host lists the frame in a second submission once the list has grown.
// Before including, define LAYER_WORK_BINDING.

#ifndef LAYER_WORK_GLSL
#define LAYER_WORK_GLSL

#include "common/no_pixel.glsl"

layout(std430, set = 0, binding = LAYER_WORK_BINDING) coherent buffer LayerWork {
  uint item_count;        // quads listed this frame
  uint lost_items;        // quads that found the list full (never: it is sized for the frame)
  uint deferred;          // 1: the frame touched more blocks than the list holds
  uint pad0;
  uint list_args[3];      // the integration pass that lists quads
  uint geometry_args[3];  // the one that does not (a deferred frame's)
  uint update_args[3];    // the layers' update passes, 64 items a workgroup (plan_layer_update.comp)
  uint pad1, pad2, pad3;
  uvec4 items[];          // from byte 64; its length is the list's capacity
} layer_work;

const uint LAYER_ITEM_QUAD_MASK = 127u;
const uint LAYER_ITEM_STALE = 128u;
// A voxel outside the band in an item (NO_PIXEL cut to 24 bits): frames of
// that many pixels or more cannot be listed (TsdfIntegrator refuses them).
const uint LAYER_ITEM_NO_PIXEL = 0xFFFFFFu;

uvec4 pack_layer_item(uint slot, uint quad, bool stale, uvec4 pixels) {
  uvec4 p = min(pixels, uvec4(LAYER_ITEM_NO_PIXEL));
  return uvec4((slot << 8) | (stale ? LAYER_ITEM_STALE : 0u) | quad, p.x | (p.y << 24), (p.y >> 8) | (p.z << 16),
               (p.z >> 16) | (p.w << 8));
}

uint layer_item_slot(uvec4 item) { return item.x >> 8; }
uint layer_item_quad(uvec4 item) { return item.x & LAYER_ITEM_QUAD_MASK; }
bool layer_item_stale(uvec4 item) { return (item.x & LAYER_ITEM_STALE) != 0u; }

// The four pixels of an item, NO_PIXEL outside the band.
uvec4 layer_item_pixels(uvec4 item) {
  uvec4 p = uvec4(item.y, (item.y >> 24) | (item.z << 8), (item.z >> 16) | (item.w << 16), item.w >> 8) &
            uvec4(LAYER_ITEM_NO_PIXEL);
  return mix(p, uvec4(NO_PIXEL), equal(p, uvec4(LAYER_ITEM_NO_PIXEL)));
}

#endif  // LAYER_WORK_GLSL
