// The one mapping of errors to exit codes (core/Errors.h; README, "Exit codes") for the programs
// vdb_aniso_mesh, aniso_sph and aniso_convert. Each program words its own messages.
#pragma once

#include "core/Errors.h"

#include <exception>
#include <new>
#include <string>

namespace aniso::tool {

enum class ExitKind { Usage, Input, Output, Interrupted, MemoryLimit, OutOfMemory, Internal };

struct ExitStatus {
    int code = kExitFailure;  ///< the process's exit code
    ExitKind kind = ExitKind::Internal;
    std::string message;      ///< the exception's what() ("an allocation failed (std::bad_alloc)" for bad_alloc)
};

/// The exit status of the exception in flight: call it only inside a catch block.
inline ExitStatus currentExitStatus() {
    try {
        throw;
    } catch (const UsageError& e) {
        return {kExitUsage, ExitKind::Usage, e.what()};
    } catch (const InputError& e) {
        return {kExitInput, ExitKind::Input, e.what()};
    } catch (const OutputError& e) {
        return {kExitOutput, ExitKind::Output, e.what()};
    } catch (const Interrupted& e) {
        return {kExitInterrupted, ExitKind::Interrupted, e.what()};
    } catch (const MemoryLimitError& e) {
        return {kExitOutput, ExitKind::MemoryLimit, e.what()};
    } catch (const std::bad_alloc&) {
        return {kExitOutput, ExitKind::OutOfMemory, "an allocation failed (std::bad_alloc)"};
    } catch (const std::exception& e) {
        return {kExitFailure, ExitKind::Internal, e.what()};
    } catch (...) {
        return {kExitFailure, ExitKind::Internal, "unknown exception"};
    }
}

}  // namespace aniso::tool
