#include "reconstruct/solve_queue.h"

#include <sys/eventfd.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <cstring>
#include <string>

#include "common/check.h"

namespace rigrecon::reconstruct {

SolveQueue::SolveQueue(bool async, int background_nice) : async_(async) {
  if (!async_) return;
  fd_ = eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK);
  if (fd_ < 0) throw InputError(std::string("reconstruct: eventfd: ") + std::strerror(errno));
  workers_[static_cast<int>(Lane::kRefplane)] = std::make_unique<SolveWorker>("rr-refplane", background_nice);
  workers_[static_cast<int>(Lane::kPlanar)] = std::make_unique<SolveWorker>("rr-planar");
  workers_[static_cast<int>(Lane::kClock)] = std::make_unique<SolveWorker>("rr-clock", background_nice);
}

SolveQueue::~SolveQueue() {
  for (auto& w : workers_) {
    if (w) w->Stop();
  }
  if (fd_ >= 0) close(fd_);
}

bool SolveQueue::Submit(Lane lane, std::function<void()> work, std::function<void()> complete) {
  if (!async_) {
    work();
    complete();
    return false;
  }
  const auto l = static_cast<std::size_t>(lane);
  return workers_[l]->Post([this, l, work = std::move(work), complete = std::move(complete)]() mutable {
    work();
    {
      std::lock_guard<std::mutex> lock(mu_);
      done_[l].push_back(std::move(complete));
    }
    const uint64_t one = 1;
    [[maybe_unused]] const ssize_t n = write(fd_, &one, sizeof one);
  });
}

bool SolveQueue::Busy(Lane lane) const {
  if (!async_) return false;
  const auto l = static_cast<std::size_t>(lane);
  if (!workers_[l]->Idle()) return true;
  // Idle: a job that finished has already queued its completion (inside the worker's task), so this sees it.
  std::lock_guard<std::mutex> lock(mu_);
  return !done_[l].empty();
}

void SolveQueue::Poll() {
  if (fd_ < 0) return;
  uint64_t count = 0;
  [[maybe_unused]] const ssize_t n = read(fd_, &count, sizeof count);  // non-blocking: resets the counter
  std::array<std::vector<std::function<void()>>, kNumLanes> done;
  {
    std::lock_guard<std::mutex> lock(mu_);
    for (std::size_t l = 0; l < done.size(); ++l) done[l].swap(done_[l]);
  }
  for (auto& lane : done) {
    for (auto& complete : lane) complete();
  }
}

void SolveQueue::WaitIdle() {
  if (!async_) return;
  // A completion may submit another job (the service starts a reference-plane solve when a window completes):
  // idle means idle after the completions ran.
  bool busy = true;
  while (busy) {
    for (auto& w : workers_) w->WaitIdle();
    Poll();
    busy = false;
    for (auto& w : workers_) busy = busy || !w->Idle();
  }
}

void SolveQueue::StopAsync(bool finish_waiting) {
  if (!async_) return;
  if (finish_waiting) {
    for (auto& w : workers_) w->WaitIdle();
  }
  for (auto& w : workers_) w->Stop();
  async_ = false;  // before the completions: what they submit runs inline instead of going to a stopped worker
  Poll();
}

}  // namespace rigrecon::reconstruct
