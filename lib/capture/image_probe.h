// Checks an image file's bytes before any decoder sees them (SECURITY.md "Images"): the size its header
// declares against a cap (decompression bombs, sizes whose allocation overflows), and for baseline JPEG a full
// walk of the stream as libapriltag's decoder (pjpeg) will read it.
//
// Why the walk: pjpeg trusts its input. A bit-flipped run length writes past a 64-coefficient block on the
// stack, an out-of-range table index reads past its tables, a second SOF or a chroma-subsampled first component
// makes it copy past its buffers, and at the end of the data it silently "hallucinates" 1-bits, so a truncated
// file decodes to a plausible image. The walk reads the stream with pjpeg's own rules (bit reader, byte
// stuffing, canonical Huffman tables, restart markers) without the IDCT and accepts the file only if pjpeg's
// decode of it stays inside every buffer, never runs out of data, consumes the entropy-coded data exactly up to
// the end-of-image marker and meets no unassigned Huffman code. That also turns most bit flips of the entropy
// data (which desynchronise the Huffman decoder) into a dropped frame with a reason instead of a wrong image.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

namespace rigrecon::capture {

// Largest image the decoders are given. A grey 25 MP frame is 25 MB; the cap bounds what a hostile file can
// make a daemon allocate (OpenCV decodes colour files at up to 8 bytes a pixel before converting to grey).
struct ImageLimits {
  int max_width = 16384;             // px
  int max_height = 16384;            // px
  int64_t max_pixels = 25'000'000;   // width * height
};

enum class ImageKind {
  kPng,
  kBaselineJpeg,  // SOF0 in one interleaved scan: pjpeg's case, walked and safe for pjpeg when ok
  kOtherJpeg,     // progressive, extended, multi-scan, ...: for libjpeg (OpenCV), size checked only
  kUnknown,       // neither PNG nor JPEG
};

struct ImageProbe {
  bool ok = false;        // false: do not decode; `error` says why
  ImageKind kind = ImageKind::kUnknown;
  int width = 0;          // px, from the header (0 when unknown)
  int height = 0;
  std::string error;      // "" when ok
};

// Never reads outside [data, data + size). Pure function of the bytes; no allocation proportional to the
// declared size. `mjpeg`: a webcam frame, whose Huffman tables may be missing (libjpeg then uses the standard
// ones): such a scan is kOtherJpeg instead of an error.
ImageProbe ProbeImage(const uint8_t* data, std::size_t size, const ImageLimits& limits = {}, bool mjpeg = false);

}  // namespace rigrecon::capture
