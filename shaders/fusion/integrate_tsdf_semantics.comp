#version 460
#extension GL_GOOGLE_include_directive : require
#include "common/core.glsl"
// Projective TSDF integration of one frame with semantic fusion in the same
// pass (shaders/common/tsdf_integration.glsl, common/semantic_update.glsl).
#define FUSE_SEMANTICS
#include "common/tsdf_integration.glsl"
