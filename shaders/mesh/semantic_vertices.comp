#version 460
#extension GL_GOOGLE_include_directive : require
#include "common/core.glsl"
// Marching cubes for semantic meshes: each vertex's class confidences and
// mean reliability, interpolated along its edge like its position,
//   C(v) = (1 - t) C(a) + t C(b),   W(v) = (1 - t) W(a) / n(a) + t W(b) / n(b)
// (W: the reliability summed over the other-class observations, n: their
// count, so W / n is the mean reliability the CRF's unary uses). Voxels
// whose state is stale (common/layer_rows.glsl) or never observed count as
// zero.
#define SEMANTIC_POOL_BINDING 0
#define SEMANTIC_PAGE_BINDING 6
#define SEMANTIC_TEXELS_BINDING 7
#include "common/semantic_pool.glsl"
#define LAYER_ROWS_BINDING 1
#define LAYER_ROWS_PAGE_BINDING 8
#include "common/layer_rows.glsl"
#include "common/map_state.glsl"

layout(local_size_x = 64) in;
layout(std430, set = 0, binding = 2) readonly buffer Slots { SlotRecord slots[]; };
layout(std430, set = 0, binding = 3) readonly buffer VertexEdges { uvec4 vertex_edges[]; };
layout(std430, set = 0, binding = 4) writeonly buffer Confidences { float confidences[]; };
layout(std430, set = 0, binding = 5) writeonly buffer Reliability { float reliability[]; };
layout(push_constant) uniform Push { uint vertex_count; } pc;

const float INV_65535 = 1.0 / 65535.0;

// Whether the layer state of `voxel`'s row belongs to the block now in `slot`.
bool is_current(uint slot, uint voxel) { return load_row_generation(slot, voxel >> 3) == slots[slot].generation; }

float mean_reliability(uint slot, uint voxel, bool current) {
  if (!current) return 0.0;
  float w = uintBitsToFloat(load_semantic_field_word(slot, SEM_W_OTHER, voxel));
  float n = uintBitsToFloat(load_semantic_field_word(slot, SEM_COUNT, voxel));
  return n > 0.0 ? w / n : 0.0;
}

void main() {
  uint v = flat_invocation_index();
  if (v >= pc.vertex_count) return;
  uvec4 e = vertex_edges[v];
  uint slot_a = e.x, slot_b = e.y;
  uint ia = e.z & 0xFFFFu, ib = e.z >> 16;
  float t = uintBitsToFloat(e.w);
  bool current_a = is_current(slot_a, ia), current_b = is_current(slot_b, ib);
  precise float r = (1.0 - t) * mean_reliability(slot_a, ia, current_a) + t * mean_reliability(slot_b, ib, current_b);
  reliability[v] = r;
  for (uint pair = 0u; pair < CLASS_PAIRS; ++pair) {
    uint wa = current_a ? load_semantic_field_word(slot_a, SEM_CLASSES + pair, ia) : 0u;
    uint wb = current_b ? load_semantic_field_word(slot_b, SEM_CLASSES + pair, ib) : 0u;
    for (uint h = 0u; h < 2u; ++h) {
      uint c = 2u * pair + h;
      if (c >= CLASS_COUNT) break;
      float ca = float((wa >> (16u * h)) & 0xFFFFu) * INV_65535;
      float cb = float((wb >> (16u * h)) & 0xFFFFu) * INV_65535;
      precise float value = (1.0 - t) * ca + t * cb;
      confidences[v * CLASS_COUNT + c] = value;
    }
  }
}
