// SPDX-License-Identifier: Apache-2.0
// VTK legacy unstructured grid reader (ASCII / BINARY, classic and 5.1 cell lists) and writer (4.2 classic).
#include "core/io/vtk_legacy.h"

#include <algorithm>
#include <charconv>
#include <cstring>
#include <limits>
#include <optional>
#include <utility>
#include <vector>

#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "core/io/assemble.h"
#include "core/io/io_util.h"
#include "core/io/vtk_common.h"
#include "core/status_macros.h"

namespace meshadapt::io {
namespace {

using vtk::DType;

// A legacy data type: a numeric DType, or one of the kinds we can only skip.
struct LegacyType {
  enum Kind { kNumber, kBit, kString } kind = kNumber;
  DType type = DType::kFloat32;
};

std::optional<LegacyType> LegacyTypeFromName(absl::string_view name) {
  const std::string n = absl::AsciiStrToLower(name);
  auto num = [](DType t) { return LegacyType{LegacyType::kNumber, t}; };
  if (n == "bit") return LegacyType{LegacyType::kBit, DType::kUInt8};
  if (n == "string" || n == "utf8_string" || n == "variant") return LegacyType{LegacyType::kString, DType::kUInt8};
  if (n == "char" || n == "signed_char" || n == "vtktypeint8") return num(DType::kInt8);
  if (n == "unsigned_char" || n == "vtktypeuint8") return num(DType::kUInt8);
  if (n == "short" || n == "vtktypeint16") return num(DType::kInt16);
  if (n == "unsigned_short" || n == "vtktypeuint16") return num(DType::kUInt16);
  // VTK writes vtkIdType arrays as 32-bit ints in legacy files.
  if (n == "int" || n == "vtkidtype" || n == "vtktypeint32") return num(DType::kInt32);
  if (n == "unsigned_int" || n == "vtktypeuint32") return num(DType::kUInt32);
  if (n == "long" || n == "vtktypeint64" || n == "long_long") return num(DType::kInt64);
  if (n == "unsigned_long" || n == "vtktypeuint64" || n == "unsigned_long_long") return num(DType::kUInt64);
  if (n == "float" || n == "vtktypefloat32") return num(DType::kFloat32);
  if (n == "double" || n == "vtktypefloat64") return num(DType::kFloat64);
  return std::nullopt;
}

// Where an array's values start, to point messages at value i.
struct DataLoc {
  size_t start = 0;
  size_t elem_size = 0;
};

// Largest count we accept before comparing with the bytes left (keeps products far from overflow).
constexpr int64_t kMaxCount = int64_t{1} << 40;

enum class Section { kNone, kPoint, kCell };

// A block-id candidate from CELL_DATA.
struct BlockCandidate {
  int priority = -1;
  std::vector<double> values;
  DataLoc loc;
  std::string name;
};

class LegacyReader {
 public:
  LegacyReader(absl::string_view bytes, absl::string_view name, const ReadOptions& options)
      : bytes_(bytes), name_(name), options_(options), cur_(bytes, name) {}

  absl::StatusOr<MeshFile> Parse() {
    RETURN_IF_ERROR(ParseHeader());
    while (!cur_.AtEnd()) {
      const Line line = ReadLine();
      RETURN_IF_ERROR(ParseKeyword(line));
    }
    return Finish();
  }

 private:
  struct Line {
    size_t pos = 0;
    std::vector<absl::string_view> tokens;
  };

  absl::Status Err(size_t pos, absl::string_view message) const {
    if (binary_) {
      return absl::InvalidArgumentError(absl::StrCat(name_, ": byte offset ", pos, ": ", message));
    }
    return cur_.ErrorAt(pos, message);
  }

  // The rest of the current line, split into tokens; data (binary) starts right after its newline.
  Line ReadLine() {
    Line line;
    cur_.AtEnd();  // skips leading whitespace
    line.pos = cur_.pos();
    line.tokens = absl::StrSplit(cur_.RestOfLine(), absl::ByAnyChar(" \t\r\f\v"), absl::SkipEmpty());
    return line;
  }

  absl::Status ParseHeader() {
    const absl::string_view first = cur_.RestOfLine();
    constexpr absl::string_view kMagic = "# vtk DataFile Version";
    if (!absl::StartsWithIgnoreCase(first, kMagic)) {
      return Err(0, "expected '# vtk DataFile Version x.y' on the first line");
    }
    const absl::string_view version = absl::StripAsciiWhitespace(first.substr(kMagic.size()));
    double v = 0;
    auto [ptr, ec] = std::from_chars(version.data(), version.data() + version.size(), v);
    if (ec != std::errc() || ptr != version.data() + version.size() || v < 1.0 || v > 5.1 + 1e-9) {
      return Err(0, absl::StrCat("unsupported VTK legacy version '", version.substr(0, 20),
                                 "' (meshadapt reads versions 1.0 to 5.1)"));
    }
    if (cur_.pos() >= bytes_.size()) return Err(cur_.pos(), "file ends before the title line");
    cur_.RestOfLine();  // title
    // VTK reads the format as a token, so blank lines may come before it.
    if (cur_.AtEnd()) return Err(cur_.pos(), "file ends where ASCII or BINARY was expected");
    const size_t format_pos = cur_.pos();
    const absl::string_view format = absl::StripAsciiWhitespace(cur_.RestOfLine());
    if (absl::EqualsIgnoreCase(format, "BINARY")) {
      binary_ = true;
    } else if (!absl::EqualsIgnoreCase(format, "ASCII")) {
      return Err(format_pos,
                 absl::StrCat("expected ASCII or BINARY after the title, found '", format.substr(0, 40), "'"));
    }
    if (cur_.AtEnd()) return Err(cur_.pos(), "file ends where 'DATASET UNSTRUCTURED_GRID' was expected");
    const Line dataset = ReadLine();
    if (!absl::EqualsIgnoreCase(dataset.tokens[0], "DATASET")) {
      return Err(dataset.pos,
                 absl::StrCat("expected 'DATASET UNSTRUCTURED_GRID', found '", dataset.tokens[0].substr(0, 40), "'"));
    }
    if (dataset.tokens.size() < 2 || !absl::EqualsIgnoreCase(dataset.tokens[1], "UNSTRUCTURED_GRID")) {
      return Err(dataset.pos,
                 absl::StrCat("DATASET ", dataset.tokens.size() < 2 ? "(none)" : dataset.tokens[1].substr(0, 40),
                              ": meshadapt reads only DATASET UNSTRUCTURED_GRID"));
    }
    return absl::OkStatus();
  }

  // Parses a count token (0 <= n <= kMaxCount).
  absl::Status Count(const Line& line, size_t i, absl::string_view what, int64_t* out) const {
    const absl::string_view kw = line.tokens[0];
    if (i >= line.tokens.size()) return Err(line.pos, absl::StrCat(kw, ": missing ", what));
    const absl::string_view t = line.tokens[i];
    auto [ptr, ec] = std::from_chars(t.data(), t.data() + t.size(), *out);
    if (ec != std::errc() || ptr != t.data() + t.size() || *out < 0 || *out > kMaxCount) {
      return Err(line.pos,
                 absl::StrCat(kw, ": expected ", what, " (a non-negative integer), found '", t.substr(0, 40), "'"));
    }
    return absl::OkStatus();
  }

  absl::Status Type(const Line& line, size_t i, LegacyType* out) const {
    const absl::string_view kw = line.tokens[0];
    if (i >= line.tokens.size()) return Err(line.pos, absl::StrCat(kw, ": missing the data type"));
    const std::optional<LegacyType> t = LegacyTypeFromName(line.tokens[i]);
    if (!t) return Err(line.pos, absl::StrCat(kw, ": unknown data type '", line.tokens[i].substr(0, 40), "'"));
    *out = *t;
    return absl::OkStatus();
  }

  static absl::Status Mul(int64_t a, int64_t b, int64_t* out) {
    if (b != 0 && a > kMaxCount / b) return absl::InvalidArgumentError("count too large");
    *out = a * b;
    return absl::OkStatus();
  }

  absl::Status CountProduct(const Line& line, int64_t a, int64_t b, int64_t* out) const {
    if (!Mul(a, b, out).ok()) return Err(line.pos, absl::StrCat(line.tokens[0], ": value count too large"));
    return absl::OkStatus();
  }

  // Checks that n values of `size` bytes (binary) or n tokens (ASCII) can still be in the file.
  absl::Status Guard(size_t n, size_t size, absl::string_view what) const {
    const size_t left = bytes_.size() - cur_.pos();
    if (binary_ ? n > left / size : n > vtk::MaxTokens(left)) {
      return Err(cur_.pos(),
                 binary_ ? absl::StrCat("file ends inside ", what, ": need ", n * size, " bytes, ", left, " left")
                         : absl::StrCat("file ends inside ", what, ": ", n,
                                        " values announced, the rest of the file cannot hold them"));
    }
    return absl::OkStatus();
  }

  template <typename Out>
  absl::Status ReadNumbers(LegacyType type, size_t n, std::vector<Out>* out, absl::string_view what, DataLoc* loc) {
    if (type.kind != LegacyType::kNumber) return Err(cur_.pos(), absl::StrCat(what, ": data type not supported here"));
    const size_t size = vtk::DTypeSize(type.type);
    RETURN_IF_ERROR(Guard(n, size, what));
    if constexpr (!std::is_same_v<Out, double>) {
      if (!vtk::DTypeIsIntegral(type.type)) return Err(cur_.pos(), absl::StrCat(what, ": must be an integer type"));
    }
    if (loc) *loc = DataLoc{cur_.pos(), size};
    out->resize(n);
    if (binary_) {
      vtk::ConvertValues(bytes_.data() + cur_.pos(), type.type, vtk::kHostLittleEndian, n, out->data());
      cur_.set_pos(cur_.pos() + n * size);
      return absl::OkStatus();
    }
    if constexpr (std::is_same_v<Out, double>) {
      return vtk::ParseAsciiDoubles(&cur_, n, out->data(), what);
    } else {
      return vtk::ParseAsciiInts(&cur_, n, out->data(), what);
    }
  }

  absl::Status SkipValues(LegacyType type, size_t n, absl::string_view what) {
    if (type.kind == LegacyType::kString) {
      if (binary_) return Err(cur_.pos(), absl::StrCat(what, ": binary string arrays are not supported"));
      RETURN_IF_ERROR(Guard(n, 1, what));
      // One string per line; the header line's newline is already consumed.
      for (size_t i = 0; i < n; ++i) {
        if (cur_.pos() >= bytes_.size()) return Err(cur_.pos(), absl::StrCat("file ends inside ", what));
        cur_.RestOfLine();
      }
      return absl::OkStatus();
    }
    if (!binary_) return vtk::SkipAsciiTokens(&cur_, n, what);
    size_t bytes = n * vtk::DTypeSize(type.type);
    if (type.kind == LegacyType::kBit) bytes = (n + 7) / 8;
    RETURN_IF_ERROR(Guard(bytes, 1, what));
    cur_.set_pos(cur_.pos() + bytes);
    return absl::OkStatus();
  }

  // Position of value i of an array (ASCII: re-scan the tokens; only on the error path).
  size_t LocateValue(const DataLoc& loc, size_t i) const {
    if (binary_) return loc.start + i * loc.elem_size;
    TextCursor c(bytes_, name_, loc.start);
    for (size_t k = 0; k < i && !c.AtEnd(); ++k) c.NextToken();
    c.AtEnd();
    return c.pos();
  }

  absl::Status ParseKeyword(const Line& line) {
    const std::string kw = absl::AsciiStrToUpper(line.tokens[0]);
    if (kw == "POINTS") return ParsePoints(line);
    if (kw == "CELLS") return ParseCells(line);
    if (kw == "CELL_TYPES") return ParseCellTypes(line);
    if (kw == "CELL_DATA" || kw == "POINT_DATA") {
      int64_t n = 0;
      RETURN_IF_ERROR(Count(line, 1, "the number of values", &n));
      const int64_t expected =
          kw == "CELL_DATA" ? static_cast<int64_t>(offsets_.size()) - 1 : static_cast<int64_t>(coords_.size() / 3);
      if ((kw == "CELL_DATA" ? have_cells_ : have_points_) && n != expected) {
        return Err(line.pos, absl::StrCat(kw, " has ", n, " values, but ", kw == "CELL_DATA" ? "CELLS" : "POINTS",
                                          " has ", expected, kw == "CELL_DATA" ? " cells" : " points"));
      }
      if (kw == "CELL_DATA") {
        section_ = Section::kCell;
        cell_data_ = {n, line.pos};
      } else {
        section_ = Section::kPoint;
        point_data_ = {n, line.pos};
      }
      section_count_ = n;
      return absl::OkStatus();
    }
    if (kw == "METADATA" || kw == "INFORMATION") return SkipMetadata();
    if (kw == "FIELD") return ParseField(line);
    // Attribute arrays: values per tuple (0: from the line), and where the type token is.
    struct Attr {
      absl::string_view kw;
      int per_tuple;
      int type_token;  // -1: fixed type (unsigned char in binary, float in ASCII)
    };
    static constexpr Attr kAttrs[] = {
        {"SCALARS", 0, 2},
        {"COLOR_SCALARS", 0, -1},
        {"LOOKUP_TABLE", 4, -1},
        {"VECTORS", 3, 2},
        {"NORMALS", 3, 2},
        {"TEXTURE_COORDINATES", 0, 3},
        {"TENSORS", 9, 2},
        {"TENSORS6", 6, 2},
        {"GLOBAL_IDS", 1, 2},
        {"PEDIGREE_IDS", 1, 2},
        {"EDGE_FLAGS", 1, 2},
        {"RATIONAL_WEIGHTS", 1, 2},
        {"HIGHER_ORDER_DEGREES", 3, 2},
    };
    for (const Attr& a : kAttrs) {
      if (kw != a.kw) continue;
      if (line.tokens.size() < 2) return Err(line.pos, absl::StrCat(kw, ": missing the array name"));
      LegacyType type{LegacyType::kNumber, binary_ ? DType::kUInt8 : DType::kFloat32};
      if (a.type_token >= 0) RETURN_IF_ERROR(Type(line, a.type_token, &type));
      int64_t ntuples = section_count_, per_tuple = a.per_tuple;
      if (kw == "SCALARS") {
        per_tuple = 1;
        if (line.tokens.size() > 3) RETURN_IF_ERROR(Count(line, 3, "the number of components", &per_tuple));
        if (per_tuple < 1 || per_tuple > 4) return Err(line.pos, "SCALARS: the number of components must be 1 to 4");
        // The LOOKUP_TABLE line VTK requires after SCALARS; data follows its newline.
        if (absl::EqualsIgnoreCase(cur_.PeekToken(), "LOOKUP_TABLE")) ReadLine();
      } else if (kw == "COLOR_SCALARS") {
        RETURN_IF_ERROR(Count(line, 2, "the number of components", &per_tuple));
      } else if (kw == "TEXTURE_COORDINATES") {
        RETURN_IF_ERROR(Count(line, 2, "the dimension", &per_tuple));
      } else if (kw == "LOOKUP_TABLE") {
        RETURN_IF_ERROR(Count(line, 2, "the table size", &ntuples));
      }
      if (section_ == Section::kNone && kw != "LOOKUP_TABLE") {
        return Err(line.pos, absl::StrCat(kw, " outside POINT_DATA / CELL_DATA"));
      }
      int64_t n = 0;
      RETURN_IF_ERROR(CountProduct(line, ntuples, per_tuple, &n));
      const std::string what = absl::StrCat(kw, " ", line.tokens[1]);
      if (section_ != Section::kNone) Saw(line.tokens[1]);
      const bool numeric =
          kw == "SCALARS" || kw == "VECTORS" || kw == "NORMALS" || kw == "TENSORS" || kw == "TENSORS6";
      if (numeric && section_ != Section::kNone) {
        switch (options_.ForArray(line.tokens[1], per_tuple)) {
          case ReadOptions::Action::kRead:
            return ReadKept(type, static_cast<size_t>(n), static_cast<int>(per_tuple), line.tokens[1], what);
          case ReadOptions::Action::kRefuse:
            return Err(line.pos, absl::StrCat(what, ": ", per_tuple, " components; expected 1"));
          case ReadOptions::Action::kSkip:
            break;
        }
      }
      if (kw == "SCALARS" && section_ == Section::kCell) {
        const int priority = vtk::BlockIdPriority(line.tokens[1]);
        if (priority >= 0) {
          if (per_tuple != 1) return Err(line.pos, absl::StrCat(what, ": block ids must have 1 component"));
          return ReadCandidate(type, static_cast<size_t>(n), priority, line.tokens[1], what);
        }
      }
      return SkipValues(type, static_cast<size_t>(n), what);
    }
    return Err(line.pos, absl::StrCat("unknown keyword '", line.tokens[0].substr(0, 40), "'"));
  }

  void Saw(absl::string_view name) {
    (section_ == Section::kCell ? data_.cell_names : data_.point_names).emplace(name);
  }

  // A kept data array (ReadOptions::ForArray) of the current POINT_DATA / CELL_DATA section: n values.
  absl::Status ReadKept(LegacyType type, size_t n, int components, absl::string_view name, absl::string_view what) {
    const bool cells = section_ == Section::kCell;
    auto& arrays = cells ? data_.cell : data_.point;
    auto& ncomp = cells ? data_.cell_components : data_.point_components;
    if (components != 1) ncomp[std::string(name)] = components;
    else ncomp.erase(std::string(name));
    return ReadNumbers(type, n, &arrays[std::string(name)], what, nullptr);
  }

  absl::Status ReadCandidate(LegacyType type, size_t n, int priority, absl::string_view name, absl::string_view what) {
    BlockCandidate cand;
    cand.priority = priority;
    cand.name = std::string(name);
    RETURN_IF_ERROR(ReadNumbers(type, n, &cand.values, what, &cand.loc));
    if (!block_ || priority < block_->priority) block_ = std::move(cand);
    return absl::OkStatus();
  }

  // METADATA / INFORMATION blocks (5.1) are text up to an empty line, in ASCII and BINARY files alike.
  absl::Status SkipMetadata() {
    while (cur_.pos() < bytes_.size()) {
      if (absl::StripAsciiWhitespace(cur_.RestOfLine()).empty()) break;
    }
    return absl::OkStatus();
  }

  absl::Status ParseField(const Line& line) {
    int64_t narrays = 0;
    RETURN_IF_ERROR(Count(line, 2, "the number of arrays", &narrays));
    for (int64_t a = 0; a < narrays; ++a) {
      if (cur_.AtEnd()) return Err(cur_.pos(), absl::StrCat("file ends inside FIELD: ", a, " of ", narrays, " arrays"));
      if (absl::EqualsIgnoreCase(cur_.PeekToken(), "METADATA")) {
        ReadLine();
        RETURN_IF_ERROR(SkipMetadata());
        --a;
        continue;
      }
      const Line arr = ReadLine();
      if (arr.tokens[0] == "NULL_ARRAY") continue;
      int64_t ncomp = 0, ntuples = 0, n = 0;
      LegacyType type;
      RETURN_IF_ERROR(Count(arr, 1, "the number of components", &ncomp));
      RETURN_IF_ERROR(Count(arr, 2, "the number of tuples", &ntuples));
      RETURN_IF_ERROR(Type(arr, 3, &type));
      RETURN_IF_ERROR(CountProduct(arr, ncomp, ntuples, &n));
      const std::string what = absl::StrCat("FIELD array ", arr.tokens[0]);
      const int priority = vtk::BlockIdPriority(arr.tokens[0]);
      if (section_ != Section::kNone) Saw(arr.tokens[0]);
      const ReadOptions::Action action =
          section_ != Section::kNone ? options_.ForArray(arr.tokens[0], ncomp) : ReadOptions::Action::kSkip;
      if (action == ReadOptions::Action::kRefuse) {
        return Err(arr.pos, absl::StrCat(what, ": ", ncomp, " components; expected 1"));
      }
      if (action == ReadOptions::Action::kRead) {
        if (ntuples != section_count_) {
          return Err(arr.pos, absl::StrCat(what, ": ", ntuples, " tuples, but the section has ", section_count_));
        }
        RETURN_IF_ERROR(ReadKept(type, static_cast<size_t>(n), static_cast<int>(ncomp), arr.tokens[0], what));
      } else if (section_ == Section::kCell && priority >= 0) {
        if (ncomp != 1) return Err(arr.pos, absl::StrCat(what, ": block ids must have 1 component"));
        if (ntuples != section_count_) {
          return Err(arr.pos, absl::StrCat(what, ": ", ntuples, " tuples, but CELL_DATA has ", section_count_));
        }
        RETURN_IF_ERROR(ReadCandidate(type, static_cast<size_t>(n), priority, arr.tokens[0], what));
      } else {
        RETURN_IF_ERROR(SkipValues(type, static_cast<size_t>(n), what));
      }
    }
    return absl::OkStatus();
  }

  absl::Status ParsePoints(const Line& line) {
    if (have_points_) return Err(line.pos, "a second POINTS section");
    int64_t n = 0, total = 0;
    LegacyType type;
    RETURN_IF_ERROR(Count(line, 1, "the number of points", &n));
    RETURN_IF_ERROR(Type(line, 2, &type));
    if (n > core::kMaxId) return Err(line.pos, absl::StrCat("POINTS: ", n, " points is beyond 32-bit ids"));
    RETURN_IF_ERROR(CountProduct(line, n, 3, &total));
    RETURN_IF_ERROR(ReadNumbers(type, static_cast<size_t>(total), &coords_, "POINTS", nullptr));
    have_points_ = true;
    return absl::OkStatus();
  }

  absl::Status ParseCells(const Line& line) {
    if (have_cells_) return Err(line.pos, "a second CELLS section");
    int64_t a = 0, b = 0;
    RETURN_IF_ERROR(Count(line, 1, "the number of cells", &a));
    RETURN_IF_ERROR(Count(line, 2, "the size of the cell list", &b));
    have_cells_ = true;
    if (absl::EqualsIgnoreCase(cur_.PeekToken(), "OFFSETS")) return ParseCells51(a, b);
    // Classic: per cell "npts id ... id", 32-bit ints in BINARY.
    if (a > core::kMaxId) return Err(line.pos, absl::StrCat("CELLS: ", a, " cells is beyond 32-bit ids"));
    if (a > b) return Err(line.pos, absl::StrCat("CELLS: ", a, " cells cannot fit in a cell list of size ", b));
    // BINARY is read straight from the file (32-bit big-endian); ASCII is parsed first.
    const size_t n = static_cast<size_t>(b);
    std::vector<int64_t> list;
    if (binary_) {
      RETURN_IF_ERROR(Guard(n, 4, "CELLS"));
      cells_loc_ = DataLoc{cur_.pos(), 4};
      cur_.set_pos(cur_.pos() + n * 4);
    } else {
      RETURN_IF_ERROR(ReadNumbers(LegacyType{LegacyType::kNumber, DType::kInt32}, n, &list, "CELLS", &cells_loc_));
    }
    const char* raw = bytes_.data() + cells_loc_.start;
    auto value = [&](size_t j) -> int64_t {
      if (!binary_) return list[j];
      int32_t v;
      std::memcpy(&v, raw + 4 * j, 4);
      return vtk::kHostLittleEndian ? vtk::ByteSwap(v) : v;
    };
    // Every cell takes at least its count, so n - a values are left for vertex ids.
    const size_t ncells = static_cast<size_t>(a);
    offsets_.assign(ncells + 1, 0);
    conn_.resize(n - ncells);
    size_t j = 0, k = 0;
    for (size_t c = 0; c < ncells; ++c) {
      const int64_t npts = value(j);
      if (npts < 0 || static_cast<uint64_t>(npts) > conn_.size() - k) {
        return Err(LocateValue(cells_loc_, j),
                   absl::StrCat("CELLS: cell ", c, " has ", npts, " points; the cell list (size ", b,
                                ") is too short for ", a, " cells"));
      }
      for (int64_t i = 0; i < npts; ++i) {
        const int64_t v = value(j + 1 + i);
        if (v < 0) {
          return Err(LocateValue(cells_loc_, j + 1 + i), absl::StrCat("cell ", c, " references point ", v));
        }
        conn_[k++] = static_cast<core::Id>(v);  // 32-bit in BINARY; ASCII beyond int32 fails the range check
        if (v > core::kMaxId) conn_[k - 1] = core::kNone;
      }
      j += 1 + static_cast<size_t>(npts);
      offsets_[c + 1] = static_cast<int64_t>(k);
    }
    if (j != n) {
      return Err(LocateValue(cells_loc_, j),
                 absl::StrCat("CELLS: the cells use ", j, " values, but the cell list size is ", b));
    }
    classic_ = true;
    return absl::OkStatus();
  }

  absl::Status ParseCells51(int64_t noffsets, int64_t nconn) {
    const Line off = ReadLine();
    LegacyType type;
    RETURN_IF_ERROR(Type(off, 1, &type));
    if (noffsets > core::kMaxId) return Err(off.pos, "CELLS: too many cells for 32-bit ids");
    RETURN_IF_ERROR(ReadNumbers(type, static_cast<size_t>(noffsets), &offsets_, "OFFSETS", &offsets_loc_));
    if (offsets_.empty()) offsets_.push_back(0);
    if (offsets_[0] != 0) return Err(offsets_loc_.start, "OFFSETS: the first offset must be 0");
    for (size_t i = 1; i < offsets_.size(); ++i) {
      if (offsets_[i] < offsets_[i - 1]) {
        return Err(LocateValue(offsets_loc_, i), absl::StrCat("OFFSETS: offset ", i, " (", offsets_[i],
                                                              ") is less than the one before (", offsets_[i - 1], ")"));
      }
    }
    if (offsets_.back() != nconn) {
      return Err(LocateValue(offsets_loc_, offsets_.size() - 1),
                 absl::StrCat("OFFSETS: the last offset is ", offsets_.back(), ", but CELLS announces ", nconn,
                              " connectivity entries"));
    }
    if (cur_.AtEnd()) return Err(cur_.pos(), "file ends where CONNECTIVITY was expected");
    const Line conn = ReadLine();
    if (!absl::EqualsIgnoreCase(conn.tokens[0], "CONNECTIVITY")) {
      return Err(conn.pos, absl::StrCat("expected CONNECTIVITY, found '", conn.tokens[0].substr(0, 40), "'"));
    }
    RETURN_IF_ERROR(Type(conn, 1, &type));
    const size_t n = static_cast<size_t>(nconn);
    size_t bad = n;
    int64_t bad_value = 0;
    if (binary_ && type.kind == LegacyType::kNumber && vtk::DTypeIsIntegral(type.type)) {
      // Straight from the file into ids (no 64-bit copy); the range against POINTS is checked at the end.
      const size_t size = vtk::DTypeSize(type.type);
      RETURN_IF_ERROR(Guard(n, size, "CONNECTIVITY"));
      conn_loc_ = DataLoc{cur_.pos(), size};
      conn_.resize(n);
      const char* raw = bytes_.data() + cur_.pos();
      bad = vtk::ConvertIds(raw, type.type, vtk::kHostLittleEndian, n, core::kMaxId + 1, 0, conn_.data());
      if (bad != n) vtk::ConvertValues(raw + bad * size, type.type, vtk::kHostLittleEndian, 1, &bad_value);
      cur_.set_pos(cur_.pos() + n * size);
    } else {
      std::vector<int64_t> values;
      RETURN_IF_ERROR(ReadNumbers(type, n, &values, "CONNECTIVITY", &conn_loc_));
      conn_.resize(n);
      bad = vtk::ConvertIds(values.data(), n, core::kMaxId + 1, 0, conn_.data());
      if (bad != n) bad_value = values[bad];
    }
    if (bad != n) {
      const int64_t cell =
          std::upper_bound(offsets_.begin(), offsets_.end(), static_cast<int64_t>(bad)) - offsets_.begin() - 1;
      return Err(LocateValue(conn_loc_, bad), absl::StrCat("cell ", cell, " references point ", bad_value));
    }
    classic_ = false;
    return absl::OkStatus();
  }

  absl::Status ParseCellTypes(const Line& line) {
    if (have_types_) return Err(line.pos, "a second CELL_TYPES section");
    int64_t n = 0;
    RETURN_IF_ERROR(Count(line, 1, "the number of cells", &n));
    RETURN_IF_ERROR(ReadNumbers(LegacyType{LegacyType::kNumber, DType::kInt32}, static_cast<size_t>(n), &types_,
                                "CELL_TYPES", &types_loc_));
    have_types_ = true;
    types_pos_ = line.pos;
    return absl::OkStatus();
  }

  absl::StatusOr<MeshFile> Finish() {
    if (!have_points_) return Err(bytes_.size(), "the file has no POINTS section");
    if (!have_cells_) return Err(bytes_.size(), "the file has no CELLS section");
    if (!have_types_) return Err(bytes_.size(), "the file has no CELL_TYPES section");
    const int64_t ncells = static_cast<int64_t>(offsets_.size()) - 1;
    const int64_t npoints = static_cast<int64_t>(coords_.size() / 3);
    if (static_cast<int64_t>(types_.size()) != ncells) {
      return Err(types_pos_,
                 absl::StrCat("CELL_TYPES has ", types_.size(), " entries, but CELLS has ", ncells, " cells"));
    }
    if (cell_data_.second != std::string::npos && cell_data_.first != ncells) {
      return Err(cell_data_.second,
                 absl::StrCat("CELL_DATA has ", cell_data_.first, " values, but CELLS has ", ncells, " cells"));
    }
    if (point_data_.second != std::string::npos && point_data_.first != npoints) {
      return Err(point_data_.second,
                 absl::StrCat("POINT_DATA has ", point_data_.first, " values, but POINTS has ", npoints, " points"));
    }
    // Ids are in [0, 2^31) or kNone (beyond int32, ASCII classic); now check them against POINTS.
    for (size_t i = 0; i < conn_.size(); ++i) {
      if (conn_[i] >= 0 && conn_[i] < npoints) continue;
      const int64_t cell =
          std::upper_bound(offsets_.begin(), offsets_.end(), static_cast<int64_t>(i)) - offsets_.begin() - 1;
      const size_t at =
          classic_ ? LocateValue(cells_loc_, i + static_cast<size_t>(cell) + 1) : LocateValue(conn_loc_, i);
      TextCursor c(bytes_, name_, at);
      const std::string shown = binary_ ? absl::StrCat(conn_[i]) : std::string(c.PeekToken().substr(0, 40));
      return Err(at, absl::StrCat("cell ", cell, " references point ", shown, ", but there are ", npoints, " points"));
    }
    std::vector<int32_t> tags(static_cast<size_t>(ncells), 0);
    if (block_) {
      const size_t bad_tag = vtk::ToBlockIds(block_->values, &tags);
      if (bad_tag != block_->values.size()) {
        return Err(LocateValue(block_->loc, bad_tag),
                   absl::StrCat("cell data ", block_->name, ": value ", block_->values[bad_tag], " of cell ", bad_tag,
                                " is not an integral block id"));
      }
    }
    FileCells cells;
    RETURN_IF_ERROR(vtk::AppendFileCells(types_, offsets_, std::move(conn_), std::move(tags), 0, &cells,
                                         [&](int64_t cell, vtk::CellProblem problem, absl::string_view message) {
                                           const size_t c = static_cast<size_t>(cell);
                                           size_t at;
                                           if (problem == vtk::CellProblem::kType) {
                                             at = LocateValue(types_loc_, c);
                                           } else {
                                             at = classic_
                                                      ? LocateValue(cells_loc_, static_cast<size_t>(offsets_[c]) + c)
                                                      : LocateValue(offsets_loc_, c);
                                           }
                                           return Err(at, message);
                                         }));
    return AssembleMeshFile(name_, std::move(coords_), std::move(cells), std::move(data_));
  }

  absl::string_view bytes_;
  absl::string_view name_;
  const ReadOptions& options_;
  TextCursor cur_;
  bool binary_ = false;

  Section section_ = Section::kNone;
  int64_t section_count_ = 0;
  std::pair<int64_t, size_t> cell_data_{0, std::string::npos};  // count, position
  std::pair<int64_t, size_t> point_data_{0, std::string::npos};

  bool have_points_ = false, have_cells_ = false, have_types_ = false, classic_ = true;
  size_t types_pos_ = 0;
  std::vector<double> coords_;
  std::vector<int64_t> offsets_{0};
  std::vector<core::Id> conn_;
  std::vector<int64_t> types_;
  DataLoc cells_loc_, offsets_loc_, conn_loc_, types_loc_;
  std::optional<BlockCandidate> block_;
  FileData data_;
};

void AppendLine(std::string* out, absl::string_view a) {
  out->append(a.data(), a.size());
  out->push_back('\n');
}

}  // namespace

absl::StatusOr<MeshFile> ParseVtkLegacy(absl::string_view bytes, absl::string_view name, const ReadOptions& options) {
  LegacyReader reader(bytes, name, options);
  return reader.Parse();
}

absl::StatusOr<std::string> FormatVtkLegacy(const MeshFile& file, const WriteOptions& options) {
  if (options.encoding == Encoding::kBase64) {
    return absl::InvalidArgumentError("VTK legacy files have no base64 encoding (use ascii or binary)");
  }
  RETURN_IF_ERROR(vtk::CheckWritable(file));
  const bool binary = options.encoding == Encoding::kBinary;
  const core::Mesh& m = file.mesh;
  const int64_t npoints = m.nverts();
  const int64_t ncells = vtk::TotalCells(file);
  const int64_t list_size = vtk::TotalConnectivity(file) + ncells;

  std::string out;
  out.reserve(binary ? static_cast<size_t>(npoints * 24 + list_size * 4 + ncells * 8 + 256)
                     : static_cast<size_t>(npoints * 60 + list_size * 8 + ncells * 8 + 256));
  AppendLine(&out, "# vtk DataFile Version 4.2");
  AppendLine(&out, absl::StrCat("meshadapt ", core::CellTypeName(m.cell_type), " mesh"));
  AppendLine(&out, binary ? "BINARY" : "ASCII");
  AppendLine(&out, "DATASET UNSTRUCTURED_GRID");

  AppendLine(&out, absl::StrCat("POINTS ", npoints, " double"));
  if (binary) {
    vtk::AppendRaw(&out, m.coords.data(), m.coords.size(), /*big_endian=*/true);
    out.push_back('\n');
  } else {
    for (int64_t v = 0; v < npoints; ++v) {
      for (int d = 0; d < 3; ++d) {
        if (d > 0) out.push_back(' ');
        vtk::AppendDouble(&out, m.coords[3 * v + d]);
      }
      out.push_back('\n');
    }
  }

  AppendLine(&out, absl::StrCat("CELLS ", ncells, " ", list_size));
  std::vector<int32_t> types, tags;
  types.reserve(ncells);
  tags.reserve(ncells);
  if (binary) {
    std::vector<int32_t> list;
    list.reserve(list_size);
    vtk::ForEachCell(file, [&](uint8_t type, const core::Id* v, int n, int32_t tag) {
      list.push_back(n);
      list.insert(list.end(), v, v + n);
      types.push_back(type);
      tags.push_back(tag);
    });
    vtk::AppendRaw(&out, list.data(), list.size(), true);
    out.push_back('\n');
  } else {
    vtk::ForEachCell(file, [&](uint8_t type, const core::Id* v, int n, int32_t tag) {
      vtk::AppendInt(&out, n);
      for (int i = 0; i < n; ++i) {
        out.push_back(' ');
        vtk::AppendInt(&out, v[i]);
      }
      out.push_back('\n');
      types.push_back(type);
      tags.push_back(tag);
    });
  }

  auto append_ints = [&](const std::vector<int32_t>& values) {
    if (binary) {
      vtk::AppendRaw(&out, values.data(), values.size(), true);
      out.push_back('\n');
    } else {
      for (int32_t x : values) {
        vtk::AppendInt(&out, x);
        out.push_back('\n');
      }
    }
  };
  AppendLine(&out, absl::StrCat("CELL_TYPES ", ncells));
  append_ints(types);
  AppendLine(&out, absl::StrCat("CELL_DATA ", ncells));
  AppendLine(&out, "SCALARS block_id int 1");
  AppendLine(&out, "LOOKUP_TABLE default");
  append_ints(tags);
  if (file.input_cell.size() == static_cast<size_t>(file.mesh.ncells())) {
    std::vector<int32_t> input_cell(file.input_cell.begin(), file.input_cell.end());
    input_cell.resize(ncells, -1);  // -1 on the lower-dimensional cells
    AppendLine(&out, "SCALARS input_cell int 1");
    AppendLine(&out, "LOOKUP_TABLE default");
    append_ints(input_cell);
  }
  // Named data arrays (MeshFile::cell_data / point_data) as doubles.
  // SCALARS take 1 to 4 components; more go in a FIELD of one array.
  auto append_doubles = [&](const std::string& name, const std::vector<double>& values, int components) {
    if (components <= 4) {
      AppendLine(&out, absl::StrCat("SCALARS ", name, " double ", components));
      AppendLine(&out, "LOOKUP_TABLE default");
    } else {
      AppendLine(&out, "FIELD FieldData 1");
      AppendLine(&out, absl::StrCat(name, " ", components, " ", values.size() / components, " double"));
    }
    if (binary) {
      vtk::AppendRaw(&out, values.data(), values.size(), true);
      out.push_back('\n');
    } else {
      for (double x : values) {
        vtk::AppendDouble(&out, x);
        out.push_back('\n');
      }
    }
  };
  for (const auto& [name, values] : file.cell_data) {
    const int nc = file.Components(false, name);
    std::vector<double> all = values;
    all.resize(static_cast<size_t>(ncells) * nc, std::numeric_limits<double>::quiet_NaN());  // lower cells: NaN
    append_doubles(name, all, nc);
  }
  const bool input_node = file.input_node.size() == static_cast<size_t>(file.mesh.nverts());
  if (input_node || !file.point_data.empty()) AppendLine(&out, absl::StrCat("POINT_DATA ", file.mesh.nverts()));
  if (input_node) {
    AppendLine(&out, "SCALARS input_node int 1");
    AppendLine(&out, "LOOKUP_TABLE default");
    append_ints(std::vector<int32_t>(file.input_node.begin(), file.input_node.end()));
  }
  for (const auto& [name, values] : file.point_data) append_doubles(name, values, file.Components(true, name));
  return out;
}

}  // namespace meshadapt::io
