#pragma once
// A handheld camera path through a synthetic room, shaped like a ScanNet
// capture: the camera is carried at about head height along a loop through
// the room's free floor (floor_plan.h), through its middle as well as along
// its walls, and back to where it started, so places are seen again; at
// each of a sequence of gaze points it turns to look at a piece of surface
// within a few metres and facing it that it has looked at least so far,
// where most of what it could see is still unseen: the floor at its feet
// (pitched well down), furniture, walls above the furniture (pitched up).
// Hand shake on top. Poses are camera-to-world in ScanNet's convention (x
// right, y down, z forward; world z up), each aimed with the simulated
// cameras' look_at (host/simulation/camera.h). Same room, frames and seed,
// same poses.

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "host/synth/room_generator.h"

namespace semfuse::host::synth {

// `frames` poses at 30 Hz.
std::vector<Eigen::Matrix4d> handheld_path(const SynthRoom& room, int frames, uint64_t seed);

}  // namespace semfuse::host::synth
