#include "tests/reference/tsdf_fusion_reference.h"

#include <algorithm>
#include <array>
#include <cmath>

namespace semfuse::reference {
namespace {

using Vec3 = std::array<float, 3>;

Vec3 transform_point(const float m[12], const Vec3& p) {
  Vec3 out;
  for (int r = 0; r < 3; ++r) {
    out[r] = m[r * 4 + 0] * p[0] + m[r * 4 + 1] * p[1] + m[r * 4 + 2] * p[2] + m[r * 4 + 3];
  }
  return out;
}

// The TSDF as the volume stores it: 16-bit fixed point, 32767 steps to 1,
// rounded to the nearest step (ties to even).
float stored_tsdf(float tsdf) { return std::nearbyint(std::clamp(tsdf, -1.0f, 1.0f) * 32767.0f) / 32767.0f; }

float depth_at(const engine::FusionFrame& frame, float depth_unit, uint32_t u, uint32_t v) {
  return static_cast<float>(frame.depth[v * frame.width + u]) * depth_unit;
}

}  // namespace

std::optional<VoxelInView> view_voxel(const engine::GpuFrameParams& p, const engine::FusionFrame& frame, int gx,
                                      int gy, int gz) {
  const Vec3 pw = {static_cast<float>(gx) * p.voxel_size, static_cast<float>(gy) * p.voxel_size,
                   static_cast<float>(gz) * p.voxel_size};
  const Vec3 c = transform_point(p.world_to_camera, pw);
  if (c[2] <= 0.0f) return std::nullopt;
  const float inv_z = 1.0f / c[2];
  const float u = p.fx * (c[0] * inv_z) + p.cx;
  const float v = p.fy * (c[1] * inv_z) + p.cy;
  const float ur = std::floor(u + 0.5f);
  const float vr = std::floor(v + 0.5f);
  if (ur < 0.0f || vr < 0.0f || ur >= static_cast<float>(p.width) || vr >= static_cast<float>(p.height)) {
    return std::nullopt;
  }
  const uint32_t ui = static_cast<uint32_t>(ur);
  const uint32_t vi = static_cast<uint32_t>(vr);
  const float d = depth_at(frame, p.depth_unit, ui, vi);
  if (d < p.depth_min || d > p.depth_max) return std::nullopt;
  return VoxelInView{static_cast<size_t>(vi) * p.width + ui, d, c[2]};
}

TsdfFusionReference::TsdfFusionReference(const engine::TsdfParams& params) : params_(params) {
  volume_.voxel_size = params.voxel_size;
}

void TsdfFusionReference::touch_ray_blocks(const engine::GpuFrameParams& p, const engine::FusionFrame& frame,
                                           uint32_t u, uint32_t v) {
  const float d = depth_at(frame, p.depth_unit, u, v);
  if (d < p.depth_min || d > p.depth_max) return;
  // The band's end points in block units, as the allocation shader computes
  // them: camera centre + z * ray, the ray being the third rotation column
  // plus ry and rx times the second and first (all over the block size).
  const float* m = p.camera_to_world;
  const float rx = (static_cast<float>(u) - p.cx) * p.inv_fx;
  const float ry = (static_cast<float>(v) - p.cy) * p.inv_fy;
  const float z0 = std::max(d - p.truncation, 1e-3f);
  const float z1 = d + p.truncation;
  Vec3 ga, gb, dir;
  for (int k = 0; k < 3; ++k) {
    const float origin = m[k * 4 + 3] * p.inv_block_size;
    const float along_u = m[k * 4 + 0] * p.inv_block_size;
    const float row = (ry * m[k * 4 + 1] + m[k * 4 + 2]) * p.inv_block_size;
    const float ray = row + rx * along_u;
    ga[k] = origin + z0 * ray;
    gb[k] = origin + z1 * ray;
    dir[k] = gb[k] - ga[k];
  }
  // A 3-D DDA over the block grid from the cell of one end point to the
  // cell of the other: each step crosses, of the axes not yet at the end
  // cell, the one whose next cell boundary comes first along the band
  // (ties: x, then y, then z).
  std::array<int, 3> cell, last, step, left;
  Vec3 t_max, t_delta;
  for (int k = 0; k < 3; ++k) {
    cell[k] = static_cast<int>(std::floor(ga[k]));
    last[k] = static_cast<int>(std::floor(gb[k]));
    left[k] = std::abs(last[k] - cell[k]);
    step[k] = dir[k] > 0.0f ? 1 : -1;
    t_delta[k] = 1.0f / std::abs(dir[k]);
    const float to_boundary = dir[k] > 0.0f ? std::floor(ga[k]) + 1.0f - ga[k] : ga[k] - std::floor(ga[k]);
    t_max[k] = to_boundary * t_delta[k];
  }
  for (;;) {
    const engine::BlockCoord c{cell[0], cell[1], cell[2]};
    touched_.insert(c);
    volume_.blocks.try_emplace(c);  // a new block: every voxel unobserved
    int axis = -1;
    for (int k = 0; k < 3; ++k) {
      if (left[k] > 0 && (axis < 0 || t_max[k] < t_max[axis])) axis = k;
    }
    if (axis < 0) return;
    cell[axis] += step[axis];
    t_max[axis] += t_delta[axis];
    --left[axis];
  }
}

void TsdfFusionReference::integrate_block(const engine::GpuFrameParams& p, const engine::FusionFrame& frame,
                                          const engine::BlockCoord& b, Block& block) {
  for (int z = 0; z < kSignedBlockSide; ++z) {
    for (int y = 0; y < kSignedBlockSide; ++y) {
      for (int x = 0; x < kSignedBlockSide; ++x) {
        const std::optional<VoxelInView> seen = view_voxel(
            p, frame, b.x * kSignedBlockSide + x, b.y * kSignedBlockSide + y, b.z * kSignedBlockSide + z);
        if (!seen) continue;
        const float sdf = seen->depth - seen->camera_z;
        if (sdf < -p.truncation) continue;
        const float tsdf = std::min(1.0f, sdf * p.inv_truncation);

        Voxel& vox = block[local_index(x, y, z)];
        const float w = vox.weight;
        const float inv_nw = 1.0f / (w + 1.0f);
        vox.tsdf = stored_tsdf((vox.tsdf * w + tsdf) * inv_nw);
        if (frame.rgba) {
          const uint32_t rgba = frame.rgba[seen->pixel];
          for (int k = 0; k < 3; ++k) {
            const float channel = static_cast<float>((rgba >> (8 * k)) & 0xFF);
            const float blended = (static_cast<float>(vox.color[k]) * w + channel) * inv_nw;
            vox.color[k] = static_cast<uint8_t>(std::clamp(std::nearbyint(blended), 0.0f, 255.0f));
          }
        }
        vox.weight = std::min(w + 1.0f, p.max_weight);
      }
    }
  }
}

void TsdfFusionReference::integrate(const engine::FusionFrame& frame) {
  const engine::GpuFrameParams p = engine::make_frame_params(frame, params_, 0, 0);
  touched_.clear();
  for (uint32_t v = 0; v < frame.height; ++v) {
    for (uint32_t u = 0; u < frame.width; ++u) touch_ray_blocks(p, frame, u, v);
  }
  for (const engine::BlockCoord& b : touched_) integrate_block(p, frame, b, volume_.blocks.at(b));
  ++frames_;
  if (params_.gc_every_frames > 0 && frames_ % params_.gc_every_frames == 0) collect_garbage();
}

size_t TsdfFusionReference::collect_garbage() {
  size_t freed = 0;
  for (auto it = volume_.blocks.begin(); it != volume_.blocks.end();) {
    const bool holds_surface = std::any_of(it->second.begin(), it->second.end(), [](const Voxel& v) {
      return v.weight > 0.0f && std::abs(v.tsdf) < 1.0f;
    });
    if (holds_surface) {
      ++it;
    } else {
      it = volume_.blocks.erase(it);
      ++freed;
    }
  }
  return freed;
}

}  // namespace semfuse::reference
