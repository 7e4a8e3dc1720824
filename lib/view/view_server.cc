#include "view/view_server.h"

#include <chrono>
#include <cstring>
#include <vector>

#include <civetweb.h>

#include "common/check.h"
#include "view/view_page.h"

namespace rigrecon::view {

const char* ViewPage() { return kViewPage; }

namespace {
int WsConnect(const mg_connection*, void*) { return 0; }  // 0 = accept
int WsData(mg_connection*, int, char*, size_t, void*) { return 1; }  // the page sends nothing; keep open
}  // namespace

ViewServer::ViewServer(const ViewState* state, const std::string& listen, int push_period_ms)
    : state_(state), push_period_ms_(push_period_ms),
      snapshot_(std::make_shared<const std::string>(state->SnapshotJson())) {
  mg_init_library(0);
  if (!mg_check_feature(16)) throw InputError("libcivetweb was built without WebSocket support");
  const char* options[] = {"listening_ports", listen.c_str(), "num_threads", "4", "enable_keep_alive", "yes",
                           "request_timeout_ms", "10000", nullptr};
  mg_callbacks callbacks;
  std::memset(&callbacks, 0, sizeof(callbacks));
  callbacks.log_message = [](const mg_connection*, const char*) { return 1; };  // ours: no stderr noise
  ctx_ = mg_start(&callbacks, this, options);
  if (ctx_ == nullptr) throw InputError("cannot listen on " + listen + " (address in use or not local?)");
  mg_set_request_handler(ctx_, "/$", &ViewServer::HandlePage, this);
  mg_set_request_handler(ctx_, "/index.html$", &ViewServer::HandlePage, this);
  mg_set_request_handler(ctx_, "/state.json$", &ViewServer::HandleState, this);
  mg_set_websocket_handler(ctx_, "/ws$", &WsConnect, &ViewServer::WsReady, &WsData, &ViewServer::WsClose, this);
  pusher_ = std::thread([this] { PushLoop(); });
}

ViewServer::~ViewServer() {
  stop_ = true;
  if (pusher_.joinable()) pusher_.join();
  if (ctx_) mg_stop(ctx_);
  mg_exit_library();
}

int ViewServer::clients() const {
  std::lock_guard<std::mutex> lock(mu_);
  return static_cast<int>(sockets_.size());
}

int ViewServer::HandlePage(mg_connection* conn, void*) {
  const char* page = ViewPage();
  const std::size_t n = std::strlen(page);
  mg_send_http_ok(conn, "text/html; charset=utf-8", static_cast<long long>(n));
  mg_write(conn, page, n);
  return 200;
}

std::shared_ptr<const std::string> ViewServer::Snapshot() const {
  std::lock_guard<std::mutex> lock(mu_);
  return snapshot_;
}

int ViewServer::HandleState(mg_connection* conn, void* self) {
  const std::shared_ptr<const std::string> json = static_cast<ViewServer*>(self)->Snapshot();
  mg_send_http_ok(conn, "application/json", static_cast<long long>(json->size()));
  mg_write(conn, json->data(), json->size());
  return 200;
}

void ViewServer::WsReady(mg_connection* conn, void* self) {
  auto* s = static_cast<ViewServer*>(self);
  const std::shared_ptr<const std::string> json = s->Snapshot();
  mg_websocket_write(conn, MG_WEBSOCKET_OPCODE_TEXT, json->data(), json->size());
  std::lock_guard<std::mutex> lock(s->mu_);
  s->sockets_.insert(conn);
}

void ViewServer::WsClose(const mg_connection* conn, void* self) {
  auto* s = static_cast<ViewServer*>(self);
  std::lock_guard<std::mutex> lock(s->mu_);
  s->sockets_.erase(const_cast<mg_connection*>(conn));
}

void ViewServer::PushLoop() {
  uint64_t sent = state_->version();
  while (!stop_) {
    std::this_thread::sleep_for(std::chrono::milliseconds(push_period_ms_));
    const uint64_t v = state_->version();
    if (v == sent) continue;
    sent = v;
    auto json = std::make_shared<const std::string>(state_->SnapshotJson());
    std::lock_guard<std::mutex> lock(mu_);
    snapshot_ = json;
    for (mg_connection* c : sockets_) {
      mg_lock_connection(c);  // civetweb: writes from a thread other than the connection's own are locked
      mg_websocket_write(c, MG_WEBSOCKET_OPCODE_TEXT, json->data(), json->size());
      mg_unlock_connection(c);
    }
  }
}

}  // namespace rigrecon::view
