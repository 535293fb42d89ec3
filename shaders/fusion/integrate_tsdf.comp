#version 460
#extension GL_GOOGLE_include_directive : require
#include "common/core.glsl"
// Projective TSDF integration: one workgroup per touched block, one
// invocation per (x, y) column of 8 voxels. Each voxel projects into the
// depth image (nearest pixel); where the depth is valid and the voxel lies no
// deeper than the truncation band behind the surface, the truncated distance
// and the pixel colour join a running average, weight capped at max_weight.

#define BLOCK_HASH_BINDING 0
#define BLOCK_HASH_READONLY
#include "common/block_hash.glsl"
#define VOXEL_PAGE_TABLE_BINDING 1
#include "common/voxel_pool.glsl"
#define FRAME_BINDING 2
#define DEPTH_BINDING 3
#define COLOR_BINDING 4
#include "common/frame.glsl"

layout(local_size_x = 8, local_size_y = 8) in;
layout(std430, set = 0, binding = 5) readonly buffer Work { uint work_entries[]; };
layout(push_constant) uniform Push {
  uint first;  // offset into work_entries
  uint count;
} pc;

uint blend_color(uint old_rgba, uint new_rgba, float w, float nw) {
  vec3 old_c = vec3(old_rgba & 0xFFu, (old_rgba >> 8) & 0xFFu, (old_rgba >> 16) & 0xFFu);
  vec3 new_c = vec3(new_rgba & 0xFFu, (new_rgba >> 8) & 0xFFu, (new_rgba >> 16) & 0xFFu);
  precise vec3 c = (old_c * w + new_c) / nw;
  uvec3 q = uvec3(clamp(roundEven(c), 0.0, 255.0));
  return q.x | (q.y << 8) | (q.z << 16);
}

void main() {
  uint item = flat_workgroup_index();
  if (item >= pc.count) return;
  uint e = work_entries[pc.first + item];
  uint slot = hash_entries[e].slot;
  if (slot == SLOT_UNASSIGNED) return;
  ivec3 block = unpack_block_key(hash_entries[e].key);
  VoxelPage page = voxel_page(slot);

  for (uint z = 0u; z < BLOCK_SIDE; ++z) {
    uvec3 local = uvec3(gl_LocalInvocationID.xy, z);
    ivec3 g = block * int(BLOCK_SIDE) + ivec3(local);
    precise vec3 p = vec3(g) * frame.voxel_size;
    vec3 c = transform_point(frame.world_to_camera, p);
    if (c.z <= 0.0) continue;
    precise float u = frame.fx * (c.x / c.z) + frame.cx;
    precise float v = frame.fy * (c.y / c.z) + frame.cy;
    precise float ur = floor(u + 0.5);
    precise float vr = floor(v + 0.5);
    if (ur < 0.0 || vr < 0.0 || ur >= float(frame.width) || vr >= float(frame.height)) continue;
    uint ui = uint(ur);
    uint vi = uint(vr);
    float d = depth_at(ui, vi);
    if (d < frame.depth_min || d > frame.depth_max) continue;
    precise float sdf = d - c.z;
    if (sdf < -frame.truncation) continue;
    precise float tsdf = min(1.0, sdf / frame.truncation);

    uint idx = voxel_index_in_page(slot, local_voxel_index(local));
    Voxel vox = page.voxels[idx];
    precise float w = vox.weight;
    precise float nw = w + 1.0;
    precise float blended = (vox.tsdf * w + tsdf) / nw;
    vox.tsdf = blended;
    if (frame.has_color != 0u) vox.rgba = blend_color(vox.rgba, color_rgba[vi * frame.width + ui], w, nw);
    vox.weight = min(nw, frame.max_weight);
    page.voxels[idx] = vox;
  }
}
