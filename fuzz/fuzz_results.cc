// libFuzzer harness: the result readers rigrecon-eval and rigrecon-plot use (rigrecon.planar_result/1,
// rigrecon.refplane_result/1). Bad input must be an InputError, never another exception or a crash.
#include <cstddef>
#include <cstdint>
#include <string>

#include "common/check.h"
#include "planar/planar_result_io.h"
#include "refplane/refplane_result_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const std::string text(reinterpret_cast<const char*>(data) + 1, size - 1);
  try {
    if (data[0] % 2 == 0) {
      rigrecon::planar::ParsePlanarResult(text, "planar");
    } else {
      rigrecon::refplane::ParseRefPlaneResult(text, "refplane");
    }
  } catch (const rigrecon::InputError&) {
  }
  return 0;
}
