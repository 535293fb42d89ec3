#version 460
#extension GL_GOOGLE_include_directive : require
#include "common/core.glsl"
// After the listing integration pass: sizes the dispatch of
// fusion/update_semantics.comp, 64 listed quads a workgroup
// (common/semantic_work.glsl).
#define SEMANTIC_WORK_BINDING 0
#include "common/semantic_work.glsl"

layout(local_size_x = 1) in;

void main() {
  uvec3 args = dispatch_args_for((semantic_work.item_count + 63u) / 64u);
  semantic_work.update_args[0] = args.x;
  semantic_work.update_args[1] = args.y;
  semantic_work.update_args[2] = args.z;
}
