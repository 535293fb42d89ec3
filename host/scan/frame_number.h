#pragma once
// Frame numbers spelled in file names ("frame-000042.depth.png", "42.png"),
// read the same way by every layout that numbers its files: the frame
// folder, ScanNet's export and its label-filt/instance-filt images.

#include <cstdint>
#include <string>

namespace semfuse::host {

// The frame number `digits` spells in decimal, as Frame::index holds it;
// throws ScanError naming `file` when it is past 4294967295 (it used to say
// only "stoul", or wrap to another frame's number).
uint32_t frame_number_in_name(const std::string& digits, const std::string& file);

}  // namespace semfuse::host
