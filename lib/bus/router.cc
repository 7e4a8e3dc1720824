#include "bus/router.h"

namespace rigrecon::bus {

bool MessageRouter::Dispatch(const void* data, std::size_t size, const ReceiveInfo& info) {
  bool accepted = false;
  for (auto& sub : subs_) {
    bool match = false;
    try {
      match = std::regex_match(info.channel, sub->regex);
    } catch (...) {
      match = false;
    }
    if (match) accepted = sub->deliver(data, size, info) || accepted;
  }
  return accepted;
}

bool MessageRouter::Reject(RejectReason reason, const ReceiveInfo& info, const std::string& detail) {
  counters_.Count(reason);
  if (listener_) {
    try {
      listener_(reason, info, detail);
    } catch (...) {
    }
  }
  return false;
}

}  // namespace rigrecon::bus
