#pragma once
// A handheld-like camera path through a synthetic room: walking loops
// around the room's middle at head height, panning across the far walls and
// furniture, with hand shake on top. Poses are camera-to-world in ScanNet's
// convention (x right, y down, z forward; world z up), each aimed with the
// simulated cameras' look_at (host/simulation/camera.h).

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "host/synth/room_generator.h"

namespace semfuse::host::synth {

std::vector<Eigen::Matrix4d> handheld_path(const SynthRoom& room, int frames, uint64_t seed);

}  // namespace semfuse::host::synth
