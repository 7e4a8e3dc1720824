// UdpReceiveDrops (issue 14 item 10): datagrams lost to a full receive buffer are counted. Loopback only.
#include "bus/udp_drops.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <gtest/gtest.h>

namespace rigrecon::bus {
namespace {

TEST(UdpDrops, AFullReceiveBufferIsCounted) {
  const int64_t before = UdpReceiveDrops();
  ASSERT_GE(before, 0) << "/proc/self/net/udp not readable";
  const int rx = ::socket(AF_INET, SOCK_DGRAM, 0);
  const int tx = ::socket(AF_INET, SOCK_DGRAM, 0);
  ASSERT_GE(rx, 0);
  ASSERT_GE(tx, 0);
  int small = 4096;
  ::setsockopt(rx, SOL_SOCKET, SO_RCVBUF, &small, sizeof small);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ASSERT_EQ(::bind(rx, reinterpret_cast<sockaddr*>(&addr), sizeof addr), 0);
  socklen_t len = sizeof addr;
  ASSERT_EQ(::getsockname(rx, reinterpret_cast<sockaddr*>(&addr), &len), 0);
  char payload[1000] = {};
  for (int i = 0; i < 200; ++i) {
    ::sendto(tx, payload, sizeof payload, 0, reinterpret_cast<sockaddr*>(&addr), sizeof addr);
  }
  EXPECT_GT(UdpReceiveDrops(), before);  // nobody read: most of the 200 were dropped
  ::close(rx);
  ::close(tx);
}

}  // namespace
}  // namespace rigrecon::bus
