#include "host/cli/validation_status.h"

#include <cstdio>

namespace semfuse::host {

int exit_status_after_validation(const engine::vk::Context& context, int status) {
  if (status != 0 || !context.validation_enabled()) return status;
  const size_t messages = context.validation_messages().size();
  if (messages == 0) return status;
  std::fprintf(stderr, "semfuse: the Vulkan validation layer reported %zu message%s (above): the run fails\n", messages,
               messages == 1 ? "" : "s");
  return 1;
}

}  // namespace semfuse::host
