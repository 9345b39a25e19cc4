#pragma once
/// LCM URLs and host identity for the procman programs.

#include <string>

namespace evp::procman {

/// Channel names of the procman protocol (exact, no vehicle suffix).
inline constexpr const char* kChannelInfo = "PM_INFO";
inline constexpr const char* kChannelOrders = "PM_ORDERS";
inline constexpr const char* kChannelOutput = "PM_OUTPUT";
inline constexpr const char* kChannelDiscover = "PM_DISCOVER";

/// The URL to use: `given`, else $LCM_DEFAULT_URL, else LCM's default; udpm URLs get
/// recv_buf_size=4194304 unless they set it.
std::string ProcmanLcmUrl(const std::string& given);

/// This host's name ("localhost" if it cannot be read).
std::string HostName();

}  // namespace evp::procman
