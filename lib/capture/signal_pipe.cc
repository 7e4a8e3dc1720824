#include "capture/signal_pipe.h"

#include <fcntl.h>
#include <signal.h>
#include <unistd.h>

#include <cerrno>

#include "common/check.h"

namespace rigrecon::capture {
namespace {
int g_pipe[2] = {-1, -1};

void OnSignal(int signo) {
  const int saved = errno;
  const unsigned char byte = static_cast<unsigned char>(signo);
  [[maybe_unused]] const ssize_t n = ::write(g_pipe[1], &byte, 1);
  errno = saved;
}
}  // namespace

int SignalPipe::Install(std::initializer_list<int> signals) {
  if (g_pipe[0] < 0) {
    RIGRECON_CHECK(::pipe2(g_pipe, O_NONBLOCK | O_CLOEXEC) == 0) << "pipe2 failed";
  }
  for (int signo : signals) {
    struct sigaction sa {};
    sa.sa_handler = OnSignal;
    sigemptyset(&sa.sa_mask);
    sa.sa_flags = SA_RESTART;
    RIGRECON_CHECK(::sigaction(signo, &sa, nullptr) == 0) << "sigaction " << signo;
  }
  return g_pipe[0];
}

int SignalPipe::ReadPending(int fd) {
  unsigned char byte = 0;
  const ssize_t n = ::read(fd, &byte, 1);
  return n == 1 ? byte : 0;
}

}  // namespace rigrecon::capture
