// Typed, validated message delivery shared by the live bus (LCM callbacks) and in-process log replay.
// Each subscription: channel regex (whole-name match, as LCM) -> SafeDecode<T> (structural checks before any
// allocation) -> optional semantic validator -> handler. Every rejection is counted by reason; an exception
// thrown by a handler or validator is caught, logged and counted (it never escapes into LCM).
#pragma once

#include <functional>
#include <memory>
#include <regex>
#include <string>
#include <vector>

#include "bus/reject_reason.h"
#include "bus/safe_decode.h"

namespace rigrecon::bus {

struct ReceiveInfo {
  std::string channel;
  int64_t recv_utime = 0;  // µs: LCM receive time (wall clock; in replay the log's event time)
  std::size_t size = 0;    // datagram bytes
};

template <class T>
using Handler = std::function<void(const T&, const ReceiveInfo&)>;
// Returns kNone to accept; anything else rejects (and is counted).
template <class T>
using Validator = std::function<RejectReason(const T&, const ReceiveInfo&)>;

class MessageRouter {
 public:
  explicit MessageRouter(DecodeLimits limits = {}) : limits_(limits) {}

  struct Subscription {
    std::string pattern;
    std::regex regex;
    std::function<bool(const void*, std::size_t, const ReceiveInfo&)> deliver;  // true = accepted
  };

  template <class T>
  Subscription* Add(const std::string& channel_regex, Handler<T> handler, Validator<T> validator = {}) {
    auto sub = std::make_unique<Subscription>();
    sub->pattern = channel_regex;
    sub->regex = std::regex(channel_regex);
    sub->deliver = [this, handler = std::move(handler), validator = std::move(validator)](
                       const void* data, std::size_t size, const ReceiveInfo& info) {
      T msg;
      const WireCheck check = SafeDecode(data, size, limits_, &msg);
      if (!check.ok()) return Reject(check.reason, info, check.detail);
      try {
        if (validator) {
          const RejectReason r = validator(msg, info);
          if (r != RejectReason::kNone) return Reject(r, info, "");
        }
        handler(msg, info);
      } catch (const std::exception& e) {
        return Reject(RejectReason::kHandlerError, info, e.what());
      } catch (...) {
        return Reject(RejectReason::kHandlerError, info, "unknown exception");
      }
      counters_.CountAccepted();
      return true;
    };
    subs_.push_back(std::move(sub));
    return subs_.back().get();
  }

  // Delivers one datagram to every subscription whose regex matches `info.channel` (in-process replay).
  // Returns true if at least one accepted it. Never throws.
  bool Dispatch(const void* data, std::size_t size, const ReceiveInfo& info);

  const RejectCounters& counters() const { return counters_; }
  RejectCounters& counters() { return counters_; }
  const DecodeLimits& limits() const { return limits_; }
  // Called on every rejection (after counting), e.g. to log at a limited rate. Must not throw.
  void SetRejectListener(std::function<void(RejectReason, const ReceiveInfo&, const std::string&)> listener) {
    listener_ = std::move(listener);
  }

 private:
  bool Reject(RejectReason reason, const ReceiveInfo& info, const std::string& detail);

  DecodeLimits limits_;
  RejectCounters counters_;
  std::vector<std::unique_ptr<Subscription>> subs_;
  std::function<void(RejectReason, const ReceiveInfo&, const std::string&)> listener_;
};

}  // namespace rigrecon::bus
