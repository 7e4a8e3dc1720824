// SolveQueue: inline runs work and completion at once; async runs work on the lane's worker and the
// completion only in Poll() on the caller's thread, announces it on the eventfd, lets a newer job supersede a
// waiting one, completes the reference-plane lane first, goes inline after StopAsync, and runs the background
// lanes (reference plane, clock) at a lower priority than the planar one.
#include "reconstruct/solve_queue.h"

#include <poll.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <condition_variable>
#include <mutex>
#include <string>
#include <thread>

#include <gtest/gtest.h>

namespace rigrecon::reconstruct {
namespace {

using Lane = SolveQueue::Lane;

TEST(SolveQueue, InlineRunsBothAtOnce) {
  SolveQueue q(false);
  EXPECT_FALSE(q.async());
  EXPECT_EQ(q.fd(), -1);
  std::string log;
  EXPECT_FALSE(q.Submit(Lane::kPlanar, [&] { log += "w"; }, [&] { log += "c"; }));
  EXPECT_EQ(log, "wc");
  EXPECT_FALSE(q.Busy(Lane::kPlanar));
  q.Poll();
  q.WaitIdle();
  EXPECT_EQ(log, "wc");
}

// Blocks a worker until released.
struct Gate {
  std::mutex mu;
  std::condition_variable cv;
  bool open = false, entered = false;
  void Wait() {
    std::unique_lock<std::mutex> lock(mu);
    entered = true;
    cv.notify_all();
    cv.wait(lock, [this] { return open; });
  }
  void WaitEntered() {
    std::unique_lock<std::mutex> lock(mu);
    cv.wait(lock, [this] { return entered; });
  }
  void Open() {
    std::lock_guard<std::mutex> lock(mu);
    open = true;
    cv.notify_all();
  }
};

TEST(SolveQueue, AsyncCompletesOnPollAndSupersedesWaitingJobs) {
  SolveQueue q(true);
  ASSERT_TRUE(q.async());
  ASSERT_GE(q.fd(), 0);
  const std::thread::id loop = std::this_thread::get_id();
  Gate gate;
  std::atomic<int> worked{0};
  std::vector<std::string> completed;
  bool completions_on_loop = true;
  auto complete = [&](std::string name) {
    return [&, name] {
      completions_on_loop = completions_on_loop && std::this_thread::get_id() == loop;
      completed.push_back(name);
    };
  };
  EXPECT_FALSE(q.Submit(Lane::kPlanar, [&] { gate.Wait(); ++worked; }, complete("p1")));
  gate.WaitEntered();  // p1 is running
  EXPECT_TRUE(q.Busy(Lane::kPlanar));
  EXPECT_FALSE(q.Submit(Lane::kPlanar, [&] { ++worked; }, complete("p2")));  // waits
  EXPECT_TRUE(q.Submit(Lane::kPlanar, [&] { ++worked; }, complete("p3")));   // supersedes p2
  EXPECT_FALSE(q.Submit(Lane::kRefplane, [&] { ++worked; }, complete("r1")));
  q.Poll();
  EXPECT_TRUE(completed.empty() || completed == std::vector<std::string>{"r1"});  // p1 is still running
  gate.Open();
  q.WaitIdle();
  EXPECT_EQ(worked.load(), 3);  // p1, p3, r1; p2 never ran
  ASSERT_EQ(completed.size(), 3u);
  EXPECT_EQ(std::count(completed.begin(), completed.end(), "p2"), 0);
  EXPECT_TRUE(completions_on_loop);
  EXPECT_FALSE(q.Busy(Lane::kPlanar));
}

TEST(SolveQueue, EventFdAnnouncesAndLanesCompleteInOrder) {
  SolveQueue q(true);
  Gate gate;
  std::vector<std::string> completed;
  q.Submit(Lane::kPlanar, [&] { gate.Wait(); }, [&] { completed.push_back("planar"); });
  gate.WaitEntered();
  q.Submit(Lane::kRefplane, [] {}, [&] { completed.push_back("refplane"); });
  pollfd p{q.fd(), POLLIN, 0};
  ASSERT_EQ(poll(&p, 1, 5000), 1);  // the reference-plane job finished
  gate.Open();
  // The planar job finished but its completion has not run: still busy (a due window must not start
  // behind it); WaitIdle then completes both in one Poll.
  EXPECT_TRUE(q.Busy(Lane::kPlanar));
  q.WaitIdle();
  EXPECT_FALSE(q.Busy(Lane::kPlanar));
  EXPECT_EQ(completed, (std::vector<std::string>{"refplane", "planar"}));
  p.revents = 0;
  EXPECT_EQ(poll(&p, 1, 0), 0);  // Poll consumed the announcement
}

TEST(SolveQueue, StopAsyncGoesInline) {
  SolveQueue q(true);
  std::string log;
  q.Submit(Lane::kPlanar, [&] { log += "a"; }, [&] { log += "A"; });
  q.StopAsync(/*finish_waiting=*/true);
  EXPECT_EQ(log, "aA");
  EXPECT_FALSE(q.async());
  q.Submit(Lane::kRefplane, [&] { log += "b"; }, [&] { log += "B"; });
  EXPECT_EQ(log, "aAbB");
}

// reconstruct.live_background_nice: the reference-plane and clock lanes' threads are that much nicer than the
// process, the planar lane's (the windows, the real-time result) is not.
TEST(SolveQueue, BackgroundLanesRunNicer) {
  errno = 0;
  const int process_nice = getpriority(PRIO_PROCESS, 0);
  ASSERT_EQ(errno, 0);
  SolveQueue q(true, 7);
  std::atomic<int> nice[3] = {-100, -100, -100};
  auto own_nice = [] { return getpriority(PRIO_PROCESS, static_cast<id_t>(syscall(SYS_gettid))); };
  q.Submit(Lane::kRefplane, [&] { nice[0] = own_nice(); }, [] {});
  q.Submit(Lane::kPlanar, [&] { nice[1] = own_nice(); }, [] {});
  q.Submit(Lane::kClock, [&] { nice[2] = own_nice(); }, [] {});
  q.WaitIdle();
  EXPECT_EQ(nice[0], std::min(19, process_nice + 7));
  EXPECT_EQ(nice[1], process_nice);
  EXPECT_EQ(nice[2], std::min(19, process_nice + 7));
  SolveQueue same(true, 0);
  std::atomic<int> clock_nice = -100;
  same.Submit(Lane::kClock, [&] { clock_nice = own_nice(); }, [] {});
  same.WaitIdle();
  EXPECT_EQ(clock_nice, process_nice);
}

}  // namespace
}  // namespace rigrecon::reconstruct
