// Real-time scheduling for the threads that drive the servo bus.
//
// A 5 ms control period leaves no room for a scheduler that lets a compile
// job run first: the driver process, the run thread that steps the arm and
// the emulator ask for SCHED_FIFO. They block on I/O or sleep between cycles,
// and the kernel's RT throttling (sched_rt_runtime_us) keeps a share of each
// core for everything else. Without the privilege (CAP_SYS_NICE or an
// RLIMIT_RTPRIO, e.g. `@robustlab - rtprio 40` in /etc/security/limits.conf)
// the thread keeps its normal priority and the caller gets the reason.
#pragma once

#include <string>

namespace rl::hw {

// Priorities (SCHED_FIFO, 1..99): the bus driver above the run thread.
inline constexpr int kDriverPriority = 30;
inline constexpr int kRunThreadPriority = 20;

// Puts the calling thread under SCHED_FIFO at `priority`. Returns "" on
// success, else why not (the thread is unchanged). Threads it creates later
// inherit the policy. ROBUSTLAB_NO_REALTIME=1 turns it off.
std::string requestRealtime(int priority);

}  // namespace rl::hw
