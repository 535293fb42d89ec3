// Extensions and helpers every semfuse compute shader uses.
#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require
#extension GL_EXT_shader_atomic_int64 : require
#extension GL_KHR_memory_scope_semantics : require
// Block pools are reached through buffer device addresses (common/block_pool.glsl).
#extension GL_EXT_buffer_reference : require
#extension GL_EXT_buffer_reference_uvec2 : require

// Flat index of this workgroup in a 2-D grid (engine/vk/commands.h: grid_for),
// since one grid dimension holds at most 65,535 groups.
uint flat_workgroup_index() {
  return gl_WorkGroupID.y * gl_NumWorkGroups.x + gl_WorkGroupID.x;
}

// A macro, not a function: glslang fixes gl_WorkGroupSize where it is used,
// and in a function defined before the shader's local_size layout it would
// still be (1, 1, 1).
#define flat_invocation_index() (flat_workgroup_index() * gl_WorkGroupSize.x + gl_LocalInvocationID.x)

// Indirect-dispatch arguments for `groups` workgroups, split as grid_for does.
uvec3 dispatch_args_for(uint groups) {
  const uint max_x = 65535u;
  if (groups == 0u) return uvec3(0u, 1u, 1u);
  uint x = min(groups, max_x);
  return uvec3(x, (groups + x - 1u) / x, 1u);
}
