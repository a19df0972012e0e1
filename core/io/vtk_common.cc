// SPDX-License-Identifier: Apache-2.0
// Shared by the VTK legacy and VTU readers / writers (see vtk_common.h).
#include "core/io/vtk_common.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <limits>

#include "absl/strings/str_cat.h"

namespace meshadapt::io::vtk {

size_t DTypeSize(DType type) {
  switch (type) {
    case DType::kInt8:
    case DType::kUInt8:
      return 1;
    case DType::kInt16:
    case DType::kUInt16:
      return 2;
    case DType::kInt32:
    case DType::kUInt32:
    case DType::kFloat32:
      return 4;
    case DType::kInt64:
    case DType::kUInt64:
    case DType::kFloat64:
      return 8;
  }
  return 1;
}

bool DTypeIsIntegral(DType type) { return type != DType::kFloat32 && type != DType::kFloat64; }

absl::string_view DTypeName(DType type) {
  switch (type) {
    case DType::kInt8:
      return "Int8";
    case DType::kUInt8:
      return "UInt8";
    case DType::kInt16:
      return "Int16";
    case DType::kUInt16:
      return "UInt16";
    case DType::kInt32:
      return "Int32";
    case DType::kUInt32:
      return "UInt32";
    case DType::kInt64:
      return "Int64";
    case DType::kUInt64:
      return "UInt64";
    case DType::kFloat32:
      return "Float32";
    case DType::kFloat64:
      return "Float64";
  }
  return "?";
}

std::optional<DType> DTypeFromVtuName(absl::string_view name) {
  for (DType t : {DType::kInt8, DType::kUInt8, DType::kInt16, DType::kUInt16, DType::kInt32, DType::kUInt32,
                  DType::kInt64, DType::kUInt64, DType::kFloat32, DType::kFloat64}) {
    if (name == DTypeName(t)) return t;
  }
  return std::nullopt;
}

namespace {

template <typename In>
size_t ConvertIdsTyped(const char* src, bool swap, size_t n, int64_t limit, core::Id base, core::Id* out) {
  for (size_t i = 0; i < n; ++i) {
    In v;
    std::memcpy(&v, src + i * sizeof(In), sizeof(In));
    if (swap) v = ByteSwap(v);
    if constexpr (std::is_signed_v<In>) {
      if (v < 0) return i;
    }
    if (static_cast<uint64_t>(v) >= static_cast<uint64_t>(limit)) return i;
    out[i] = static_cast<core::Id>(v) + base;
  }
  return n;
}

}  // namespace

size_t ConvertIds(const char* src, DType type, bool swap, size_t n, int64_t limit, core::Id base, core::Id* out) {
  switch (type) {
    case DType::kInt8:
      return ConvertIdsTyped<int8_t>(src, swap, n, limit, base, out);
    case DType::kUInt8:
      return ConvertIdsTyped<uint8_t>(src, swap, n, limit, base, out);
    case DType::kInt16:
      return ConvertIdsTyped<int16_t>(src, swap, n, limit, base, out);
    case DType::kUInt16:
      return ConvertIdsTyped<uint16_t>(src, swap, n, limit, base, out);
    case DType::kInt32:
      return ConvertIdsTyped<int32_t>(src, swap, n, limit, base, out);
    case DType::kUInt32:
      return ConvertIdsTyped<uint32_t>(src, swap, n, limit, base, out);
    case DType::kInt64:
      return ConvertIdsTyped<int64_t>(src, swap, n, limit, base, out);
    case DType::kUInt64:
      return ConvertIdsTyped<uint64_t>(src, swap, n, limit, base, out);
    case DType::kFloat32:
    case DType::kFloat64:
      return 0;  // callers reject float connectivity first
  }
  return 0;
}

size_t ConvertIds(const int64_t* values, size_t n, int64_t limit, core::Id base, core::Id* out) {
  for (size_t i = 0; i < n; ++i) {
    if (values[i] < 0 || values[i] >= limit) return i;
    out[i] = static_cast<core::Id>(values[i]) + base;
  }
  return n;
}

std::optional<ElementKind> KindFromVtkType(int64_t code) {
  switch (code) {
    case 1:
      return ElementKind::kVertex;
    case 3:
      return ElementKind::kLine;
    case 5:
      return ElementKind::kTriangle;
    case 9:
      return ElementKind::kQuad;
    case 10:
      return ElementKind::kTet;
    case 12:
      return ElementKind::kHex;
    case 13:
      return ElementKind::kWedge;
    case 14:
      return ElementKind::kPyramid;
    default:
      return std::nullopt;
  }
}

std::string VtkTypeDescription(int64_t code) {
  absl::string_view what = "unknown";
  switch (code) {
    case 1:
      what = "vertex";
      break;
    case 2:
      what = "poly-vertex";
      break;
    case 3:
      what = "line";
      break;
    case 4:
      what = "poly-line";
      break;
    case 5:
      what = "triangle";
      break;
    case 6:
      what = "triangle strip";
      break;
    case 7:
      what = "polygon";
      break;
    case 8:
      what = "pixel";
      break;
    case 9:
      what = "quad";
      break;
    case 10:
      what = "tetra";
      break;
    case 11:
      what = "voxel";
      break;
    case 12:
      what = "hexahedron";
      break;
    case 13:
      what = "wedge";
      break;
    case 14:
      what = "pyramid";
      break;
    case 42:
      what = "polyhedron";
      break;
    default:
      if (code >= 21 && code <= 37) what = "quadratic";
      if (code >= 60 && code <= 83) what = "higher-order";
      break;
  }
  return absl::StrCat(code, " (", what, ")");
}

uint8_t VtkTypeOf(core::CellType type) { return type == core::CellType::kHex8 ? 12 : 9; }

int BlockIdPriority(absl::string_view name) {
  for (int i = 0; i < static_cast<int>(std::size(kBlockIdNames)); ++i) {
    if (name == kBlockIdNames[i]) return i;
  }
  return -1;
}

size_t ToBlockIds(const std::vector<double>& values, std::vector<int32_t>* out) {
  out->resize(values.size());
  for (size_t i = 0; i < values.size(); ++i) {
    const double v = values[i];
    // The range test is false for NaN, so NaN is rejected too.
    if (!(v >= std::numeric_limits<int32_t>::min() && v <= std::numeric_limits<int32_t>::max()) || v != std::trunc(v)) {
      return i;
    }
    (*out)[i] = static_cast<int32_t>(v);
  }
  return values.size();
}

absl::Status AppendFileCells(const std::vector<int64_t>& types, const std::vector<int64_t>& offsets,
                             std::vector<core::Id> conn, std::vector<int32_t> tags, int64_t first_id, FileCells* out,
                             CellErrorFn error) {
  const size_t n = types.size();
  if (offsets.size() != n + 1 || tags.size() != n) {
    return absl::InternalError("VTK reader produced inconsistent cell arrays");
  }
  const size_t first = out->kinds.size();
  out->kinds.resize(first + n);
  for (size_t c = 0; c < n; ++c) {
    const std::optional<ElementKind> kind = KindFromVtkType(types[c]);
    if (!kind) {
      return error(
          static_cast<int64_t>(c), CellProblem::kType,
          absl::StrCat("cell ", first_id + static_cast<int64_t>(c), " has VTK cell type ", VtkTypeDescription(types[c]),
                       ", which meshadapt does not read (it reads VTK types 1 vertex, 3 line, 5 triangle, "
                       "9 quad and 12 hexahedron)"));
    }
    const int64_t npts = offsets[c + 1] - offsets[c];
    if (npts != ElementKindVerts(*kind)) {
      return error(
          static_cast<int64_t>(c), CellProblem::kPointCount,
          absl::StrCat("cell ", first_id + static_cast<int64_t>(c), " has ", npts, " points, but VTK cell type ",
                       VtkTypeDescription(types[c]), " has ", ElementKindVerts(*kind)));
    }
    out->kinds[first + c] = *kind;
  }
  // The mesh is made of the top-dimensional cells; name a wrong one here, where its position is known
  // (AssembleMeshFile would reject it too, without the location).
  int top_dim = 0;
  for (size_t c = 0; c < n; ++c) top_dim = std::max(top_dim, ElementKindDim(out->kinds[first + c]));
  const ElementKind want = top_dim == 3 ? ElementKind::kHex : ElementKind::kQuad;
  for (size_t c = 0; c < n && top_dim >= 2; ++c) {
    const ElementKind kind = out->kinds[first + c];
    if (ElementKindDim(kind) == top_dim && kind != want) {
      return error(static_cast<int64_t>(c), CellProblem::kType,
                   absl::StrCat("cell ", first_id + static_cast<int64_t>(c), " is a ", ElementKindName(kind),
                                " (VTK type ", types[c], "), but meshadapt handles ",
                                top_dim == 3 ? "all-hexahedral" : "all-quadrilateral", " meshes only"));
    }
  }
  if (out->verts.empty()) {
    out->verts = std::move(conn);
  } else {
    out->verts.insert(out->verts.end(), conn.begin(), conn.end());
  }
  if (out->tags.empty()) {
    out->tags = std::move(tags);
  } else {
    out->tags.insert(out->tags.end(), tags.begin(), tags.end());
  }
  out->ids.resize(first + n);
  for (size_t c = 0; c < n; ++c) out->ids[first + c] = first_id + static_cast<int64_t>(c);
  return absl::OkStatus();
}

namespace {

absl::Status EndOfData(const TextCursor& cur, size_t found, size_t n, absl::string_view what) {
  return cur.Error(absl::StrCat(what, ": found ", found, " values, expected ", n));
}

}  // namespace

absl::Status ParseAsciiDoubles(TextCursor* cur, size_t n, double* out, absl::string_view what) {
  for (size_t i = 0; i < n; ++i) {
    const absl::string_view t = cur->NextToken();
    if (t.empty()) return EndOfData(*cur, i, n, what);
    const char* begin = t.data();
    const char* end = t.data() + t.size();
    if (*begin == '+') ++begin;  // from_chars rejects a leading '+'
    auto [ptr, ec] = std::from_chars(begin, end, out[i]);
    if (ec != std::errc() || ptr != end) {
      return cur->ErrorAt(cur->pos() - t.size(),
                          absl::StrCat(what, ": expected a number, found '", t.substr(0, 40), "'"));
    }
  }
  return absl::OkStatus();
}

absl::Status ParseAsciiInts(TextCursor* cur, size_t n, int64_t* out, absl::string_view what) {
  for (size_t i = 0; i < n; ++i) {
    const absl::string_view t = cur->NextToken();
    if (t.empty()) return EndOfData(*cur, i, n, what);
    const char* begin = t.data();
    const char* end = t.data() + t.size();
    if (*begin == '+') ++begin;
    auto [ptr, ec] = std::from_chars(begin, end, out[i]);
    if (ec != std::errc() || ptr != end) {
      return cur->ErrorAt(cur->pos() - t.size(),
                          absl::StrCat(what, ": expected an integer, found '", t.substr(0, 40), "'"));
    }
  }
  return absl::OkStatus();
}

absl::Status SkipAsciiTokens(TextCursor* cur, size_t n, absl::string_view what) {
  for (size_t i = 0; i < n; ++i) {
    if (cur->NextToken().empty()) return EndOfData(*cur, i, n, what);
  }
  return absl::OkStatus();
}

int64_t TotalCells(const MeshFile& file) {
  return static_cast<int64_t>(file.mesh.ncells()) + static_cast<int64_t>(file.lower.ncells());
}

int64_t TotalConnectivity(const MeshFile& file) {
  return static_cast<int64_t>(file.mesh.cell2verts.size()) + static_cast<int64_t>(file.lower.verts.size());
}

absl::Status CheckWritable(const MeshFile& file) {
  const core::Mesh& m = file.mesh;
  if (m.coords.size() % 3 != 0) return absl::InvalidArgumentError("mesh coords are not a multiple of 3");
  if (m.cell2verts.size() % m.verts_per_cell() != 0) {
    return absl::InvalidArgumentError("mesh cell2verts is not a multiple of the vertices per cell");
  }
  if (m.cell_blocks.size() != static_cast<size_t>(m.ncells())) {
    return absl::InvalidArgumentError("mesh cell_blocks does not have one block per cell");
  }
  const core::LowerDimCells& l = file.lower;
  if (l.offsets.size() != l.types.size() + 1 || l.tags.size() != l.types.size() || l.offsets[0] != 0 ||
      static_cast<size_t>(l.offsets.back()) != l.verts.size()) {
    return absl::InvalidArgumentError("lower-dimensional cell arrays are inconsistent");
  }
  for (size_t c = 0; c < l.types.size(); ++c) {
    if (l.offsets[c + 1] - l.offsets[c] != core::VertsPerLowerCell(l.types[c])) {
      return absl::InvalidArgumentError(absl::StrCat("lower-dimensional cell ", c, " has the wrong vertex count"));
    }
  }
  if (TotalConnectivity(file) > core::kMaxId || TotalCells(file) > core::kMaxId) {
    return absl::InvalidArgumentError("mesh too large for 32-bit VTK cell lists");
  }
  return absl::OkStatus();
}

void AppendDouble(std::string* out, double v) {
  char buf[32];
  auto [ptr, ec] = std::to_chars(buf, buf + sizeof buf, v);
  out->append(buf, ec == std::errc() ? ptr - buf : 0);
}

void AppendInt(std::string* out, int64_t v) {
  char buf[24];
  auto [ptr, ec] = std::to_chars(buf, buf + sizeof buf, v);
  out->append(buf, ec == std::errc() ? ptr - buf : 0);
}

}  // namespace meshadapt::io::vtk
