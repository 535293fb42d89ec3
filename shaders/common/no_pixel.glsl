// The pixel index of a voxel that sees no pixel (outside the image or the
// semantic band), shared by the projection (common/tsdf_integration.glsl) and
// the semantic update (common/semantic_update.glsl).
#ifndef NO_PIXEL_GLSL
#define NO_PIXEL_GLSL
const uint NO_PIXEL = 0xFFFFFFFFu;
#endif  // NO_PIXEL_GLSL
