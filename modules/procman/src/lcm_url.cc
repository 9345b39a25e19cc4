#include "evp/procman/lcm_url.h"

#include <unistd.h>

#include <cstdlib>

namespace evp::procman {

std::string ProcmanLcmUrl(const std::string& given) {
  std::string url = given;
  if (url.empty()) {
    const char* env = std::getenv("LCM_DEFAULT_URL");
    url = env && *env ? env : "udpm://239.255.76.67:7667?ttl=0";
  }
  if (url.rfind("udpm://", 0) == 0 && url.find("recv_buf_size=") == std::string::npos) {
    url += (url.find('?') == std::string::npos ? "?" : "&");
    url += "recv_buf_size=4194304";
  }
  return url;
}

std::string HostName() {
  char buf[256] = {0};
  if (gethostname(buf, sizeof(buf) - 1) != 0 || buf[0] == 0) return "localhost";
  return buf;
}

}  // namespace evp::procman
