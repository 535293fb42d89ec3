#version 460
#extension GL_GOOGLE_include_directive : require
#extension GL_KHR_shader_subgroup_basic : require
#extension GL_KHR_shader_subgroup_arithmetic : require
#extension GL_KHR_shader_subgroup_ballot : require
#include "common/core.glsl"
// Projective TSDF integration of one frame that also lists the quads whose
// class state the frame changes, for fusion/update_semantics.comp
// (shaders/common/tsdf_integration.glsl, common/semantic_work.glsl).
#define LIST_SEMANTICS
#include "common/tsdf_integration.glsl"
