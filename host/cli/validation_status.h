#pragma once
// A validated run (SEMFUSE_VALIDATION=1, as under ctest) that drew reports
// from the Vulkan validation layer fails: the command's outputs are written,
// but its exit status says that it broke a Vulkan rule, which a script or a
// test then sees rather than a line lost in the log.

#include "engine/vk/context.h"

namespace semfuse::host {

// `status` unless it is 0 and the context recorded validation messages; then
// one line on stderr and 1.
int exit_status_after_validation(const engine::vk::Context& context, int status);

}  // namespace semfuse::host
