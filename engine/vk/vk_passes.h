#pragma once
// The compute layer's own pass (shaders/vk), declared once (engine/vk/
// pass.h): a smoke test of dispatch and of the device's float rounding.

#include <cstdint>

#include "engine/vk/pass.h"

namespace semfuse::engine::vk_passes {

struct FillSequencePush {
  float a, b, c;
  uint32_t n;
};

inline constexpr vk::PassBinding kFillSequenceBindings[] = {vk::storage("Out")};
inline constexpr vk::PassDeclaration kFillSequence{"vk/fill_sequence", kFillSequenceBindings,
                                                   sizeof(FillSequencePush)};

inline constexpr const vk::PassDeclaration* kAll[] = {&kFillSequence};

}  // namespace semfuse::engine::vk_passes
