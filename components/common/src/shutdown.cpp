#include "ipt/common/shutdown.hpp"

#include <algorithm>
#include <atomic>
#include <csignal>
#include <thread>

namespace ipt::shutdown {
namespace {
std::atomic<bool> g_requested{false};

extern "C" void on_signal(int /*signo*/) { g_requested.store(true); }
}  // namespace

void install_handlers() {
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

bool requested() { return g_requested.load(); }

void request() { g_requested.store(true); }

bool wait_for(std::chrono::milliseconds timeout) {
  // Polling in short slices keeps the handler async-signal-safe (it only stores a flag).
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!g_requested.load()) {
    const auto now = std::chrono::steady_clock::now();
    if (now >= deadline) return false;
    std::this_thread::sleep_for(std::min<std::chrono::steady_clock::duration>(
        deadline - now, std::chrono::milliseconds(20)));
  }
  return true;
}

}  // namespace ipt::shutdown
