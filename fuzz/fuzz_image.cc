// libFuzzer harness: the image decoders of the images backend (PNG through libpng, baseline JPEG through the
// stream walk and libapriltag's pjpeg, other JPEG through libjpeg) with the size caps, then the detector's
// size guard. The cap is small here (1 MP) so that the fuzzer spends its time on structure, not on pixels.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <vector>

#include "capture/image_decode.h"
#include "capture/image_probe.h"
#include "capture/tag_detector.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  const std::vector<uint8_t> bytes(data, data + size);
  const rigrecon::capture::ImageLimits limits{2048, 2048, 1'000'000};
  cv::Mat gray;
  std::string error;
  if (rigrecon::capture::DecodeImageBuffer(bytes, "fuzz", &gray, &error, limits)) {
    if (gray.empty() || gray.type() != CV_8UC1 || gray.cols > limits.max_width || gray.rows > limits.max_height) {
      std::abort();  // a decoded image outside the caps
    }
    static const rigrecon::capture::DetectorOptions options;
    options.CheckImageSize(gray.cols, gray.rows);
  } else if (error.empty()) {
    std::abort();  // a refusal must say why
  }
  return 0;
}
