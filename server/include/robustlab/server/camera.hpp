// The camera beside the plots (`labd --camera URL`): a relay that keeps one
// connection to an MJPEG source (for example ustreamer's
// http://HOST:8080/stream, multipart/x-mixed-replace of JPEG frames), holds its
// latest frame, and hands it to signed-in users (GET /api/hardware/camera.jpg,
// permission watch_camera; docs/api.md, "Camera"). It reconnects after a
// failure (every 2 s) and says what went wrong in its status.
//
// Frames are served one request each (the dashboard refreshes its image a few
// times a second): a long-lived MJPEG response would hold a server worker per
// viewer for as long as it watches.
#pragma once

#include <nlohmann/json.hpp>

#include <atomic>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

namespace rl::server {

class CameraRelay {
 public:
  // "http://host[:port]/path"; throws std::invalid_argument naming what is wrong.
  explicit CameraRelay(const std::string& url);
  ~CameraRelay();
  CameraRelay(const CameraRelay&) = delete;
  CameraRelay& operator=(const CameraRelay&) = delete;

  void start();
  void stop();

  struct Frame {
    std::shared_ptr<const std::string> jpeg;
    long long seq = 0;     // 1, 2, … since labd started
    double receivedAt = 0; // Unix s
  };
  // The latest frame, if any arrived in the last `maxAge` seconds.
  std::optional<Frame> latest(double maxAge = 5) const;
  // {url, connected, frames, error, last_frame_age_s}
  nlohmann::json status() const;

  // Splits a multipart/x-mixed-replace body into JPEG frames (exposed for tests):
  // feeds bytes, calls `onFrame` for each complete part that holds a JPEG.
  class Parser {
   public:
    explicit Parser(std::string boundary) : boundary_("--" + std::move(boundary)) {}
    template <class F>
    void feed(const char* data, std::size_t n, F&& onFrame) {
      buf_.append(data, n);
      while (next(onFrame)) {
      }
      if (buf_.size() > kMaxFrame * 2) buf_.clear();  // garbage without boundaries: start over
    }
    static constexpr std::size_t kMaxFrame = 8u << 20;

   private:
    template <class F>
    bool next(F& onFrame) {
      const auto start = buf_.find(boundary_);
      if (start == std::string::npos) return false;
      const auto headEnd = buf_.find("\r\n\r\n", start);
      if (headEnd == std::string::npos) return false;
      const std::string head = buf_.substr(start, headEnd - start);
      const std::size_t body = headEnd + 4;
      std::size_t length = std::string::npos;
      for (const char* key : {"Content-Length:", "content-length:", "Content-length:"}) {
        const auto at = head.find(key);
        if (at != std::string::npos) length = std::strtoull(head.c_str() + at + std::string(key).size(), nullptr, 10);
      }
      std::size_t end;
      if (length != std::string::npos) {
        if (length > kMaxFrame) {
          buf_.erase(0, body);
          return true;
        }
        if (buf_.size() < body + length) return false;
        end = body + length;
      } else {
        end = buf_.find("\r\n" + boundary_, body);
        if (end == std::string::npos) return false;
      }
      std::string frame = buf_.substr(body, end - body);
      buf_.erase(0, end);
      if (frame.size() >= 4 && static_cast<unsigned char>(frame[0]) == 0xFF && static_cast<unsigned char>(frame[1]) == 0xD8)
        onFrame(std::move(frame));
      return true;
    }
    std::string boundary_, buf_;
  };

 private:
  void loop();
  void session();  // one connection, until it fails or stop()

  std::string url_, host_, port_, target_;
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  Frame frame_;
  std::string error_;
  bool connected_ = false, stop_ = false;
  long long frames_ = 0;
  std::thread thread_;
  std::atomic<int> fd_{-1};
};

}  // namespace rl::server
