// Typed publish/subscribe over lcm::LCM with validation before decode (docs/architecture.md §5).
//
//   rigrecon::bus::Bus bus("udpm://239.255.76.67:7667?ttl=1");          // throws InputError if LCM cannot start
//   bus.Subscribe<rigrecon::tag_frame_t>(names.TagsPattern(), handler, validator);
//   bus.Publish(names.Tags("cam0"), frame);                              // false on failure, never throws
//   poll() on bus.Fileno(), then bus.HandleTimeout(0) to drain.
//
// Everything received goes through MessageRouter: SafeDecode (structural caps, no allocation bombs), the
// optional semantic validator, then the handler; exceptions never escape into LCM's callback.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <lcm/lcm-cpp.hpp>

#include "bus/channels.h"
#include "bus/router.h"

namespace rigrecon::bus {

class Bus {
 public:
  explicit Bus(const std::string& url, DecodeLimits limits = {});
  Bus(const Bus&) = delete;
  Bus& operator=(const Bus&) = delete;

  // Encodes and publishes; false (and a counted failure) if encoding or sending failed. Never throws.
  template <class T>
  bool Publish(const std::string& channel, const T& msg) {
    try {
      const int size = msg.getEncodedSize();
      if (size <= 0) return PublishFailed(channel, "encoded size " + std::to_string(size));
      buffer_.resize(static_cast<std::size_t>(size));
      if (msg.encode(buffer_.data(), 0, size) != size) return PublishFailed(channel, "encode failed");
      return PublishRaw(channel, buffer_.data(), buffer_.size());
    } catch (const std::exception& e) {
      return PublishFailed(channel, e.what());
    }
  }
  bool PublishRaw(const std::string& channel, const void* data, std::size_t size);

  template <class T>
  void Subscribe(const std::string& channel_regex, Handler<T> handler, Validator<T> validator = {},
                 int queue_capacity = 100) {
    MessageRouter::Subscription* sub = router_.Add<T>(channel_regex, std::move(handler), std::move(validator));
    lcm::Subscription* s = lcm_->subscribeFunction(channel_regex, &Bus::OnMessage, sub);
    if (s != nullptr) s->setQueueCapacity(queue_capacity);
  }

  int Fileno() { return lcm_->getFileno(); }
  // Handles at most one message (waiting up to timeout_ms); >0 handled, 0 timeout, <0 error.
  int HandleTimeout(int timeout_ms) { return lcm_->handleTimeout(timeout_ms); }
  // Handles every message already waiting, at most `max` of them; returns how many.
  int Drain(int max = 1000);

  MessageRouter& router() { return router_; }
  const RejectCounters& counters() const { return router_.counters(); }
  int64_t publish_failures() const { return publish_failures_; }
  lcm::LCM& lcm() { return *lcm_; }
  const std::string& url() const { return url_; }

 private:
  static void OnMessage(const lcm::ReceiveBuffer* rbuf, const std::string& channel, MessageRouter::Subscription* sub);
  bool PublishFailed(const std::string& channel, const std::string& why);

  std::string url_;
  std::unique_ptr<lcm::LCM> lcm_;
  MessageRouter router_;
  std::vector<uint8_t> buffer_;
  int64_t publish_failures_ = 0;
};

}  // namespace rigrecon::bus
