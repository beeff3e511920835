#pragma once
/// \file interrupt.h
/// \brief A process-wide request to stop a running flow: set it (a signal handler may) and the
/// flow returns StopReason::Interrupted before its next iteration, keeping its current state.

#include <atomic>

namespace cutflow {

/// Checked by the flows' iteration loop; lock-free, so a signal handler may store to it.
inline std::atomic<bool> flow_interrupt_requested{false};

}  // namespace cutflow
