#pragma once
// A handheld camera's path through an analytic scene (analytic_scene.h), for
// the CPU RGB-D camera (rgbd_renderer.h) to render frames along.

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "host/simulation/analytic_scene.h"

namespace semfuse::simulation {

// One smooth loop of `frames` camera-to-world poses. In a scene with a room:
// a walk around the room's middle at 1.3-1.7 m above the floor, looking
// across the room at its contents, with hand shake (a few mm, a few tenths
// of a degree) and at least 0.5 m from every surface. Without a room: an
// orbit around the scene's bounds at 2.5 times their radius. Same scene,
// frames and seed, same poses.
std::vector<Eigen::Matrix4d> handheld_trajectory(const AnalyticScene& scene, int frames, uint64_t seed);

}  // namespace semfuse::simulation
