// A single background thread that runs solver tasks for the live service (docs/architecture.md §1: ingest must never wait
// for a solve). One task runs at a time; at most one more waits. Posting while one waits replaces the waiting
// one (the newer window supersedes it: in real time a stale window's result is worth less than a fresh one),
// so the queue never grows and a slow solve can only delay results, never ingest.
//
// Results travel back through whatever the task writes (SolveQueue, solve_queue.h); the worker
// only runs tasks. Replay does not use it: there every solve runs inline so two replays are identical.
#pragma once

#include <condition_variable>
#include <functional>
#include <mutex>
#include <string>
#include <thread>

namespace rigrecon::reconstruct {

class SolveWorker {
 public:
  // `nice_increment` > 0: the thread lowers its own scheduling priority by that much (Linux per-thread nice,
  // capped at 19) before its first task, so that a background lane yields the CPU to the latency-critical one; the
  // threads a task's solver starts inherit it.
  explicit SolveWorker(std::string name, int nice_increment = 0);
  ~SolveWorker();  // Stop()
  SolveWorker(const SolveWorker&) = delete;
  SolveWorker& operator=(const SolveWorker&) = delete;

  // Queues `task`. Returns true if it replaced a task that was waiting (that one never runs).
  // After Stop() the task is dropped (returns false).
  bool Post(std::function<void()> task);
  // No task running or waiting.
  bool Idle() const;
  // Blocks until Idle().
  void WaitIdle();
  // Drops a waiting task, lets the running one finish, joins the thread. Idempotent.
  void Stop();

 private:
  void Run();
  std::string name_;
  int nice_increment_;
  mutable std::mutex mu_;
  std::condition_variable cv_;
  std::function<void()> pending_;
  bool running_ = false;
  bool stop_ = false;
  std::thread thread_;
};

}  // namespace rigrecon::reconstruct
