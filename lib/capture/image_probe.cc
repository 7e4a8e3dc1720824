#include "capture/image_probe.h"

#include <algorithm>
#include <array>
#include <cstring>
#include <vector>

namespace rigrecon::capture {
namespace {

std::string SizeError(int width, int height, const ImageLimits& limits) {
  if (width <= 0 || height <= 0) {
    return "header declares an empty image (" + std::to_string(width) + "x" + std::to_string(height) + ")";
  }
  if (width > limits.max_width || height > limits.max_height ||
      static_cast<int64_t>(width) * height > limits.max_pixels) {
    return "header declares " + std::to_string(width) + "x" + std::to_string(height) + " px, more than the cap " +
           std::to_string(limits.max_width) + "x" + std::to_string(limits.max_height) + " / " +
           std::to_string(limits.max_pixels) + " px (not decoded)";
  }
  return "";
}

uint32_t BigEndian32(const uint8_t* p) {
  return (uint32_t{p[0]} << 24) | (uint32_t{p[1]} << 16) | (uint32_t{p[2]} << 8) | uint32_t{p[3]};
}

ImageProbe ProbePng(const uint8_t* data, std::size_t size, const ImageLimits& limits) {
  ImageProbe r;
  r.kind = ImageKind::kPng;
  // Signature (8), then the first chunk must be IHDR: length 13, "IHDR", width, height (big-endian).
  if (size < 24 || BigEndian32(data + 8) != 13 || std::memcmp(data + 12, "IHDR", 4) != 0) {
    r.error = "PNG without an IHDR header";
    return r;
  }
  const uint32_t w = BigEndian32(data + 16), h = BigEndian32(data + 20);
  r.width = w > 0x7fffffffu ? -1 : static_cast<int>(w);
  r.height = h > 0x7fffffffu ? -1 : static_cast<int>(h);
  r.error = SizeError(r.width, r.height, limits);
  if (!r.error.empty()) r.error = "PNG " + r.error;
  r.ok = r.error.empty();
  return r;
}

// pjpeg's bit reader (common/pjpeg.c), bit for bit: 0xFF 0x00 is a stuffed 0xFF, any other 0xFF is data, and
// reading past the end yields 1-bits (recorded here as `ran_out`).
struct BitReader {
  const uint8_t* in = nullptr;
  uint32_t inpos = 0;
  uint32_t inlen = 0;
  uint32_t bits = 0;
  int nbits_avail = 0;
  bool ran_out = false;

  void Ensure(int nbits) {
    while (nbits_avail < nbits) {
      if (inpos >= inlen) {
        ran_out = true;
        bits = (bits << 8) | 0xff;
        nbits_avail += 8;
        continue;
      }
      uint8_t next = in[inpos++];
      if (next == 0xff && inpos < inlen && in[inpos] == 0x00) ++inpos;
      bits = (bits << 8) | next;
      nbits_avail += 8;
    }
  }
  uint32_t Peek(int nbits) {
    Ensure(nbits);
    return (bits >> (nbits_avail - nbits)) & ((1u << nbits) - 1);
  }
  uint32_t Consume(int nbits) {
    const uint32_t v = Peek(nbits);
    nbits_avail -= nbits;
    return v;
  }
  bool HasMore() const { return nbits_avail > 0 || inpos < inlen; }
  void DiscardToByteBoundary() { nbits_avail -= nbits_avail & 7; }
};

struct HuffEntry {
  uint8_t nbits = 0;  // 0: no code starts with these 16 bits
  uint8_t code = 0;
};

struct Component {
  int id = 0, scalex = 0, scaley = 0, tq = 0, tda = 0;
};

class JpegWalker {
 public:
  JpegWalker(const uint8_t* data, std::size_t size, const ImageLimits& limits, bool mjpeg)
      : limits_(limits), mjpeg_(mjpeg) {
    bd_.in = data;
    bd_.inlen = static_cast<uint32_t>(size);
  }

  ImageProbe Run() {
    ImageProbe r;
    r.kind = ImageKind::kBaselineJpeg;
    std::string error = Walk(&r);
    // Whatever went wrong after the reader ran out of data (e.g. the hallucinated 1-bits are no Huffman
    // code), the file is truncated.
    if (bd_.ran_out) error = "truncated JPEG (the data ends before the image does)";
    r.width = width_;
    r.height = height_;
    if (!error.empty()) {
      r.error = error;
      return r;
    }
    r.ok = true;
    return r;
  }

 private:
  // Returns "" when the stream is what pjpeg decodes safely; sets r->kind to kOtherJpeg (ok if the size fits)
  // for JPEG kinds pjpeg does not read.
  std::string Walk(ImageProbe* r) {
    while (bd_.HasMore()) {
      bd_.DiscardToByteBoundary();
      int skipped = 0;
      while (bd_.Consume(8) != 0xff) {
        if (bd_.ran_out) return "truncated JPEG (no end-of-image marker)";
        ++skipped;
      }
      if (skipped > 0) {
        return "corrupt JPEG: " + std::to_string(skipped) + " stray bytes before a marker" +
               (scan_done_ ? " (the entropy-coded data does not match the image size)" : "");
      }
      const uint32_t marker = bd_.Consume(8);
      if (bd_.ran_out) return "truncated JPEG (no end-of-image marker)";
      if (scan_done_ && marker != 0xd9) return "corrupt JPEG: marker after the scan that is not end-of-image";
      if (marker == 0xd8) continue;  // SOI
      if (marker == 0xd9) {          // EOI
        if (!scan_done_) return "corrupt JPEG: end-of-image before any image data";
        return "";
      }
      std::string error;
      if ((marker >= 0xe0 && marker <= 0xef) || marker == 0xfe) {
        error = Skip();
      } else if (marker == 0xdb) {
        error = Dqt();
      } else if (marker == 0xc4) {
        error = Dht();
      } else if (marker == 0xdd) {
        error = Dri();
      } else if (marker == 0xc0) {
        error = Sof0();
      } else if (marker >= 0xc1 && marker <= 0xcf && marker != 0xc4 && marker != 0xcc) {
        return OtherSof(r);
      } else if (marker == 0xda) {
        error = Sos(r);
        if (error.empty() && r->kind == ImageKind::kOtherJpeg) return "";
      } else {
        char hex[8];
        std::snprintf(hex, sizeof hex, "%02x", marker);
        return std::string("corrupt JPEG: unexpected marker 0x") + hex;
      }
      if (!error.empty()) return error;
      if (bd_.ran_out) return "truncated JPEG (a segment runs past the end of the file)";
    }
    return "truncated JPEG (no end-of-image marker)";
  }

  std::string Skip() {
    const uint32_t length = bd_.Consume(16);
    if (length < 2 || bd_.nbits_avail != 0 || bd_.inpos + (length - 2) > bd_.inlen) {
      return "corrupt JPEG: a segment's length runs past the end of the file";
    }
    bd_.inpos += length - 2;
    return "";
  }

  std::string Dqt() {
    const int length = static_cast<int>(bd_.Consume(16));
    if (length < 2 || (length - 2) % 65 != 0) return "corrupt JPEG: bad quantisation table length";
    for (int offset = 0; offset < length - 2; offset += 65) {
      const uint32_t pqtq = bd_.Consume(8);
      if ((pqtq & 0xf0) != 0 || (pqtq & 0x0f) >= 4) return "corrupt JPEG: bad quantisation table";
      for (int i = 0; i < 64; ++i) qtab_[pqtq & 3][static_cast<std::size_t>(i)] = static_cast<uint8_t>(bd_.Consume(8));
    }
    return "";
  }

  std::string Dht() {
    const int length = static_cast<int>(bd_.Consume(16));
    if (length < 2) return "corrupt JPEG: bad Huffman table length";
    int remaining = length - 2;
    while (remaining > 0) {
      const uint32_t tcth = bd_.Consume(8);
      --remaining;
      const uint32_t tc = tcth >> 4, th = tcth & 0x0f;
      if (tc >= 2 || th >= 2) return "corrupt JPEG: bad Huffman table class or index";
      const std::size_t htidx = tc * 2 + th;
      std::array<int, 17> counts{};
      for (int nbits = 1; nbits <= 16; ++nbits) {
        counts[static_cast<std::size_t>(nbits)] = static_cast<int>(bd_.Consume(8));
        remaining -= counts[static_cast<std::size_t>(nbits)];
      }
      remaining -= 16;
      if (remaining < 0) return "corrupt JPEG: Huffman table longer than its segment";
      // Canonical code assignment, as pjpeg fills its 16-bit lookup table (entries past the new codes keep
      // what an earlier table put there, as in pjpeg).
      uint32_t code_pos = 0;
      std::vector<HuffEntry>& table = tables_[htidx];
      if (table.empty()) table.resize(65536);  // on first use: most probes never get here
      for (int nbits = 1; nbits <= 16; ++nbits) {
        const uint32_t ncodes = 1u << (16 - nbits);
        for (int v = 0; v < counts[static_cast<std::size_t>(nbits)]; ++v) {
          const auto code = static_cast<uint8_t>(bd_.Consume(8));
          if (code_pos + ncodes > 0xffff) return "corrupt JPEG: over-full Huffman table";
          std::fill(table.begin() + code_pos, table.begin() + code_pos + ncodes,
                    HuffEntry{static_cast<uint8_t>(nbits), code});
          code_pos += ncodes;
        }
      }
      present_[htidx] = true;
      if (bd_.ran_out) return "";
    }
    return "";
  }

  std::string Dri() {
    if (bd_.Consume(16) != 4) return "corrupt JPEG: bad restart interval segment";
    reset_interval_ = static_cast<int>(bd_.Consume(16));
    return "";
  }

  std::string Sof0() {
    if (sof_seen_) return "corrupt JPEG: a second frame header";
    sof_seen_ = true;
    const uint32_t length = bd_.Consume(16);
    if (bd_.Consume(8) != 8) return "corrupt JPEG: sample precision is not 8 bits";
    height_ = static_cast<int>(bd_.Consume(16));
    width_ = static_cast<int>(bd_.Consume(16));
    const int nf = static_cast<int>(bd_.Consume(8));
    if (nf < 1 || nf > 3) return "corrupt JPEG: " + std::to_string(nf) + " components (1..3)";
    if (length != 8u + 3u * static_cast<uint32_t>(nf)) return "corrupt JPEG: frame header length";
    for (int i = 0; i < nf; ++i) {
      Component c;
      c.id = static_cast<int>(bd_.Consume(8));
      const uint32_t hv = bd_.Consume(8);
      c.scalex = static_cast<int>(hv >> 4);
      c.scaley = static_cast<int>(hv & 0x0f);
      c.tq = static_cast<int>(bd_.Consume(8));
      if (c.scalex < 1 || c.scalex > 4 || c.scaley < 1 || c.scaley > 4) return "corrupt JPEG: sampling factors";
      if (c.tq >= 4) return "corrupt JPEG: quantisation table index";
      for (const auto& other : components_) {
        if (other.id == c.id) return "corrupt JPEG: two components with one id";
      }
      components_.push_back(c);
    }
    // pjpeg copies the grey image out of component 0 at full size: it must not be subsampled.
    for (const auto& c : components_) {
      if (c.scalex > components_[0].scalex || c.scaley > components_[0].scaley) {
        return "unsupported JPEG: the first component is subsampled";
      }
    }
    const std::string size_error = SizeError(width_, height_, limits_);
    return size_error.empty() ? "" : "JPEG " + size_error;
  }

  std::string OtherSof(ImageProbe* r) {
    // Progressive, extended, lossless, arithmetic: libjpeg's case. Only the size is read here.
    if (sof_seen_) return "corrupt JPEG: a second frame header";
    bd_.Consume(16);
    bd_.Consume(8);
    height_ = static_cast<int>(bd_.Consume(16));
    width_ = static_cast<int>(bd_.Consume(16));
    if (bd_.ran_out) return "truncated JPEG (in the frame header)";
    r->kind = ImageKind::kOtherJpeg;
    const std::string size_error = SizeError(width_, height_, limits_);
    return size_error.empty() ? "" : "JPEG " + size_error;
  }

  std::string Sos(ImageProbe* r) {
    if (!sof_seen_) return "corrupt JPEG: scan before the frame header";
    const uint32_t length = bd_.Consume(16);
    const int ns = static_cast<int>(bd_.Consume(8));
    if (ns < 1 || ns > static_cast<int>(components_.size())) return "corrupt JPEG: components in the scan";
    if (length != 6u + 2u * static_cast<uint32_t>(ns)) return "corrupt JPEG: scan header length";
    std::vector<std::size_t> index;
    for (int i = 0; i < ns; ++i) {
      const int cs = static_cast<int>(bd_.Consume(8));
      const auto it = std::find_if(components_.begin(), components_.end(), [cs](const Component& c) { return c.id == cs; });
      if (it == components_.end()) return "corrupt JPEG: scan names an unknown component";
      const auto j = static_cast<std::size_t>(it - components_.begin());
      if (std::find(index.begin(), index.end(), j) != index.end()) return "corrupt JPEG: component twice in a scan";
      it->tda = static_cast<int>(bd_.Consume(8));
      index.push_back(j);
    }
    const uint32_t ss = bd_.Consume(8), se = bd_.Consume(8), ahl = bd_.Consume(8);
    if (ss != 0 || se != 0x3f || ahl != 0) return "corrupt JPEG: not a baseline scan";
    if (bd_.ran_out) return "truncated JPEG (in the scan header)";
    if (static_cast<std::size_t>(ns) != components_.size()) {
      // Several scans of one component each: valid baseline, but not what pjpeg reads; libjpeg's.
      r->kind = ImageKind::kOtherJpeg;
      return "";
    }
    for (std::size_t j : index) {
      const Component& c = components_[j];
      const int dc = c.tda >> 4, ac = c.tda & 0x0f;
      if (dc >= 2 || ac >= 2) return "corrupt JPEG: Huffman table index in the scan";
      if (!present_[static_cast<std::size_t>(dc)] || !present_[static_cast<std::size_t>(2 + ac)]) {
        if (mjpeg_) {
          r->kind = ImageKind::kOtherJpeg;
          return "";
        }
        return "corrupt JPEG: scan without its Huffman tables";
      }
    }
    int maxmcux = 0, maxmcuy = 0;
    for (std::size_t j : index) {
      maxmcux = std::max(maxmcux, components_[j].scalex * 8);
      maxmcuy = std::max(maxmcuy, components_[j].scaley * 8);
    }
    const int mcus_x = (width_ + maxmcux - 1) / maxmcux;
    const int mcus_y = (height_ + maxmcuy - 1) / maxmcuy;
    int reset_count = 0;
    std::vector<int64_t> dcpred(index.size(), 0);
    for (int mcu_y = 0; mcu_y < mcus_y; ++mcu_y) {
      for (int mcu_x = 0; mcu_x < mcus_x; ++mcu_x) {
        if (reset_interval_ > 0 && reset_count == reset_interval_) {
          bd_.DiscardToByteBoundary();
          if (bd_.Consume(8) != 0xff) return "corrupt JPEG: restart marker out of place";
          if (bd_.Consume(8) != 0xd0u + static_cast<uint32_t>(reset_next_)) return "corrupt JPEG: wrong restart marker";
          reset_count = 0;
          reset_next_ = (reset_next_ + 1) & 7;
          std::fill(dcpred.begin(), dcpred.end(), 0);
        }
        for (std::size_t s = 0; s < index.size(); ++s) {
          const Component& c = components_[index[s]];
          const std::vector<HuffEntry>& dc = tables_[static_cast<std::size_t>(c.tda >> 4)];
          const std::vector<HuffEntry>& ac = tables_[static_cast<std::size_t>(2 + (c.tda & 0x0f))];
          for (int b = 0; b < c.scalex * c.scaley; ++b) {
            HuffEntry e = dc[bd_.Peek(16)];
            if (e.nbits == 0) return "corrupt JPEG: invalid Huffman code in the image data";
            bd_.Consume(e.nbits);
            // What 8-bit samples allow (ITU T.81 F.1.2): DC differences of at most 11 bits, AC values of at
            // most 10, and a DC coefficient (8 x the block mean of samples in -128..127) within +-1024. A
            // flipped bit that keeps the Huffman decoder in step usually breaks one of these.
            const int dc_bits = e.code & 0x0f;
            if (dc_bits > 11) return "corrupt JPEG: DC difference out of range";
            const uint32_t raw = bd_.Consume(dc_bits);
            int64_t diff = static_cast<int64_t>(raw);
            if (dc_bits > 0 && (raw & (1u << (dc_bits - 1))) == 0) diff -= (int64_t{1} << dc_bits) - 1;
            dcpred[s] += diff;
            const int q0 = std::max<int>(1, qtab_[static_cast<std::size_t>(c.tq)][0]);
            if (dcpred[s] * q0 > 1024 + q0 || dcpred[s] * q0 < -1024 - q0) {
              return "corrupt JPEG: DC coefficient out of range (the image data is damaged)";
            }
            for (int coeff = 1; coeff < 64; ++coeff) {
              e = ac[bd_.Peek(16)];
              if (e.nbits == 0) return "corrupt JPEG: invalid Huffman code in the image data";
              bd_.Consume(e.nbits);
              if (e.code == 0) break;  // end of block
              if ((e.code & 0x0f) > 10) return "corrupt JPEG: AC coefficient out of range";
              bd_.Consume(e.code & 0x0f);
              coeff += e.code >> 4;
              if (coeff > 63) return "corrupt JPEG: coefficient run past the end of a block";
            }
            if (bd_.ran_out) return "truncated JPEG (the data ends before the image does)";
          }
        }
        ++reset_count;
      }
    }
    scan_done_ = true;
    return "";
  }

  const ImageLimits limits_;
  const bool mjpeg_;
  BitReader bd_;
  std::array<std::vector<HuffEntry>, 4> tables_;  // 65536 entries each once defined (present_)
  std::array<bool, 4> present_{};
  std::array<std::array<uint8_t, 64>, 4> qtab_{};
  std::vector<Component> components_;
  bool sof_seen_ = false;
  bool scan_done_ = false;
  int reset_interval_ = 0;
  int reset_next_ = 0;
  int width_ = 0;
  int height_ = 0;
};

}  // namespace

ImageProbe ProbeImage(const uint8_t* data, std::size_t size, const ImageLimits& limits, bool mjpeg) {
  static constexpr uint8_t kPngSignature[8] = {0x89, 'P', 'N', 'G', 0x0d, 0x0a, 0x1a, 0x0a};
  if (size >= 8 && std::memcmp(data, kPngSignature, 8) == 0) return ProbePng(data, size, limits);
  if (size >= 3 && data[0] == 0xff && data[1] == 0xd8 && data[2] == 0xff) {
    if (size > 0x7fffffffu) {
      ImageProbe r;
      r.kind = ImageKind::kBaselineJpeg;
      r.error = "JPEG file larger than 2 GB";
      return r;
    }
    return JpegWalker(data, size, limits, mjpeg).Run();
  }
  ImageProbe r;
  r.error = "not a PNG or JPEG file";
  return r;
}

}  // namespace rigrecon::capture
