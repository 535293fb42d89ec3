#version 460
#extension GL_GOOGLE_include_directive : require
#include "common/core.glsl"
// Projective TSDF integration: one workgroup per block of the work list, one
// invocation per (x, y) column of 8 voxels. Each voxel projects into the
// depth image (nearest pixel); where the depth is valid and the voxel lies no
// deeper than the truncation band behind the surface, the truncated distance
// and the pixel colour join a running average, weight capped at max_weight.
// Each block is also listed, once per collection epoch, as a candidate for
// the garbage collector: only blocks that changed can have lost their surface.

#define BLOCK_HASH_BINDING 0
#define BLOCK_HASH_READONLY
#include "common/block_hash.glsl"
#define VOXEL_PAGE_TABLE_BINDING 1
#include "common/voxel_pool.glsl"
#define FRAME_BINDING 2
#define DEPTH_BINDING 3
#define COLOR_BINDING 4
#include "common/frame.glsl"
#define MAP_COUNTERS_BINDING 6
#include "common/map_state.glsl"

layout(local_size_x = 8, local_size_y = 8) in;
layout(std430, set = 0, binding = 5) readonly buffer Work { uint work_entries[]; };
layout(std430, set = 0, binding = 7) buffer Slots { SlotRecord slots[]; };
layout(std430, set = 0, binding = 8) writeonly buffer Candidates { uint gc_candidates[]; };
layout(push_constant) uniform Push {
  uint first;          // offset into work_entries
  uint count;
  uint from_counters;  // 1: count is counters.touched_count
} pc;

uint blend_color(uint old_rgba, uint new_rgba, float w, float inv_nw) {
  vec3 old_c = vec3(old_rgba & 0xFFu, (old_rgba >> 8) & 0xFFu, (old_rgba >> 16) & 0xFFu);
  vec3 new_c = vec3(new_rgba & 0xFFu, (new_rgba >> 8) & 0xFFu, (new_rgba >> 16) & 0xFFu);
  precise vec3 c = (old_c * w + new_c) * inv_nw;
  uvec3 q = uvec3(clamp(roundEven(c), 0.0, 255.0));
  return q.x | (q.y << 8) | (q.z << 16);
}

void main() {
  uint item = flat_workgroup_index();
  uint count = pc.from_counters != 0u ? counters.touched_count : pc.count;
  if (item >= count) return;
  uint e = work_entries[pc.first + item];
  uint slot = hash_entries[e].slot;
  if (slot == SLOT_UNASSIGNED) return;  // no room this submission: repaired later
  ivec3 block = unpack_block_key(hash_entries[e].key);
  VoxelPage page = voxel_page(slot);

  if (gl_LocalInvocationIndex == 0u && slots[slot].candidate_epoch != frame.gc_epoch) {
    // One workgroup per block in a dispatch: no other invocation writes here.
    slots[slot].candidate_epoch = frame.gc_epoch;
    gc_candidates[atomicAdd(counters.gc_candidates, 1u)] = slot;
  }

  // The frame constants in registers: read from the buffer inside the loop,
  // lavapipe would load them again for every voxel.
  vec4 w2c[3] = frame.world_to_camera;
  float voxel_size = frame.voxel_size;
  float fx = frame.fx, fy = frame.fy, cx = frame.cx, cy = frame.cy;
  uint width = frame.width, height = frame.height;
  float depth_unit = frame.depth_unit, depth_min = frame.depth_min, depth_max = frame.depth_max;
  float truncation = frame.truncation, inv_truncation = frame.inv_truncation;
  float max_weight = frame.max_weight;
  bool has_color = frame.has_color != 0u;

  for (uint z = 0u; z < BLOCK_SIDE; ++z) {
    uvec3 local = uvec3(gl_LocalInvocationID.xy, z);
    ivec3 g = block * int(BLOCK_SIDE) + ivec3(local);
    precise vec3 p = vec3(g) * voxel_size;
    vec3 c = transform_point(w2c, p);
    if (c.z <= 0.0) continue;
    precise float inv_z = 1.0 / c.z;
    precise float u = fx * (c.x * inv_z) + cx;
    precise float v = fy * (c.y * inv_z) + cy;
    precise float ur = floor(u + 0.5);
    precise float vr = floor(v + 0.5);
    if (ur < 0.0 || vr < 0.0 || ur >= float(width) || vr >= float(height)) continue;
    uint ui = uint(ur);
    uint vi = uint(vr);
    uint pixel = vi * width + ui;
    uint word = depth_words[pixel >> 1];
    precise float d = float((pixel & 1u) == 0u ? (word & 0xFFFFu) : (word >> 16)) * depth_unit;
    if (d < depth_min || d > depth_max) continue;
    precise float sdf = d - c.z;
    if (sdf < -truncation) continue;
    precise float tsdf = min(1.0, sdf * inv_truncation);

    uint idx = voxel_index_in_page(slot, local_voxel_index(local));
    Voxel vox = page.voxels[idx];
    precise float w = vox.weight;
    precise float inv_nw = 1.0 / (w + 1.0);
    precise float blended = (vox.tsdf * w + tsdf) * inv_nw;
    vox.tsdf = blended;
    if (has_color) vox.rgba = blend_color(vox.rgba, color_rgba[pixel], w, inv_nw);
    vox.weight = min(w + 1.0, max_weight);
    page.voxels[idx] = vox;
  }
}
