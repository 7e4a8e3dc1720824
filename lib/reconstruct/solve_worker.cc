#include "reconstruct/solve_worker.h"

#include <pthread.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

#include <exception>

#include "common/logging.h"

namespace rigrecon::reconstruct {

SolveWorker::SolveWorker(std::string name, int nice_increment)
    : name_(std::move(name)), nice_increment_(nice_increment), thread_([this] { Run(); }) {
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
  if (nice_increment_ > 0) {  // PRIO_PROCESS with a thread id sets that thread's nice alone (Linux, setpriority(2))
    const auto tid = static_cast<id_t>(syscall(SYS_gettid));
    errno = 0;
    const int now = getpriority(PRIO_PROCESS, tid);
    if ((now == -1 && errno != 0) || setpriority(PRIO_PROCESS, tid, std::min(19, now + nice_increment_)) != 0) {
      GetLogger("reconstruct")->warn("{}: cannot lower the thread's priority: {}", name_, std::strerror(errno));
    }
  }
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
