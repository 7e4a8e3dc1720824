// Invariant checks (tier 1 of the error policy in STYLE.md): a broken invariant of our own code aborts with
// file, line and a message. Bad user input never reaches a CHECK: it is rejected at the boundary (throw
// rigrecon::InputError) or returned as a status value in the real-time path.
#pragma once

#include <sstream>
#include <stdexcept>
#include <string>

namespace rigrecon {

// Bad configuration or user input, thrown at the boundary (config loading, file parsing, flag parsing) and
// turned into a message and a non-zero exit by main(). Never thrown in the real-time path.
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

namespace internal {
[[noreturn]] void CheckFailed(const char* file, int line, const char* condition, const std::string& message);

class CheckMessage {
 public:
  CheckMessage(const char* file, int line, const char* condition) : file_(file), line_(line), condition_(condition) {}
  [[noreturn]] ~CheckMessage() noexcept(false) { CheckFailed(file_, line_, condition_, stream_.str()); }
  std::ostream& stream() { return stream_; }

 private:
  const char* file_;
  int line_;
  const char* condition_;
  std::ostringstream stream_;
};
}  // namespace internal

}  // namespace rigrecon

// RIGRECON_CHECK(cond) << "optional context";
#define RIGRECON_CHECK(condition) \
  if (__builtin_expect(!!(condition), 1)) { \
  } else \
    ::rigrecon::internal::CheckMessage(__FILE__, __LINE__, #condition).stream()

#define RIGRECON_CHECK_EQ(a, b) RIGRECON_CHECK((a) == (b)) << #a " = " << (a) << ", " #b " = " << (b) << ". "
#define RIGRECON_CHECK_LE(a, b) RIGRECON_CHECK((a) <= (b)) << #a " = " << (a) << ", " #b " = " << (b) << ". "
#define RIGRECON_CHECK_LT(a, b) RIGRECON_CHECK((a) < (b)) << #a " = " << (a) << ", " #b " = " << (b) << ". "
#define RIGRECON_CHECK_GE(a, b) RIGRECON_CHECK((a) >= (b)) << #a " = " << (a) << ", " #b " = " << (b) << ". "

namespace rigrecon {
// Subcommand callbacks (CLI11) report their exit status here; main() returns it. 0 = success,
// 1 = the command ran but its result failed a check it was asked to make (e.g. a solver status not OK).
void SetExitCodeOfLastCommand(int code);
int ExitCodeOfLastCommand();
}  // namespace rigrecon
