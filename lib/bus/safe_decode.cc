#include "bus/safe_decode.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <vector>

namespace rigrecon::bus {
namespace {

using layout::Field;
using layout::Kind;
using layout::Type;

std::size_t PrimitiveSize(Kind k) {
  switch (k) {
    case Kind::kInt8: case Kind::kBool: case Kind::kByte: return 1;
    case Kind::kInt16: return 2;
    case Kind::kInt32: case Kind::kFloat: return 4;
    case Kind::kInt64: case Kind::kDouble: return 8;
    case Kind::kString: case Kind::kStruct: return 0;
  }
  return 0;
}

uint64_t ReadBigEndian(const uint8_t* p, std::size_t n) {
  uint64_t v = 0;
  for (std::size_t i = 0; i < n; ++i) v = (v << 8) | p[i];
  return v;
}

int64_t ReadSigned(const uint8_t* p, Kind k) {
  switch (k) {
    case Kind::kInt8: return static_cast<int8_t>(p[0]);
    case Kind::kInt16: return static_cast<int16_t>(ReadBigEndian(p, 2));
    case Kind::kInt32: return static_cast<int32_t>(ReadBigEndian(p, 4));
    case Kind::kInt64: return static_cast<int64_t>(ReadBigEndian(p, 8));
    default: return 0;
  }
}

// Smallest number of bytes one element of `type` can occupy on the wire (every array empty, strings "").
std::size_t MinWireSize(const Type& type, int depth) {
  if (depth > 16) return 1;
  std::size_t total = 0;
  for (std::size_t i = 0; i < type.num_fields; ++i) {
    const Field& f = type.fields[i];
    bool variable = false;
    int64_t fixed = 1;
    for (int d = 0; d < f.num_dims; ++d) {
      if (f.dims[d].field_index >= 0) variable = true;
      else fixed *= f.dims[d].fixed;
    }
    if (variable) continue;  // may be empty
    std::size_t one = f.kind == Kind::kString ? 5 : f.kind == Kind::kStruct ? MinWireSize(*f.type, depth + 1) : PrimitiveSize(f.kind);
    total += static_cast<std::size_t>(fixed) * one;
  }
  return total;
}

class Walker {
 public:
  Walker(const uint8_t* data, std::size_t size, const DecodeLimits& limits, std::vector<std::string>* dump = nullptr)
      : p_(data), end_(data + size), limits_(limits), dump_(dump) {}

  // The field path ("detections[2].corners") is only built when it is needed (an error or a dump): a chain of
  // PathNodes on the stack keeps the walk free of allocations.
  struct PathNode {
    const PathNode* parent;
    const Field* field;
    int64_t element;        // flat element index, -1 = the whole field
    const int64_t* dims;    // the field's dimension values
  };
  static std::string PathText(const PathNode* node) {
    if (node == nullptr) return "";
    std::string head = PathText(node->parent);
    if (!head.empty()) head += ".";
    head += node->field->name;
    if (node->element >= 0) head = ElementPath(*node->field, head, node->element, node->dims);
    return head;
  }

  WireCheck Walk(const Type& type, int depth, const PathNode* parent) {
    if (depth > limits_.max_depth) return {RejectReason::kLengthOverCap, PathText(parent) + ": nesting deeper than " + std::to_string(limits_.max_depth)};
    int64_t values[64] = {};
    if (type.num_fields > 64) return {RejectReason::kDecodeFailed, std::string(type.name) + ": too many fields"};
    for (std::size_t i = 0; i < type.num_fields; ++i) {
      const Field& f = type.fields[i];
      int64_t count = 1;
      int64_t dimv[4] = {};
      const PathNode here{parent, &f, -1, dimv};
      const auto fpath_of = [&here] { return PathText(&here); };
      for (int d = 0; d < f.num_dims; ++d) {
        const int64_t n = f.dims[d].field_index >= 0 ? values[f.dims[d].field_index] : f.dims[d].fixed;
        dimv[d] = n;
        if (n < 0) return {RejectReason::kNegativeLength, fpath_of() + ": declared length " + std::to_string(n)};
        if (n > limits_.max_array_elements || (n > 0 && count > limits_.max_array_elements / n)) {
          return {RejectReason::kLengthOverCap, fpath_of() + ": declared length " + std::to_string(n) + " > cap " +
                                                    std::to_string(limits_.max_array_elements)};
        }
        count *= n;
      }
      const std::size_t remaining = static_cast<std::size_t>(end_ - p_);
      if (f.kind == Kind::kString) {
        if (static_cast<std::size_t>(count) * 5 > remaining) return OverBuffer(fpath_of(), count, 5, remaining);
        for (int64_t e = 0; e < count; ++e) {
          if (static_cast<std::size_t>(end_ - p_) < 4) return OverBuffer(fpath_of(), 1, 4, static_cast<std::size_t>(end_ - p_));
          const int64_t len = static_cast<int32_t>(ReadBigEndian(p_, 4));
          p_ += 4;
          if (len < 1) return {RejectReason::kBadString, fpath_of() + ": string length " + std::to_string(len)};
          if (len > limits_.max_string_bytes) {
            return {RejectReason::kLengthOverCap, fpath_of() + ": string length " + std::to_string(len) + " > cap " +
                                                      std::to_string(limits_.max_string_bytes)};
          }
          if (static_cast<std::size_t>(len) > static_cast<std::size_t>(end_ - p_)) {
            return OverBuffer(fpath_of(), len, 1, static_cast<std::size_t>(end_ - p_));
          }
          if (p_[len - 1] != 0) return {RejectReason::kBadString, fpath_of() + ": string not NUL-terminated"};
          // A NUL inside: lcm-gen decodes it into the std::string but encodes only up to it (strlen), and
          // C-string consumers (logs, the other languages' decoders) would see another string (found by
          // fuzz/fuzz_bus: accepted bytes that did not re-encode to themselves).
          if (std::memchr(p_, 0, static_cast<std::size_t>(len - 1)) != nullptr) {
            return {RejectReason::kBadString, fpath_of() + ": NUL inside the string"};
          }
          if (dump_) dump_->push_back(ElementPath(f, fpath_of(), e, dimv) + "=" + std::string(reinterpret_cast<const char*>(p_), len - 1));
          p_ += len;
        }
      } else if (f.kind == Kind::kStruct) {
        const std::size_t min_size = std::max<std::size_t>(1, MinWireSize(*f.type, 0));
        if (static_cast<std::size_t>(count) > remaining / min_size) return OverBuffer(fpath_of(), count, min_size, remaining);
        for (int64_t e = 0; e < count; ++e) {
          const PathNode element{parent, &f, f.num_dims ? e : -1, dimv};
          WireCheck c = Walk(*f.type, depth + 1, &element);
          if (!c.ok()) return c;
        }
      } else {
        const std::size_t sz = PrimitiveSize(f.kind);
        if (static_cast<std::size_t>(count) > remaining / sz) return OverBuffer(fpath_of(), count, sz, remaining);
        if (f.num_dims == 0 && (f.kind == Kind::kInt8 || f.kind == Kind::kInt16 || f.kind == Kind::kInt32 || f.kind == Kind::kInt64)) {
          values[i] = ReadSigned(p_, f.kind);
        }
        if (limits_.reject_non_finite && (f.kind == Kind::kFloat || f.kind == Kind::kDouble)) {
          for (int64_t e = 0; e < count; ++e) {
            double v;
            if (f.kind == Kind::kFloat) {
              const uint32_t bits = static_cast<uint32_t>(ReadBigEndian(p_ + e * 4, 4));
              float fv;
              std::memcpy(&fv, &bits, 4);
              v = fv;
            } else {
              const uint64_t bits = ReadBigEndian(p_ + e * 8, 8);
              std::memcpy(&v, &bits, 8);
            }
            if (!std::isfinite(v)) return {RejectReason::kNonFinite, fpath_of() + "[" + std::to_string(e) + "] is not finite"};
          }
        }
        if (dump_) {
          for (int64_t e = 0; e < count; ++e) dump_->push_back(ElementPath(f, fpath_of(), e, dimv) + "=" + PrimitiveText(p_ + e * sz, f.kind));
        }
        p_ += static_cast<std::size_t>(count) * sz;
      }
    }
    return {};
  }

  std::size_t remaining() const { return static_cast<std::size_t>(end_ - p_); }

 private:
  // "name[i][j]" for flat element e of a (possibly multi-dimensional) field; the dims are known to be valid here.
  static std::string ElementPath(const Field& f, const std::string& fpath, int64_t e, const int64_t* dimv) {
    if (f.num_dims == 0) return fpath;
    int64_t index[4] = {};
    for (int d = f.num_dims - 1; d >= 0; --d) {
      index[d] = dimv[d] > 0 ? e % dimv[d] : 0;
      e = dimv[d] > 0 ? e / dimv[d] : 0;
    }
    std::string out = fpath;
    char buf[24];
    for (int d = 0; d < f.num_dims; ++d) {
      std::snprintf(buf, sizeof buf, "[%lld]", static_cast<long long>(index[d]));
      out.append(buf);
    }
    return out;
  }
  // Canonical text of one primitive (the interop check compares it with Java's and Python's decoding):
  // integers in decimal, float/double as the hex of their IEEE bits.
  static std::string PrimitiveText(const uint8_t* p, Kind k) {
    char buf[32];
    switch (k) {
      case Kind::kFloat: std::snprintf(buf, sizeof buf, "f%08llx", static_cast<unsigned long long>(ReadBigEndian(p, 4))); break;
      case Kind::kDouble: std::snprintf(buf, sizeof buf, "d%016llx", static_cast<unsigned long long>(ReadBigEndian(p, 8))); break;
      case Kind::kBool: std::snprintf(buf, sizeof buf, "%d", p[0] ? 1 : 0); break;
      default: std::snprintf(buf, sizeof buf, "%lld", static_cast<long long>(k == Kind::kByte ? static_cast<int8_t>(p[0]) : ReadSigned(p, k)));
    }
    return buf;
  }

  static WireCheck OverBuffer(const std::string& path, int64_t count, std::size_t each, std::size_t remaining) {
    return {RejectReason::kLengthOverBuffer, path + ": declared " + std::to_string(count) + " x " + std::to_string(each) +
                                                 " bytes, " + std::to_string(remaining) + " left"};
  }

  const uint8_t* p_;
  const uint8_t* end_;
  const DecodeLimits& limits_;
  std::vector<std::string>* dump_;
};

}  // namespace

WireCheck CheckWire(const layout::Type& type, int64_t hash, const void* data, std::size_t size, const DecodeLimits& limits) {
  if (size > limits.max_message_bytes) {
    return {RejectReason::kTooLarge, std::to_string(size) + " bytes > cap " + std::to_string(limits.max_message_bytes)};
  }
  if (size < 8 || data == nullptr) return {RejectReason::kTruncated, std::to_string(size) + " bytes, no fingerprint"};
  const auto* bytes = static_cast<const uint8_t*>(data);
  if (static_cast<int64_t>(ReadBigEndian(bytes, 8)) != hash) {
    return {RejectReason::kWrongType, std::string("fingerprint is not ") + type.name};
  }
  Walker walker(bytes + 8, size - 8, limits);
  WireCheck c = walker.Walk(type, 0, nullptr);
  if (!c.ok()) return c;
  if (walker.remaining() != 0) return {RejectReason::kTrailingBytes, std::to_string(walker.remaining()) + " bytes after the last field"};
  return {};
}

}  // namespace rigrecon::bus

namespace rigrecon::bus {

std::string DumpWire(const layout::Type& type, int64_t hash, const void* data, std::size_t size) {
  DecodeLimits limits;
  limits.reject_non_finite = false;
  limits.max_message_bytes = size;
  limits.max_array_elements = 1 << 30;
  limits.max_string_bytes = 1 << 30;
  if (size < 8 || static_cast<int64_t>(ReadBigEndian(static_cast<const uint8_t*>(data), 8)) != hash) return "";
  std::vector<std::string> lines;
  Walker walker(static_cast<const uint8_t*>(data) + 8, size - 8, limits, &lines);
  if (!walker.Walk(type, 0, nullptr).ok() || walker.remaining() != 0) return "";
  std::sort(lines.begin(), lines.end());
  std::string out;
  for (const auto& l : lines) out += l + "\n";
  return out;
}

}  // namespace rigrecon::bus
