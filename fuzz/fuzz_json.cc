// libFuzzer harness: the JSON readers of lib/io (observations, ground truth). Bad input must be an
// InputError, never another exception or a crash; what parses must be written back without throwing.
#include <cstddef>
#include <cstdint>
#include <string>

#include "common/check.h"
#include "io/groundtruth.h"
#include "io/observations.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const std::string text(reinterpret_cast<const char*>(data) + 1, size - 1);
  try {
    if (data[0] % 2 == 0) {
      rigrecon::io::ObservationsToJson(rigrecon::io::ParseObservations(text));
    } else {
      rigrecon::io::GroundTruthToJson(rigrecon::io::ParseGroundTruth(text, "gt"));
    }
  } catch (const rigrecon::InputError&) {
  }
  return 0;
}
