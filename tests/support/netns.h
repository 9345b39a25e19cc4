#pragma once
/// Network namespaces for tests that need real UDP multicast, so parallel tests never hear
/// each other and no packet leaves the machine.
///
///   TEST(Camera, MulticastAt30Hz) {
///     EVP_REQUIRE_NETNS();   // this process now has its own loopback-only network
///     ...                    // udpm:// works on loopback; child processes inherit it
///   }
///
/// For several "hosts", ScopedNetns creates named namespaces (ip netns) and ConnectVeth joins
/// two with a veth pair and a multicast route over it.

#include <gtest/gtest.h>

#include <string>

namespace evp::test {

/// Moves the calling process into a new network namespace with loopback up and a multicast
/// route on it (once per process; later calls are no-ops). Returns "" on success, else why it
/// could not (e.g. not root). Call it before starting threads.
std::string EnterPrivateNetns();

/// Runs a shell command, returns its exit status (or -1); output goes to the test's output.
int Shell(const std::string& command);

/// A named network namespace (ip netns), deleted with every process still in it on scope exit.
class ScopedNetns {
 public:
  /// Creates `<prefix>-<pid>-<n>` with loopback up and a multicast route on loopback.
  explicit ScopedNetns(const std::string& prefix);
  ~ScopedNetns();
  ScopedNetns(const ScopedNetns&) = delete;
  ScopedNetns& operator=(const ScopedNetns&) = delete;

  bool ok() const { return ok_; }
  const std::string& name() const { return name_; }
  /// Prefix that runs a command inside: "ip netns exec NAME ".
  std::string Exec() const { return "ip netns exec " + name_ + " "; }

 private:
  std::string name_;
  bool ok_ = false;
};

/// Joins `a` and `b` with a veth pair (addresses 10.<x>.0.1/24 and 10.<x>.0.2/24 where x is
/// derived from the pid) and routes multicast over it in both, replacing the loopback route.
/// Returns false if any step failed.
bool ConnectVeth(const ScopedNetns& a, const ScopedNetns& b);

}  // namespace evp::test

/// Skips the test (with the reason) unless the process could enter a private network namespace.
#define EVP_REQUIRE_NETNS()                                              \
  do {                                                                   \
    const std::string evp_netns_error = ::evp::test::EnterPrivateNetns(); \
    if (!evp_netns_error.empty()) GTEST_SKIP() << evp_netns_error;       \
  } while (0)
