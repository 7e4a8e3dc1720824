#include "subprocess.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include <lcm/eventlog.h>

#include "common/check.h"

extern char** environ;

namespace rigrecon::capture::testing {

std::string BinDir() {
  const char* b = std::getenv("RIGRECON_BINARY_DIR");
  return std::string(b != nullptr ? b : RIGRECON_BINARY_DIR) + "/bin";
}

std::string CaptureBinary() { return BinDir() + "/rigrecon-capture"; }

std::string MakeTempDir(const std::string& tag) {
  std::string pattern = "/tmp/rigrecon-" + tag + "-XXXXXX";
  RIGRECON_CHECK(::mkdtemp(pattern.data()) != nullptr) << std::strerror(errno);
  return pattern;
}

Child Spawn(const std::vector<std::string>& argv, const std::map<std::string, std::string>& env,
            const std::string& stdout_path, const std::string& stderr_path) {
  std::map<std::string, std::string> merged;
  for (char** e = environ; *e != nullptr; ++e) {
    const std::string kv = *e;
    const auto eq = kv.find('=');
    if (eq != std::string::npos) merged[kv.substr(0, eq)] = kv.substr(eq + 1);
  }
  for (const auto& [k, v] : env) merged[k] = v;
  std::vector<std::string> env_strings;
  for (const auto& [k, v] : merged) env_strings.push_back(k + "=" + v);
  std::vector<char*> envp, args;
  for (auto& s : env_strings) envp.push_back(s.data());
  envp.push_back(nullptr);
  std::vector<std::string> argv_copy = argv;
  for (auto& s : argv_copy) args.push_back(s.data());
  args.push_back(nullptr);
  const pid_t pid = ::fork();
  RIGRECON_CHECK(pid >= 0);
  if (pid == 0) {
    const int out = ::open(stdout_path.empty() ? "/dev/null" : stdout_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int err = ::open(stderr_path.empty() ? "/dev/null" : stderr_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(out, 1);
    ::dup2(err, 2);
    ::execve(args[0], args.data(), envp.data());
    _exit(127);
  }
  return {pid, stderr_path};
}

std::optional<int> WaitExit(pid_t pid, double timeout_s) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  for (;;) {
    int status = 0;
    const pid_t r = ::waitpid(pid, &status, WNOHANG);
    if (r == pid) {
      if (WIFEXITED(status)) return WEXITSTATUS(status);
      if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
    }
    if (std::chrono::steady_clock::now() > deadline) return std::nullopt;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
}

int RunToExit(const std::vector<std::string>& argv, const std::map<std::string, std::string>& env,
              double timeout_s, const std::string& stdout_path, const std::string& stderr_path) {
  const Child c = Spawn(argv, env, stdout_path, stderr_path);
  auto code = WaitExit(c.pid, timeout_s);
  if (!code) {
    ::kill(c.pid, SIGKILL);
    WaitExit(c.pid, 5);
    return -1;
  }
  return *code;
}

std::string ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream os;
  os << in.rdbuf();
  return os.str();
}

std::vector<nlohmann::json> ReadJsonLines(const std::string& path) {
  std::vector<nlohmann::json> out;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    auto j = nlohmann::json::parse(line, nullptr, false);
    if (j.is_discarded()) break;  // a line being written
    out.push_back(std::move(j));
  }
  return out;
}

bool WaitFor(double timeout_s, const std::function<bool()>& predicate) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (std::chrono::steady_clock::now() < deadline) {
    if (predicate()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return predicate();
}

std::vector<LoggedMessage> ReadLcmLog(const std::string& path) {
  std::vector<LoggedMessage> out;
  lcm_eventlog_t* log = lcm_eventlog_create(path.c_str(), "r");
  if (log == nullptr) return out;
  while (lcm_eventlog_event_t* e = lcm_eventlog_read_next_event(log)) {
    LoggedMessage m;
    m.channel.assign(e->channel, e->channellen);
    const auto* d = static_cast<const uint8_t*>(e->data);
    m.data.assign(d, d + e->datalen);
    m.timestamp = e->timestamp;
    out.push_back(std::move(m));
    lcm_eventlog_free_event(e);
  }
  lcm_eventlog_destroy(log);
  return out;
}

}  // namespace rigrecon::capture::testing
