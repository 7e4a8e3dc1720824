// Datagrams the kernel dropped on this process's UDP sockets (SECURITY.md "Exposure of the bus"). liblcm
// reassembles fragmented messages in memory it does not report, and a full socket receive buffer drops
// datagrams before liblcm sees them; the latter at least is counted by the kernel per socket (the "drops"
// column of /proc/net/udp and udp6). This sums that column over the sockets open in this process, so a
// service can publish the loss it cannot prevent.
#pragma once

#include <cstdint>

namespace rigrecon::bus {

// Sum of the kernel's drop counters of every UDP socket of this process; -1 if /proc is not readable.
int64_t UdpReceiveDrops();

}  // namespace rigrecon::bus
