// Network stream source over RTSP: a real RTSP server (GStreamer's gst-rtsp-server, driven by
// tests/support/rtsp_server.py) on the loopback of a private network namespace, read through
// OpenImageSource with an rtsp:// URL as a phone camera app would serve it. Skips when the
// server's packages are missing (scripts/install-deps installs them).
#include <signal.h>
#include <stdlib.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <cstdio>
#include <memory>
#include <string>

#include "evp/camera/camera_node.h"
#include "evp/camera/sources.h"
#include "evp/common/time.h"
#include "live_read.h"
#include "process.h"
#include "support/netns.h"

namespace evp::camera {
namespace {

/// The RTSP server as a child process; url() once it listens, "" if it could not start.
class RtspServer {
 public:
  RtspServer(int frames, const std::string& tmp)
      : child_({"/usr/bin/python3", std::string(std::getenv("EVP_SOURCE_DIR")) +
                                        "/tests/support/rtsp_server.py",
                "--frames", std::to_string(frames), "--width", "320", "--height", "240",
                "--fps", "30"},
               tmp) {
    if (child_.WaitForOutput("ready ", 30)) {
      const std::string out = test::ReadFile(child_.out_path());
      port_ = std::stoi(out.substr(out.find("ready ") + 6));
    }
  }
  ~RtspServer() {
    if (!stopped_) Kill(SIGINT);
  }
  std::string url() const {
    return port_ ? "rtsp://127.0.0.1:" + std::to_string(port_) + "/cam" : "";
  }
  void Kill(int sig) {
    child_.Signal(sig);
    child_.Wait(10);
    stopped_ = true;
  }

 private:
  test::Child child_;
  int port_ = 0;
  bool stopped_ = false;
};

std::string TempDir() {
  char dir[] = "/tmp/evp_rtsp_XXXXXX";
  return mkdtemp(dir);
}

TEST(CameraRtsp, ReadsAnRtspStreamThenReportsItsEnd) {
  EVP_REQUIRE_NETNS();
  if (access("/usr/bin/python3", X_OK) != 0) GTEST_SKIP() << "no /usr/bin/python3";
  const std::string tmp = TempDir();
  RtspServer server(60, tmp);  // 2 s of video at 30 fps, then end of stream
  if (server.url().empty()) GTEST_SKIP() << "the GStreamer RTSP server did not start (packages?)";
  SourceOptions o;
  o.path = server.url();
  o.open_timeout_s = 10;
  o.read_timeout_s = 2;
  o.max_read_failures = 2;
  std::unique_ptr<ImageSource> s = OpenImageSource(o);
  EXPECT_NE(s->Describe().find("stream rtsp://127.0.0.1"), std::string::npos) << s->Describe();
  const test::LiveRead r = test::ReadUntilStopped(s.get(), 400, 320, 240);
  std::printf("RTSP: %d frames read, then: %s\n", r.frames_ok, r.why.c_str());
  EXPECT_GE(r.frames_ok, 30) << r.why;
  EXPECT_LE(r.frames_ok, 60);  // never more frames than were served
  // The server's stream ended: for a live source that is an error (the camera is gone).
  EXPECT_EQ(r.last, SourceStatus::kError) << r.why;
  EXPECT_FALSE(r.why.empty());
}

TEST(CameraRtsp, NodeReportsAServerKilledMidStreamAsSourceError) {
  EVP_REQUIRE_NETNS();
  if (access("/usr/bin/python3", X_OK) != 0) GTEST_SKIP() << "no /usr/bin/python3";
  const std::string tmp = TempDir();
  RtspServer server(100000, tmp);
  if (server.url().empty()) GTEST_SKIP() << "the GStreamer RTSP server did not start (packages?)";
  CameraNodeOptions o;
  o.source.path = server.url();
  o.source.open_timeout_s = 10;
  o.source.read_timeout_s = 2;
  o.source.max_read_failures = 2;
  o.fps = 0;
  o.max_images = 0;
  o.transport.lcm_url = "memq://";
  transport::Bus bus(o.transport);
  int images = 0;
  bool killed = false;
  bus.Subscribe<evp::image_t>(channels::kImage, [&](const evp::image_t&, const transport::RxInfo&) {
    if (++images == 20 && !killed) {
      server.Kill(SIGKILL);  // the phone goes away mid-stream
      killed = true;
    }
  });
  CameraNode node(o, &bus, OpenImageSource(o.source));
  StopToken stop;
  EXPECT_EQ(node.Run(stop), CameraNode::Result::kSourceError);
  EXPECT_TRUE(killed);
  EXPECT_GE(node.images_published(), 20);
  EXPECT_EQ(node.counters().Get("source.error"), 1);
  EXPECT_NE(node.last_error().find("giving up"), std::string::npos) << node.last_error();
}

}  // namespace
}  // namespace evp::camera
