#version 460
#extension GL_GOOGLE_include_directive : require
#include "common/core.glsl"
// Projective TSDF integration of one frame that also lists the quads whose
// class state the frame changes, for fusion/update_semantics.comp
// (shaders/common/tsdf_integration.glsl, common/semantic_work.glsl).
#define LIST_SEMANTICS
#include "common/tsdf_integration.glsl"
