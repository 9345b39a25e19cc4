// Network stream source: an HTTP MJPEG server (as smartphone camera apps serve) on the loopback
// of a private network namespace, read through OpenImageSource with an http:// URL.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <atomic>
#include <thread>

#include "evp/camera/camera_node.h"
#include "evp/camera/sources.h"
#include "evp/common/time.h"
#include "live_read.h"
#include "support/netns.h"
#include "test_images.h"

namespace evp::camera {
namespace {

/// Serves `frames` JPEGs as multipart/x-mixed-replace to one client, then closes.
class MjpegServer {
 public:
  explicit MjpegServer(int frames) : frames_(frames) {
    fd_ = socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    a.sin_port = 0;
    const int one = 1;
    setsockopt(fd_, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
    bind(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a);
    listen(fd_, 4);
    socklen_t len = sizeof a;
    getsockname(fd_, reinterpret_cast<sockaddr*>(&a), &len);
    port_ = ntohs(a.sin_port);
    thread_ = std::thread([this] { Serve(); });
  }
  ~MjpegServer() {
    shutdown(fd_, SHUT_RDWR);
    close(fd_);
    thread_.join();
  }
  int port() const { return port_; }
  int served() const { return served_.load(); }

 private:
  void Serve() {
    // FFmpeg may probe with one connection and then read with another: serve each in turn.
    while (true) {
      const int c = accept(fd_, nullptr, nullptr);
      if (c < 0) return;
      char req[2048];
      [[maybe_unused]] ssize_t n = recv(c, req, sizeof req, 0);
      const std::string head =
          "HTTP/1.0 200 OK\r\nContent-Type: multipart/x-mixed-replace; boundary=evpframe\r\n"
          "Cache-Control: no-cache\r\nConnection: close\r\n\r\n";
      bool ok = send(c, head.data(), head.size(), MSG_NOSIGNAL) > 0;
      for (int i = 0; ok && i < frames_; ++i) {
        std::vector<uint8_t> jpg;
        cv::imencode(".jpg", test::MakeImage(320, 240, 3, i), jpg);
        const std::string part = "--evpframe\r\nContent-Type: image/jpeg\r\nContent-Length: " +
                                 std::to_string(jpg.size()) + "\r\n\r\n";
        ok = send(c, part.data(), part.size(), MSG_NOSIGNAL) > 0 &&
             send(c, jpg.data(), jpg.size(), MSG_NOSIGNAL) > 0 &&
             send(c, "\r\n", 2, MSG_NOSIGNAL) > 0;
        if (ok) ++served_;
        std::this_thread::sleep_for(std::chrono::milliseconds(20));  // a 50 Hz camera
      }
      close(c);
    }
  }
  int fd_ = -1;
  int port_ = 0;
  int frames_;
  std::atomic<int> served_{0};
  std::thread thread_;
};

TEST(CameraStream, ReadsAnHttpMjpegStreamThenReportsItsLoss) {
  EVP_REQUIRE_NETNS();
  MjpegServer server(40);
  SourceOptions o;
  o.path = "http://127.0.0.1:" + std::to_string(server.port()) + "/video";
  o.read_timeout_s = 2;
  o.max_read_failures = 2;
  std::unique_ptr<ImageSource> s = OpenImageSource(o);
  EXPECT_NE(s->Describe().find("stream http://127.0.0.1"), std::string::npos) << s->Describe();
  const test::LiveRead r = test::ReadUntilStopped(s.get(), 200, 320, 240);
  EXPECT_GE(r.frames_ok, 20) << r.why;
  // The server closed after its frames: the stream is gone, which is an error, not an end.
  EXPECT_EQ(r.last, SourceStatus::kError) << r.why;
  EXPECT_FALSE(r.why.empty());
}

TEST(CameraStream, NodeReportsALostStreamAsSourceError) {
  EVP_REQUIRE_NETNS();
  MjpegServer server(15);
  CameraNodeOptions o;
  o.source.path = "http://127.0.0.1:" + std::to_string(server.port()) + "/video";
  o.source.read_timeout_s = 2;
  o.source.max_read_failures = 2;
  o.fps = 0;
  o.transport.lcm_url = "memq://";
  transport::Bus bus(o.transport);
  CameraNode node(o, &bus, OpenImageSource(o.source));
  EXPECT_EQ(node.Run(StopToken()), CameraNode::Result::kSourceError);
  EXPECT_GE(node.images_published(), 5);
  EXPECT_EQ(node.counters().Get("source.error"), 1);
  EXPECT_NE(node.last_error().find("giving up"), std::string::npos) << node.last_error();
}

TEST(CameraStream, UnreachableUrlIsASourceError) {
  EVP_REQUIRE_NETNS();
  SourceOptions o;
  o.path = "http://127.0.0.1:9/nothing";  // discard port: nobody listens in this namespace
  o.open_timeout_s = 2;
  try {
    OpenImageSource(o);
    ADD_FAILURE() << "opened an unreachable URL";
  } catch (const SourceError& e) {
    EXPECT_NE(std::string(e.what()).find("cannot open stream http://127.0.0.1:9/nothing"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace evp::camera
