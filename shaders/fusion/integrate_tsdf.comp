#version 460
#extension GL_GOOGLE_include_directive : require
#include "common/core.glsl"
// Projective TSDF integration of one frame (shaders/common/tsdf_integration.glsl).
#include "common/tsdf_integration.glsl"
