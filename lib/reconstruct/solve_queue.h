// The asynchronous solve queue of the reconstruction service (docs/architecture.md §1, stage 4): where a
// window's solve runs and how its result comes back to the event loop.
//
// Three lanes (planar, reference plane, clock offsets), each one SolveWorker thread (solve_worker.h: one job running, at most
// one waiting, a newer job supersedes a waiting one). A job is `work` (runs on the lane's worker; touches only
// the job's own data and its solver) and `complete` (runs on the loop thread, in Poll(): merging, publishing).
// Finished jobs are announced on an eventfd that the loop polls next to the bus (fd()). Inline mode (replay,
// tests, and everything after StopAsync): Submit runs work and complete at once, so results are deterministic.
#pragma once

#include <array>
#include <functional>
#include <memory>
#include <mutex>
#include <vector>

#include "reconstruct/solve_worker.h"

namespace rigrecon::reconstruct {

class SolveQueue {
 public:
  // Poll() completes the lanes in this order.
  enum class Lane { kRefplane = 0, kPlanar = 1, kClock = 2 };  // kClock: clock offsets (clock_estimator.h)
  static constexpr std::size_t kNumLanes = 3;

  // async: starts the workers (one per lane) and the eventfd (throws InputError if the eventfd cannot be made).
  // background_nice: nice increment of the reference-plane and clock lanes (solve_worker.h); the planar lane, whose
  // windows are the real-time result, keeps the process's priority.
  explicit SolveQueue(bool async, int background_nice = 0);
  ~SolveQueue();  // stops the workers; completions not yet polled are dropped
  SolveQueue(const SolveQueue&) = delete;
  SolveQueue& operator=(const SolveQueue&) = delete;

  // Returns true if the job superseded a waiting job of the lane (whose work and complete never run).
  bool Submit(Lane lane, std::function<void()> work, std::function<void()> complete);
  // Async: a job of the lane is running or waiting, or finished with its completion not yet run (Poll). Inline:
  // false.
  bool Busy(Lane lane) const;
  // Runs the completions of the jobs finished so far (loop thread). No-op when nothing finished.
  void Poll();
  // Async: blocks until every lane is idle, then Poll(), until no completion submitted more work. Inline: no-op.
  void WaitIdle();
  // Async -> inline: if `finish_waiting`, lets waiting jobs run first; then stops the workers (a job still
  // waiting is dropped, a running one finishes), polls, and from then on every Submit runs inline.
  void StopAsync(bool finish_waiting);

  bool async() const { return async_; }
  int fd() const { return fd_; }  // readable when a job finished (async); -1 inline from the start

 private:
  bool async_;
  int fd_ = -1;
  mutable std::mutex mu_;
  std::array<std::vector<std::function<void()>>, kNumLanes> done_;  // per lane, filled by the workers
  std::array<std::unique_ptr<SolveWorker>, kNumLanes> workers_;     // last: stopped before the rest goes
};

}  // namespace rigrecon::reconstruct
