#include "reconstruct/solve_worker.h"

#include <pthread.h>

#include <exception>

#include "common/logging.h"

namespace rigrecon::reconstruct {

SolveWorker::SolveWorker(std::string name) : name_(std::move(name)), thread_([this] { Run(); }) {
  pthread_setname_np(thread_.native_handle(), name_.substr(0, 15).c_str());
}

SolveWorker::~SolveWorker() { Stop(); }

bool SolveWorker::Post(std::function<void()> task) {
  std::lock_guard<std::mutex> lock(mu_);
  if (stop_) return false;
  const bool replaced = static_cast<bool>(pending_);
  pending_ = std::move(task);
  cv_.notify_all();
  return replaced;
}

bool SolveWorker::Idle() const {
  std::lock_guard<std::mutex> lock(mu_);
  return !running_ && !pending_;
}

void SolveWorker::WaitIdle() {
  std::unique_lock<std::mutex> lock(mu_);
  cv_.wait(lock, [this] { return (!running_ && !pending_) || (stop_ && !running_); });
}

void SolveWorker::Stop() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    stop_ = true;
    pending_ = nullptr;
    cv_.notify_all();
  }
  if (thread_.joinable()) thread_.join();
}

void SolveWorker::Run() {
  std::unique_lock<std::mutex> lock(mu_);
  while (true) {
    cv_.wait(lock, [this] { return stop_ || static_cast<bool>(pending_); });
    if (stop_) break;
    std::function<void()> task = std::move(pending_);
    pending_ = nullptr;
    running_ = true;
    lock.unlock();
    try {
      task();
    } catch (const std::exception& e) {  // the solvers return statuses; this is a last line of defence
      GetLogger("reconstruct")->error("{}: solver task threw: {}", name_, e.what());
    } catch (...) {
      GetLogger("reconstruct")->error("{}: solver task threw a non-standard exception", name_);
    }
    lock.lock();
    running_ = false;
    cv_.notify_all();
  }
  running_ = false;
  cv_.notify_all();
}

}  // namespace rigrecon::reconstruct
