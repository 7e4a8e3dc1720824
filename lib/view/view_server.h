// rigrecon-view's web server (civetweb, Debian's libcivetweb-dev: one small C library for HTTP and WebSocket,
// threads of its own, no further dependency): "/" the page, "/state.json" the current ViewState, and the
// WebSocket "/ws" that pushes the state whenever it changed (at most every push_period_ms). The state is
// serialised only on the pusher thread (our own, with a normal stack): civetweb's request threads have a small
// fixed stack (libcivetweb's compile-time USE_STACK_SIZE), too small for the JSON snapshot under ASan; they
// copy the newest snapshot, which is at most push_period_ms old. Binds only where
// told (`listen`, e.g. "127.0.0.1:8088"); it serves no files from disk.
#pragma once

#include <atomic>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <thread>

#include "view/view_state.h"

struct mg_context;
struct mg_connection;

namespace rigrecon::view {

class ViewServer {
 public:
  // Throws InputError when the address cannot be bound.
  ViewServer(const ViewState* state, const std::string& listen, int push_period_ms = 200);
  ~ViewServer();
  ViewServer(const ViewServer&) = delete;
  ViewServer& operator=(const ViewServer&) = delete;

  int clients() const;  // open WebSocket connections

 private:
  static int HandlePage(mg_connection* conn, void* self);
  static int HandleState(mg_connection* conn, void* self);
  static void WsReady(mg_connection* conn, void* self);
  static void WsClose(const mg_connection* conn, void* self);
  void PushLoop();
  std::shared_ptr<const std::string> Snapshot() const;

  const ViewState* state_;
  int push_period_ms_;
  mg_context* ctx_ = nullptr;
  mutable std::mutex mu_;
  std::set<mg_connection*> sockets_;
  std::shared_ptr<const std::string> snapshot_;  // guarded by mu_
  std::atomic<bool> stop_{false};
  std::thread pusher_;
};

// The page (lib/view/web/index.html, compiled in).
const char* ViewPage();

}  // namespace rigrecon::view
