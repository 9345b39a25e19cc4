#include "support/netns.h"

#include <sched.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cstdlib>
#include <cstring>

namespace evp::test {

std::string EnterPrivateNetns() {
  static std::string result = [] {
    if (unshare(CLONE_NEWNET) != 0) {
      return std::string("cannot create a network namespace (need root / CAP_SYS_ADMIN): ") +
             std::strerror(errno);
    }
    if (Shell("ip link set lo up && ip link set lo multicast on && "
              "ip route add 224.0.0.0/4 dev lo") != 0) {
      return std::string("cannot set up loopback multicast in the new namespace");
    }
    setenv("EVP_IN_PRIVATE_NETNS", "1", 1);
    return std::string();
  }();
  return result;
}

int Shell(const std::string& command) {
  const int status = std::system(command.c_str());
  if (status == -1 || !WIFEXITED(status)) return -1;
  return WEXITSTATUS(status);
}

namespace {
std::atomic<int> g_counter{0};
}

ScopedNetns::ScopedNetns(const std::string& prefix)
    : name_(prefix + "-" + std::to_string(getpid()) + "-" + std::to_string(g_counter++)) {
  ok_ = Shell("ip netns add " + name_) == 0 &&
        Shell(Exec() + "sh -c 'ip link set lo up && ip link set lo multicast on && "
                       "ip route add 224.0.0.0/4 dev lo'") == 0;
}

ScopedNetns::~ScopedNetns() {
  // Kill whatever still runs inside, then delete the namespace.
  Shell("pids=$(ip netns pids " + name_ + " 2>/dev/null); [ -z \"$pids\" ] || kill -9 $pids; "
        "ip netns del " + name_ + " 2>/dev/null");
}

bool ConnectVeth(const ScopedNetns& a, const ScopedNetns& b) {
  static std::atomic<int> pair{0};
  const int n = pair++;
  const std::string va = "va" + std::to_string(getpid() % 100000) + "x" + std::to_string(n);
  const std::string vb = "vb" + std::to_string(getpid() % 100000) + "x" + std::to_string(n);
  const std::string net = "10." + std::to_string(1 + (getpid() + n) % 250) + ".0.";
  const bool ok =
      Shell("ip link add " + va + " type veth peer name " + vb) == 0 &&
      Shell("ip link set " + va + " netns " + a.name()) == 0 &&
      Shell("ip link set " + vb + " netns " + b.name()) == 0 &&
      Shell(a.Exec() + "sh -c 'ip addr add " + net + "1/24 dev " + va + " && ip link set " + va +
            " up && ip link set " + va + " multicast on && ip route replace 224.0.0.0/4 dev " +
            va + "'") == 0 &&
      Shell(b.Exec() + "sh -c 'ip addr add " + net + "2/24 dev " + vb + " && ip link set " + vb +
            " up && ip link set " + vb + " multicast on && ip route replace 224.0.0.0/4 dev " +
            vb + "'") == 0;
  return ok;
}

}  // namespace evp::test
