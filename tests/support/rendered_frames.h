#pragma once
// Frames rendered by host/simulation (render_rgbd) as the engine's fusion
// takes them, shared by the tests that fuse an analytic scene.

#include <cstdint>
#include <vector>

#include "engine/fusion/fusion_types.h"
#include "host/simulation/analytic_scene.h"
#include "host/simulation/rgbd_renderer.h"

namespace semfuse::test {

// The frame points into `r`'s depth and, when given, into `rgba` (`r`'s
// colour packed by engine::pack_rgba); both must outlive it. Without
// `rgba` the fusion keeps no colour.
inline engine::FusionFrame fusion_frame(const simulation::RgbdFrame& r, const simulation::PinholeCamera& camera,
                                        const std::vector<uint32_t>* rgba = nullptr) {
  engine::FusionFrame f;
  f.width = r.width;
  f.height = r.height;
  f.depth = r.depth_mm.data();
  f.rgba = rgba ? rgba->data() : nullptr;
  f.intrinsics = {float(camera.fx), float(camera.fy), float(camera.cx), float(camera.cy)};
  f.camera_to_world = r.camera_to_world;
  return f;
}

}  // namespace semfuse::test
