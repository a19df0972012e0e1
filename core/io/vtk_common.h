// SPDX-License-Identifier: Apache-2.0
// Internal to the VTK legacy and VTU readers / writers: value types and conversions, the cell-type table,
// block-id arrays, and the checks that turn VTK's offsets / connectivity / types into FileCells.
#ifndef MESHADAPT_CORE_IO_VTK_COMMON_H_
#define MESHADAPT_CORE_IO_VTK_COMMON_H_

#include <bit>
#include <cstdint>
#include <cstring>
#include <optional>
#include <string>
#include <type_traits>
#include <vector>

#include "absl/functional/function_ref.h"
#include "absl/status/status.h"
#include "absl/strings/string_view.h"
#include "core/io/assemble.h"
#include "core/io/io_util.h"
#include "core/io/mesh_file.h"

namespace meshadapt::io::vtk {

inline constexpr bool kHostLittleEndian = std::endian::native == std::endian::little;

// Numeric value types, as both formats name them (VTU "Int32", legacy "int", ...).
enum class DType : uint8_t { kInt8, kUInt8, kInt16, kUInt16, kInt32, kUInt32, kInt64, kUInt64, kFloat32, kFloat64 };
size_t DTypeSize(DType type);
bool DTypeIsIntegral(DType type);
absl::string_view DTypeName(DType type);                        // VTU spelling
std::optional<DType> DTypeFromVtuName(absl::string_view name);  // "Int8" .. "Float64"

template <typename T>
inline T ByteSwap(T v) {
  if constexpr (sizeof(T) == 1) {
    return v;
  } else {
    using U = std::conditional_t<sizeof(T) == 2, uint16_t, std::conditional_t<sizeof(T) == 4, uint32_t, uint64_t>>;
    U u;
    std::memcpy(&u, &v, sizeof(T));
    if constexpr (sizeof(T) == 2) u = __builtin_bswap16(u);
    if constexpr (sizeof(T) == 4) u = __builtin_bswap32(u);
    if constexpr (sizeof(T) == 8) u = __builtin_bswap64(u);
    std::memcpy(&v, &u, sizeof(T));
    return v;
  }
}

namespace internal {
template <typename In, typename Out>
void ConvertTyped(const char* src, bool swap, size_t n, Out* out) {
  if constexpr (std::is_same_v<In, Out>) {
    if (!swap) {
      std::memcpy(out, src, n * sizeof(In));
      return;
    }
  }
  for (size_t i = 0; i < n; ++i) {
    In v;
    std::memcpy(&v, src + i * sizeof(In), sizeof(In));
    if (swap) v = ByteSwap(v);
    out[i] = static_cast<Out>(v);
  }
}
}  // namespace internal

// Converts n values of `type` at `src` (any alignment; byte-swapped if `swap`) to Out. Bulk memcpy when
// the types agree and no swap is needed.
template <typename Out>
void ConvertValues(const char* src, DType type, bool swap, size_t n, Out* out) {
  switch (type) {
    case DType::kInt8:
      return internal::ConvertTyped<int8_t>(src, swap, n, out);
    case DType::kUInt8:
      return internal::ConvertTyped<uint8_t>(src, swap, n, out);
    case DType::kInt16:
      return internal::ConvertTyped<int16_t>(src, swap, n, out);
    case DType::kUInt16:
      return internal::ConvertTyped<uint16_t>(src, swap, n, out);
    case DType::kInt32:
      return internal::ConvertTyped<int32_t>(src, swap, n, out);
    case DType::kUInt32:
      return internal::ConvertTyped<uint32_t>(src, swap, n, out);
    case DType::kInt64:
      return internal::ConvertTyped<int64_t>(src, swap, n, out);
    case DType::kUInt64:
      return internal::ConvertTyped<uint64_t>(src, swap, n, out);
    case DType::kFloat32:
      return internal::ConvertTyped<float>(src, swap, n, out);
    case DType::kFloat64:
      return internal::ConvertTyped<double>(src, swap, n, out);
  }
}

// Converts n integer values (type must be integral) to ids, requiring 0 <= v < limit and adding `base`.
// Returns the index of the first value out of range, or n.
size_t ConvertIds(const char* src, DType type, bool swap, size_t n, int64_t limit, core::Id base, core::Id* out);

// Same for values already parsed (ASCII).
size_t ConvertIds(const int64_t* values, size_t n, int64_t limit, core::Id base, core::Id* out);

// VTK cell type codes.
std::optional<ElementKind> KindFromVtkType(int64_t code);
std::string VtkTypeDescription(int64_t code);  // "9 (quad)", "2 (poly-vertex)", "77 (unknown)"
uint8_t VtkTypeOf(core::CellType type);

// Cell-data arrays that carry block ids, in order of preference. -1 if `name` is none of them.
inline constexpr absl::string_view kBlockIdNames[] = {"gmsh:physical", "MaterialIds", "CellEntityIds", "block_id"};
int BlockIdPriority(absl::string_view name);
// Block ids from numbers: each must be integral and fit int32. Returns the first bad index, or values.size().
size_t ToBlockIds(const std::vector<double>& values, std::vector<int32_t>* out);

// Turns one dataset's cells into FileCells (appended to `out`):
//   types:   ncells VTK type codes
//   offsets: ncells + 1 begin offsets into conn, offsets[0] == 0, already checked to be non-decreasing and to
//            end at conn.size()
//   conn:    vertex ids, already range-checked (and shifted by the piece's first vertex)
//   tags:    ncells block ids
// Cell i gets id first_id + i. `error` builds the message for a bad cell (with the caller's location).
enum class CellProblem { kType, kPointCount };
using CellErrorFn = absl::FunctionRef<absl::Status(int64_t cell, CellProblem problem, absl::string_view message)>;
absl::Status AppendFileCells(const std::vector<int64_t>& types, const std::vector<int64_t>& offsets,
                             std::vector<core::Id> conn, std::vector<int32_t> tags, int64_t first_id, FileCells* out,
                             CellErrorFn error);

// Parses n numbers from `cur` (text limited to the data). `what` names the array in messages; errors carry
// the line. An integer array rejects fractional tokens.
absl::Status ParseAsciiDoubles(TextCursor* cur, size_t n, double* out, absl::string_view what);
absl::Status ParseAsciiInts(TextCursor* cur, size_t n, int64_t* out, absl::string_view what);
// Skips n tokens.
absl::Status SkipAsciiTokens(TextCursor* cur, size_t n, absl::string_view what);
// Upper bound on the number of whitespace-separated tokens in `chars` characters, to guard allocations.
inline size_t MaxTokens(size_t chars) { return (chars + 1) / 2; }

// ---- Writers ----

// INVALID_ARGUMENT if the arrays of `file` are inconsistent (a writer must never read out of bounds).
absl::Status CheckWritable(const MeshFile& file);
int64_t TotalCells(const MeshFile& file);
int64_t TotalConnectivity(const MeshFile& file);

// Calls f(vtk_type, verts, nverts, tag) for every cell: the mesh cells first, then the lower cells.
template <typename F>
void ForEachCell(const MeshFile& file, F&& f) {
  const core::Mesh& m = file.mesh;
  const int k = m.verts_per_cell();
  const uint8_t mesh_type = VtkTypeOf(m.cell_type);
  const core::Id nc = m.ncells();
  for (core::Id c = 0; c < nc; ++c) f(mesh_type, m.cell(c), k, m.cell_blocks[c]);
  const core::LowerDimCells& l = file.lower;
  for (core::Id c = 0; c < l.ncells(); ++c) {
    f(static_cast<uint8_t>(l.types[c]), l.verts.data() + l.offsets[c],
      static_cast<int>(l.offsets[c + 1] - l.offsets[c]), l.tags[c]);
  }
}

// Shortest representation that reads back to the same double (std::to_chars).
void AppendDouble(std::string* out, double v);
void AppendInt(std::string* out, int64_t v);

// Appends n values as raw bytes in little- or big-endian order.
template <typename T>
void AppendRaw(std::string* out, const T* v, size_t n, bool big_endian) {
  const size_t at = out->size();
  out->resize(at + n * sizeof(T));
  char* dst = out->data() + at;
  if (big_endian == !kHostLittleEndian || sizeof(T) == 1) {
    std::memcpy(dst, v, n * sizeof(T));
    return;
  }
  for (size_t i = 0; i < n; ++i) {
    const T s = ByteSwap(v[i]);
    std::memcpy(dst + i * sizeof(T), &s, sizeof(T));
  }
}

}  // namespace meshadapt::io::vtk

#endif  // MESHADAPT_CORE_IO_VTK_COMMON_H_
