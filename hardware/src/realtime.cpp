#include "robustlab/hardware/realtime.hpp"

#include <pthread.h>
#include <sched.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>

namespace rl::hw {

std::string requestRealtime(int priority) {
  if (const char* off = std::getenv("ROBUSTLAB_NO_REALTIME"); off && *off && std::strcmp(off, "0") != 0)
    return "real-time scheduling turned off (ROBUSTLAB_NO_REALTIME)";
  sched_param p{};
  p.sched_priority = priority;
  const int e = pthread_setschedparam(pthread_self(), SCHED_FIFO, &p);
  if (e == 0) return {};
  return std::string("no real-time priority (SCHED_FIFO ") + std::to_string(priority) + "): " + std::strerror(e) +
         "; the bus timing then depends on the machine's load (grant CAP_SYS_NICE or an rtprio limit)";
}

}  // namespace rl::hw
