#include "common/check.h"

#include <cstdio>
#include <cstdlib>

namespace rigrecon::internal {

void CheckFailed(const char* file, int line, const char* condition, const std::string& message) {
  std::fprintf(stderr, "CHECK failed at %s:%d: %s %s\n", file, line, condition, message.c_str());
  std::fflush(stderr);
  std::abort();
}

}  // namespace rigrecon::internal

namespace rigrecon {
namespace {
int g_exit_code = 0;
}
void SetExitCodeOfLastCommand(int code) { g_exit_code = code; }
int ExitCodeOfLastCommand() { return g_exit_code; }
}  // namespace rigrecon
