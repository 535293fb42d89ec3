// What one depth frame says about voxels, for the TSDF integration pass
// (shaders/common/tsdf_integration.glsl): each voxel projects into the depth
// image (nearest pixel); where the depth is valid and the voxel lies no
// deeper than the truncation band behind the surface, the voxel gets a TSDF
// sample, and where it lies within the semantic band of the surface, the
// pixel whose class confidences it takes (the semantic forms fuse them in
// the same pass or list them with the quad: common/semantic_work.glsl).
//
// Before including, include common/frame.glsl with PIXEL_SAMPLES_BINDING.

#ifndef VOXEL_SAMPLING_GLSL
#define VOXEL_SAMPLING_GLSL

// A voxel's new TSDF sample when the voxel is not updated (any value above 1).
const float NO_SAMPLE = 2.0;
#include "common/no_pixel.glsl"

// What the frame says about four voxels along x: each one's new TSDF sample
// (NO_SAMPLE: not updated), its pixel's colour, and its pixel when the voxel
// lies within the semantic band of the pixel's depth (else NO_PIXEL).
struct QuadSamples {
  vec4 tsdf;
  uvec4 rgba;
  uvec4 pixel;
};

// The voxel at global coordinate g, `band` the semantic band's half-width
// in metres.
void sample_voxel(ivec3 g, float band, out float tsdf_sample, out uint rgba, out uint pixel_seen) {
  tsdf_sample = NO_SAMPLE;
  rgba = 0u;
  pixel_seen = NO_PIXEL;
  precise vec3 p = vec3(g) * frame.voxel_size;
  vec3 c = transform_point(frame.world_to_camera, p);
  if (c.z <= 0.0) return;
  precise float inv_z = 1.0 / c.z;
  precise float u = frame.fx * (c.x * inv_z) + frame.cx;
  precise float v = frame.fy * (c.y * inv_z) + frame.cy;
  precise float ur = floor(u + 0.5);
  precise float vr = floor(v + 0.5);
  if (ur < 0.0 || vr < 0.0 || ur >= float(frame.width) || vr >= float(frame.height)) return;
  uint pixel = uint(vr) * frame.width + uint(ur);
  uvec2 sample_at = texelFetch(pixel_texels, int(pixel)).xy;
  precise float d = float(sample_at.x) * frame.depth_unit;
  if (d < frame.depth_min || d > frame.depth_max) return;
  precise float sdf = d - c.z;
  if (sdf < -frame.truncation) return;
  tsdf_sample = min(1.0, sdf * frame.inv_truncation);
  rgba = sample_at.y;
  pixel_seen = abs(sdf) > band ? NO_PIXEL : pixel;
}

// The four voxels g, g + x, g + 2x, g + 3x.
QuadSamples sample_quad(ivec3 g, float band) {
  QuadSamples s;
  sample_voxel(g, band, s.tsdf.x, s.rgba.x, s.pixel.x);
  sample_voxel(g + ivec3(1, 0, 0), band, s.tsdf.y, s.rgba.y, s.pixel.y);
  sample_voxel(g + ivec3(2, 0, 0), band, s.tsdf.z, s.rgba.z, s.pixel.z);
  sample_voxel(g + ivec3(3, 0, 0), band, s.tsdf.w, s.rgba.w, s.pixel.w);
  return s;
}

#endif  // VOXEL_SAMPLING_GLSL
