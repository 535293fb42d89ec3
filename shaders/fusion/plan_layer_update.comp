#version 460
#extension GL_GOOGLE_include_directive : require
#include "common/core.glsl"
// After the listing integration pass: sizes the dispatch of the layers'
// update passes, 64 listed quads a workgroup (common/layer_work.glsl).
#define LAYER_WORK_BINDING 0
#include "common/layer_work.glsl"

layout(local_size_x = 1) in;

void main() {
  uvec3 args = dispatch_args_for((layer_work.item_count + 63u) / 64u);
  layer_work.update_args[0] = args.x;
  layer_work.update_args[1] = args.y;
  layer_work.update_args[2] = args.z;
}
