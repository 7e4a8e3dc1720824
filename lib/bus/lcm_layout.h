// Wire layout of LCM message types, as a table generated from lcmtypes/*.lcm at build time
// (cmake/scripts/lcm_layout_gen.py -> build/lcmtypes/cpp/rigrecon_lcm_layouts.h). The safe decoder walks a
// datagram with this table, so every declared length is checked before lcm-gen's decoder allocates anything.
#pragma once

#include <cstddef>
#include <cstdint>

namespace rigrecon::bus::layout {

enum class Kind : uint8_t { kInt8, kInt16, kInt32, kInt64, kFloat, kDouble, kBool, kByte, kString, kStruct };

struct Type;

// One array dimension: a constant (`fixed`, field_index = -1) or the value of an earlier integer field of the
// same struct (`field_index` >= 0), as LCM allows.
struct Dim {
  int32_t fixed;
  int16_t field_index;
};

struct Field {
  const char* name;
  Kind kind;
  const Type* type;  // for kStruct
  uint8_t num_dims;  // 0 = scalar
  Dim dims[4];
};

struct Type {
  const char* name;  // "package.type"
  const Field* fields;
  std::size_t num_fields;
};

// Specialised for every generated type in rigrecon_lcm_layouts.h.
template <class T>
const Type& LayoutOf();

}  // namespace rigrecon::bus::layout
