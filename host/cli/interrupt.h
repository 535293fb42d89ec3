#pragma once
// Ctrl-C handling for long commands: the first SIGINT or SIGTERM sets a flag
// the work loop checks, so it stops cleanly and writes nothing half-done; a
// second one ends the process at once.

#include <atomic>

namespace semfuse::host {

// Installs the handlers and returns the flag they set. The flag is process
// wide by nature (signals are), which is why it is the one global here.
const std::atomic<bool>& install_interrupt_handler();

}  // namespace semfuse::host
