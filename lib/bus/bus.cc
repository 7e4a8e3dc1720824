#include "bus/bus.h"

#include "common/check.h"
#include "common/logging.h"

namespace rigrecon::bus {

Bus::Bus(const std::string& url, DecodeLimits limits) : url_(url), router_(limits) {
  lcm_ = std::make_unique<lcm::LCM>(url);
  if (!lcm_->good()) {
    throw InputError("cannot start LCM with URL '" + url +
                     "' (for udpm: is there a multicast route, e.g. 'ip route add 224.0.0.0/4 dev lo'?)");
  }
}

bool Bus::PublishRaw(const std::string& channel, const void* data, std::size_t size) {
  if (lcm_->publish(channel, data, static_cast<unsigned int>(size)) != 0) {
    return PublishFailed(channel, "lcm publish failed");
  }
  return true;
}

bool Bus::PublishFailed(const std::string& channel, const std::string& why) {
  ++publish_failures_;
  if (publish_failures_ <= 10 || publish_failures_ % 1000 == 0) {
    GetLogger("bus")->warn("publish on {} failed ({} so far): {}", channel, publish_failures_, why);
  }
  return false;
}

int Bus::Drain(int max) {
  int n = 0;
  while (n < max && lcm_->handleTimeout(0) > 0) ++n;
  return n;
}

void Bus::OnMessage(const lcm::ReceiveBuffer* rbuf, const std::string& channel, MessageRouter::Subscription* sub) {
  // Runs inside lcm_handle(): nothing may escape (deliver() catches every handler exception itself).
  try {
    ReceiveInfo info{channel, rbuf->recv_utime, rbuf->data_size};
    sub->deliver(rbuf->data, rbuf->data_size, info);
  } catch (...) {
  }
}

}  // namespace rigrecon::bus
