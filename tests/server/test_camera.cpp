// The camera relay (labd --camera URL): a tiny MJPEG server in the test
// (multipart/x-mixed-replace of small JPEG-framed parts, ustreamer's format),
// labd relaying it to signed-in users only, frames advancing, and the part
// parser on split and length-less input.
#include "auth_client.hpp"

#include "robustlab/server/camera.hpp"

#include <gtest/gtest.h>

#include <atomic>

using namespace labd_test;
using rl::db::Role;

namespace {

std::string fakeJpeg(int n) {
  std::string j = "\xFF\xD8\xFF\xE0";
  j += "frame-" + std::to_string(n);
  j += "\xFF\xD9";
  return j;
}

// Serves an endless MJPEG stream on 127.0.0.1:port (one client at a time).
class MjpegServer {
 public:
  MjpegServer() : acceptor_(ioc_, tcp::endpoint(net::ip::make_address("127.0.0.1"), 0)) {
    port_ = acceptor_.local_endpoint().port();
    thread_ = std::thread([this] { serve(); });
  }
  ~MjpegServer() {
    stop_ = true;
    beast::error_code ec;
    acceptor_.close(ec);
    thread_.join();
  }
  unsigned short port() const { return port_; }
  int sent() const { return sent_.load(); }

 private:
  void serve() {
    while (!stop_) {
      beast::error_code ec;
      tcp::socket s(ioc_);
      acceptor_.accept(s, ec);
      if (ec) return;
      char req[1024];
      s.read_some(net::buffer(req), ec);
      net::write(s, net::buffer(std::string("HTTP/1.0 200 OK\r\nContent-Type: multipart/x-mixed-replace;boundary=boundarydonotcross\r\n\r\n")), ec);
      for (int i = 1; !stop_ && !ec; ++i) {
        const std::string j = fakeJpeg(i);
        const std::string part = "--boundarydonotcross\r\nContent-Type: image/jpeg\r\nContent-Length: " + std::to_string(j.size()) +
                                 "\r\n\r\n" + j + "\r\n";
        net::write(s, net::buffer(part), ec);
        ++sent_;
        std::this_thread::sleep_for(std::chrono::milliseconds(40));
      }
    }
  }
  net::io_context ioc_;
  tcp::acceptor acceptor_;
  unsigned short port_ = 0;
  std::atomic<bool> stop_{false};
  std::atomic<int> sent_{0};
  std::thread thread_;
};

TEST(CameraParser, SplitsPartsWithAndWithoutContentLength) {
  std::vector<std::string> got;
  rl::server::CameraRelay::Parser p("b");
  const std::string stream = "--b\r\nContent-Type: image/jpeg\r\nContent-Length: " + std::to_string(fakeJpeg(1).size()) +
                             "\r\n\r\n" + fakeJpeg(1) + "\r\n--b\r\nContent-Type: image/jpeg\r\n\r\n" + fakeJpeg(2) +
                             "\r\n--b\r\nContent-Type: text/plain\r\n\r\nnot a jpeg\r\n--b\r\n";
  for (char c : stream) p.feed(&c, 1, [&](std::string f) { got.push_back(std::move(f)); });
  ASSERT_EQ(got.size(), 2u);
  EXPECT_EQ(got[0], fakeJpeg(1));
  EXPECT_EQ(got[1], fakeJpeg(2));
  EXPECT_THROW(rl::server::CameraRelay("rtsp://cam/stream"), std::invalid_argument);
  EXPECT_THROW(rl::server::CameraRelay("http://:80/x"), std::invalid_argument);
}

TEST(Camera, RelayedToSignedInUsersOnly) {
  MjpegServer cam;
  const auto db = tempDb("camera");
  makeUsers(db, {{"olga", Role::observer, ""}});
  Labd labd(db, {"--camera", "http://127.0.0.1:" + std::to_string(cam.port()) + "/stream"});
  const Creds olga{signIn(labd.port(), "olga", "password-123")};
  ASSERT_FALSE(olga.cookie.empty());
  EXPECT_EQ(send(labd.port(), "GET", "/api/hardware/camera.jpg").status, 401) << "anonymous";
  AuthReply first;
  for (int i = 0; i < 200; ++i) {
    first = send(labd.port(), "GET", "/api/hardware/camera.jpg", olga);
    if (first.status == 200) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  ASSERT_EQ(first.status, 200) << first.body;
  EXPECT_EQ(first.headers["content-type"], "image/jpeg");
  EXPECT_EQ(first.body.substr(0, 2), "\xFF\xD8");
  EXPECT_NE(first.body.find("frame-"), std::string::npos);
  const long long seq = std::stoll(first.headers["x-frame-seq"]);
  // The same frame again: 204 with ?after=seq; later frames are newer.
  AuthReply later;
  for (int i = 0; i < 100; ++i) {
    later = send(labd.port(), "GET", "/api/hardware/camera.jpg?after=" + std::to_string(seq), olga);
    if (later.status == 200) break;
    EXPECT_EQ(later.status, 204);
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ASSERT_EQ(later.status, 200);
  EXPECT_GT(std::stoll(later.headers["x-frame-seq"]), seq);
  EXPECT_NE(later.body, first.body);
  auto st = send(labd.port(), "GET", "/api/hardware/camera", olga).j();
  EXPECT_EQ(st["connected"], true) << st.dump();
  EXPECT_GT(st["frames"].get<long long>(), 1);
}

TEST(Camera, WithoutTheOptionTheFrameIs404) {
  const auto db = tempDb("camera-none");
  Labd labd(db);
  EXPECT_EQ(send(labd.port(), "GET", "/api/hardware/camera.jpg").status, 404);
}

}  // namespace
