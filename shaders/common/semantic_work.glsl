// The per-frame work list of semantic fusion (engine/fusion/semantic_fusion.h:
// SemanticWork mirrors the counters). The TSDF integration pass lists every
// quad of 4 voxels whose class state this frame changes, one word each:
//   slot << 8 | stale << 7 | quad
// (quad: 0 .. 127 in the block, 2 per x-row; stale: the row's state belongs
// to an earlier block in the slot and starts from zero), and
// fusion/update_semantics.comp updates just those, one invocation each. So
// the semantic update's code runs for the listed quads only: lavapipe runs
// all of a shader's code for every SIMD group, whatever its lanes' masks,
// and nearly half of the rows a frame integrates have no voxel within the
// semantic band.
//
// fusion/plan_semantics.comp picks, per frame, between that path and the
// update inside the integration pass (for a frame touching more blocks than
// the list holds), by giving one of the two integration dispatches no
// workgroups.
// Before including, define SEMANTIC_WORK_BINDING.

#ifndef SEMANTIC_WORK_GLSL
#define SEMANTIC_WORK_GLSL

layout(std430, set = 0, binding = SEMANTIC_WORK_BINDING) coherent buffer SemanticWork {
  uint item_count;        // quads listed this frame
  uint lost_items;        // quads that found the list full (never: it is sized for the frame)
  uint pad0, pad1;
  uint list_args[3];      // the integration pass that lists quads
  uint inplace_args[3];   // the integration pass that updates them itself
  uint update_args[3];    // fusion/update_semantics.comp, 64 items a workgroup
  uint pad2, pad3, pad4;
  uint items[];           // from byte 64; its length is the list's capacity
} semantic_work;

const uint SEMANTIC_ITEM_QUAD_MASK = 127u;
const uint SEMANTIC_ITEM_STALE = 128u;

uint pack_semantic_item(uint slot, uint quad, bool stale) {
  return (slot << 8) | (stale ? SEMANTIC_ITEM_STALE : 0u) | quad;
}

#endif  // SEMANTIC_WORK_GLSL
