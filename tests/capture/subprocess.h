// Running the real rigrecon-capture binary from tests: spawn with extra environment, signal, wait with a
// deadline, and read what it wrote (JSON lines, an LCM log made by the file:// provider).
#pragma once

#include <sys/types.h>

#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace rigrecon::capture::testing {

std::string BinDir();        // $RIGRECON_BINARY_DIR/bin
std::string CaptureBinary(); // BinDir()/rigrecon-capture
std::string MakeTempDir(const std::string& tag);  // fresh folder under /tmp

struct Child {
  pid_t pid = -1;
  std::string stderr_path;
};
// Starts argv[0] with argv, environment = ours + `env`; stdout to stdout_path ("" = /dev/null), stderr to
// stderr_path.
Child Spawn(const std::vector<std::string>& argv, const std::map<std::string, std::string>& env,
            const std::string& stdout_path, const std::string& stderr_path);
// Waits up to timeout_s; returns the exit code (128 + signal if killed), or nullopt on timeout.
std::optional<int> WaitExit(pid_t pid, double timeout_s);
// Runs to completion (kills after timeout_s and returns -1).
int RunToExit(const std::vector<std::string>& argv, const std::map<std::string, std::string>& env,
              double timeout_s, const std::string& stdout_path = "", const std::string& stderr_path = "");

std::string ReadFile(const std::string& path);
std::vector<nlohmann::json> ReadJsonLines(const std::string& path);
// Polls `predicate` every 20 ms for up to timeout_s.
bool WaitFor(double timeout_s, const std::function<bool()>& predicate);

struct LoggedMessage {
  std::string channel;
  std::vector<uint8_t> data;
  int64_t timestamp = 0;
};
std::vector<LoggedMessage> ReadLcmLog(const std::string& path);

}  // namespace rigrecon::capture::testing
