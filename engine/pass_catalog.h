#pragma once
// Every compute pass the engine declares (engine/vk/pass.h), module by
// module, so tests/test_pass_declarations.cpp can hold each declaration
// against its shader's SPIR-V, and fail for a shader none covers. A new
// pass is its shader, its declaration in its module's *_passes.h (listed in
// that header's kAll), its CPU twin and its test.

#include <vector>

#include "engine/vk/pass.h"

namespace semfuse::engine {

std::vector<const vk::PassDeclaration*> all_pass_declarations();

}  // namespace semfuse::engine
