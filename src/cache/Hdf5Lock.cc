#include "cache/Hdf5Lock.h"

#include "core/Errors.h"

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <thread>

#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

namespace aniso {

namespace {

std::recursive_mutex& globalHdf5Mutex() {
    static std::recursive_mutex m;
    return m;
}

volatile bool gIsolatedChild = false;

}  // namespace

Hdf5Lock::Hdf5Lock() {
    if (gIsolatedChild) return;
    globalHdf5Mutex().lock();
    mLocked = true;
}

Hdf5Lock::~Hdf5Lock() {
    if (mLocked) globalHdf5Mutex().unlock();
}

bool inIsolatedChild() { return gIsolatedChild; }

IsolatedResult runIsolated(const std::function<void()>& fn, double timeoutSeconds) {
    IsolatedResult result;
    pid_t pid;
    {
        Hdf5Lock lock;  // no thread of ours is inside HDF5 while we fork
        pid = fork();
        if (pid == 0) {
            gIsolatedChild = true;
            // Die of the signal itself (no sanitizer or fuzzer handler in the child).
            for (int sig : {SIGSEGV, SIGBUS, SIGABRT, SIGFPE, SIGILL}) std::signal(sig, SIG_DFL);
            int code = 0;
            try {
                fn();
            } catch (const InputError&) {
                code = 3;
            } catch (...) {
                code = 4;
            }
            _exit(code);  // no atexit handlers, no flush of the parent's stdio buffers
        }
    }
    if (pid < 0) return result;  // Unavailable

    using Clock = std::chrono::steady_clock;
    const auto start = Clock::now();
    auto pause = std::chrono::microseconds(20);
    int status = 0;
    for (;;) {
        const pid_t w = waitpid(pid, &status, WNOHANG);
        if (w == pid) break;
        if (w < 0 && errno != EINTR) return result;  // lost the child: Unavailable
        if (std::chrono::duration<double>(Clock::now() - start).count() > timeoutSeconds) {
            kill(pid, SIGKILL);
            while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {}
            result.outcome = IsolatedOutcome::TimedOut;
            return result;
        }
        std::this_thread::sleep_for(pause);
        pause = std::min(pause * 2, std::chrono::microseconds(5000));
    }
    if (WIFSIGNALED(status)) {
        result.outcome = IsolatedOutcome::Crashed;
        result.signal = WTERMSIG(status);
    } else if (WIFEXITED(status)) {
        result.exitCode = WEXITSTATUS(status);
        result.outcome = result.exitCode == 0 ? IsolatedOutcome::Ok
                         : (result.exitCode == 3 || result.exitCode == 4) ? IsolatedOutcome::Threw
                                                                          : IsolatedOutcome::Crashed;
    }
    return result;
}

}  // namespace aniso
