#pragma once
// Cooperative interruption: a SIGINT/SIGTERM handler that only sets a flag, which
// long operations poll between units of work (a file, a clip) and then roll back or
// stop cleanly. lib/ functions take the flag as `const std::atomic<bool>*` and never
// install handlers themselves; cmd/ calls install_interrupt_handlers().

#include <atomic>

namespace stylefill {

// The process-wide flag the handlers set.
const std::atomic<bool>& interrupt_flag();

// Installs the handlers for SIGINT and SIGTERM (idempotent). A second signal while
// the flag is already set restores the default action, so it kills the process.
void install_interrupt_handlers();

}  // namespace stylefill
