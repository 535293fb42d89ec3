#include "host/cli/interrupt.h"

#include <csignal>
#include <cstdlib>
#include <unistd.h>

namespace semfuse::host {
namespace {

std::atomic<bool> interrupted{false};

extern "C" void on_signal(int) {
  if (interrupted.exchange(true)) _exit(130);
}

}  // namespace

const std::atomic<bool>& install_interrupt_handler() {
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  return interrupted;
}

}  // namespace semfuse::host
