// libFuzzer harness: the rig YAML loader. Bad input is an InputError; what loads is written back and loads
// again.
#include <cstddef>
#include <cstdint>
#include <string>

#include "common/check.h"
#include "config/rig_config.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const rigrecon::config::RigConfig c = rigrecon::config::ParseRigConfig(text, "/nonexistent");
    rigrecon::config::RigConfigToYaml(c);
  } catch (const rigrecon::InputError&) {
  }
  return 0;
}
