// The driver's wire format (internal): each SOCK_SEQPACKET message is
// [type u8][seq u32][payload]. JSON payloads are UTF-8 text; the step
// messages are fixed little-endian binary so that a control step allocates
// nothing on either side.
#pragma once

#include "robustlab/hardware/arm.hpp"

#include <sys/socket.h>
#include <sys/types.h>

#include <array>
#include <cstdint>
#include <cstring>
#include <string>

namespace rl::hw::wire {

inline constexpr std::size_t kMaxMessage = 1 << 16;
inline constexpr int kMaxEventsPerReply = 32;

enum Type : std::uint8_t {
  json = 'J',
  lease = 'L',
  approach_begin = 'A',
  approach_step = 'a',
  start = 'G',
  step = 'S',
  finish = 'F',
  release = 'R',
};

// A fixed buffer with a write and a read cursor.
struct Buffer {
  std::array<std::uint8_t, kMaxMessage> bytes{};
  std::size_t size = 0, pos = 0;
  bool overflow = false;

  void clear() { size = pos = 0; overflow = false; }
  void put(const void* p, std::size_t n) {
    if (size + n > bytes.size()) {
      overflow = true;
      return;
    }
    std::memcpy(bytes.data() + size, p, n);
    size += n;
  }
  template <class T>
  void put(T v) { put(&v, sizeof v); }
  bool get(void* p, std::size_t n) {
    if (pos + n > size) {
      overflow = true;
      return false;
    }
    std::memcpy(p, bytes.data() + pos, n);
    pos += n;
    return true;
  }
  template <class T>
  T get() {
    T v{};
    get(&v, sizeof v);
    return v;
  }
  void begin(Type t, std::uint32_t seq) {
    clear();
    put(static_cast<std::uint8_t>(t));
    put(seq);
  }
  std::string rest() const { return std::string(reinterpret_cast<const char*>(bytes.data() + pos), size - pos); }
};

inline void putEvent(Buffer& b, const ArmEvent& e) {
  b.put(static_cast<std::uint8_t>(e.kind));
  b.put(e.what);
  b.put(static_cast<std::int16_t>(e.joint));
  b.put(e.t);
  b.put(e.value);
  b.put(e.limit);
  b.put(e.duration);
}
inline ArmEvent getEvent(Buffer& b) {
  ArmEvent e;
  const auto kind = b.get<std::uint8_t>();
  e.kind = kind <= static_cast<std::uint8_t>(EventKind::approach_failed) ? static_cast<EventKind>(kind) : EventKind::servo_error;
  e.what = b.get<std::uint8_t>();
  e.joint = b.get<std::int16_t>();
  e.t = b.get<double>();
  e.value = b.get<double>();
  e.limit = b.get<double>();
  e.duration = b.get<double>();
  return e;
}

// Sends one message (never raises SIGPIPE). False when the peer is gone.
inline bool send(int fd, const Buffer& b) noexcept {
  for (;;) {
    const ssize_t w = ::send(fd, b.bytes.data(), b.size, MSG_NOSIGNAL);
    if (w == static_cast<ssize_t>(b.size)) return true;
    if (w < 0 && errno == EINTR) continue;
    return false;
  }
}

}  // namespace rl::hw::wire
