#include "InterruptHandler.h"

#include <signal.h>

#include <csignal>

namespace aniso::tool {

namespace {

// The programs' only global state: written by the handler, read between frames.
volatile std::sig_atomic_t gSignal = 0;
std::atomic<bool> gRequested{false};
static_assert(std::atomic<bool>::is_always_lock_free, "the handler may only touch lock-free atomics");

extern "C" void onSignal(int signal) {
    if (gSignal != 0) {  // second request: stop now, the default way
        std::signal(signal, SIG_DFL);
        std::raise(signal);
        return;
    }
    gSignal = signal;
    gRequested.store(true);
}

}  // namespace

void installInterruptHandlers() {
    struct sigaction action {};
    action.sa_handler = onSignal;
    sigemptyset(&action.sa_mask);
    action.sa_flags = SA_RESTART;  // let writes in progress complete
    sigaction(SIGINT, &action, nullptr);
    sigaction(SIGTERM, &action, nullptr);
    std::signal(SIGXFSZ, SIG_IGN);  // past RLIMIT_FSIZE a write fails (EFBIG, exit 4) instead of killing us
}

bool interruptRequested() { return gSignal != 0; }

int interruptSignal() { return gSignal; }

const std::atomic<bool>& interruptFlag() { return gRequested; }

}  // namespace aniso::tool
