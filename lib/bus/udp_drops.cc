#include "bus/udp_drops.h"

#include <dirent.h>
#include <unistd.h>

#include <cstdio>
#include <cstring>
#include <fstream>
#include <set>
#include <sstream>
#include <string>

namespace rigrecon::bus {
namespace {

// Inodes of the sockets open in this process ("socket:[12345]" links in /proc/self/fd).
std::set<unsigned long> SocketInodes() {
  std::set<unsigned long> inodes;
  DIR* dir = ::opendir("/proc/self/fd");
  if (dir == nullptr) return inodes;
  while (const dirent* e = ::readdir(dir)) {
    char link[64];
    const std::string path = std::string("/proc/self/fd/") + e->d_name;
    const ssize_t n = ::readlink(path.c_str(), link, sizeof link - 1);
    if (n <= 0) continue;
    link[n] = '\0';
    unsigned long inode = 0;
    if (std::sscanf(link, "socket:[%lu]", &inode) == 1) inodes.insert(inode);
  }
  ::closedir(dir);
  return inodes;
}

}  // namespace

int64_t UdpReceiveDrops() {
  const std::set<unsigned long> mine = SocketInodes();
  int64_t total = 0;
  bool any_table = false;
  for (const char* table : {"/proc/self/net/udp", "/proc/self/net/udp6"}) {
    std::ifstream in(table);
    if (!in) continue;
    any_table = true;
    std::string line;
    std::getline(in, line);  // header
    while (std::getline(in, line)) {
      // sl local rem st tx:rx tr:when retrnsmt uid timeout inode ref pointer drops
      std::istringstream fields(line);
      std::string sl, local, remote, st, queues, timer, retr;
      unsigned long uid = 0, timeout = 0, inode = 0, ref = 0;
      std::string pointer;
      long long drops = 0;
      if (fields >> sl >> local >> remote >> st >> queues >> timer >> retr >> uid >> timeout >> inode >> ref >> pointer >> drops &&
          mine.count(inode) != 0) {
        total += drops;
      }
    }
  }
  return any_table ? total : -1;
}

}  // namespace rigrecon::bus
