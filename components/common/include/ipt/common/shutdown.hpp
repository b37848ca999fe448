// Clean shutdown on SIGINT/SIGTERM: the handler only sets an atomic flag; waiters poll it with a
// bounded wait so nothing blocks forever.
#pragma once

#include <chrono>

namespace ipt::shutdown {

// Installs the SIGINT/SIGTERM handlers (idempotent).
void install_handlers();

bool requested();

// Requests shutdown from code (tests, fatal faults).
void request();

// Sleeps up to `timeout`, returning early (true) when shutdown is requested.
bool wait_for(std::chrono::milliseconds timeout);

}  // namespace ipt::shutdown
