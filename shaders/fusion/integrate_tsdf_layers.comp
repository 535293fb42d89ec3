#version 460
#extension GL_GOOGLE_include_directive : require
#include "common/core.glsl"
// Projective TSDF integration of one frame that also lists the quads whose
// voxel-layer state the frame changes, for the layers' own passes
// (shaders/common/tsdf_integration.glsl, common/layer_work.glsl).
#define LIST_LAYER_QUADS
#include "common/tsdf_integration.glsl"
