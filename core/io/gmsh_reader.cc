// SPDX-License-Identifier: Apache-2.0
// Gmsh MSH 2.2 / 4.0 / 4.1 reader, ASCII and binary. Section headers are text lines; in binary files their bodies
// are raw bytes, so one position is shared by a TextCursor (headers, ASCII bodies) and BinaryCursors.
#include <algorithm>
#include <cstdint>
#include <cstring>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "core/io/assemble.h"
#include "core/io/gmsh.h"
#include "core/io/gmsh_types.h"
#include "core/io/io_util.h"
#include "core/status_macros.h"

namespace meshadapt::io {
namespace {

using core::Id;
using core::kMaxId;
using core::kNone;

// Elements per bulk binary read: big enough to amortise the call, small enough to stay in cache.
constexpr size_t kChunk = 1 << 13;
// The fewest bytes an ASCII node ("1\n0 0 0\n") or element can take; bounds counts before allocating.
constexpr size_t kMinAsciiNode = 8;
constexpr size_t kMinAsciiElement = 4;

bool IsSpace(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\f' || c == '\v'; }

absl::string_view Clip(absl::string_view s) { return s.substr(0, 40); }

class Parser {
 public:
  Parser(absl::string_view bytes, absl::string_view name, const ReadOptions& options)
      : bytes_(bytes), name_(name), options_(options), text_(bytes, name) {}

  absl::StatusOr<MeshFile> Parse();

 private:
  // Text access that reports byte offsets instead of lines once the file is known to be binary.
  absl::Status Rebase(absl::Status status, size_t pos) const;
  absl::Status ErrorAt(size_t pos, absl::string_view message) const;
  size_t SkipSpace() {
    text_.AtEnd();
    return text_.pos();
  }
  absl::Status Int(int64_t* out, absl::string_view what) {
    const size_t at = SkipSpace();
    return Rebase(text_.NextInt(out, what), at);
  }
  absl::Status Count(int64_t* out, absl::string_view what);  // a non-negative integer
  absl::Status Double(double* out, absl::string_view what) {
    const size_t at = SkipSpace();
    return Rebase(text_.NextDouble(out, what), at);
  }
  absl::Status Expect(absl::string_view token) {
    const size_t at = SkipSpace();
    return Rebase(text_.Expect(token), at);
  }
  absl::Status EndOfLine(absl::string_view after);  // before binary data: the rest of the line must be blank
  BinaryCursor Binary() const { return BinaryCursor(bytes_, name_, text_.pos(), swap_); }
  size_t Remaining() const { return bytes_.size() - text_.pos(); }

  absl::Status ReadMeshFormat();
  absl::Status SkipSection(absl::string_view section, size_t at);
  absl::Status ReadEntities();
  absl::Status ReadPhysicalNames();
  absl::Status ReadData(bool nodes, absl::string_view section, size_t at);
  absl::Status ReadEntitiesBinary();
  absl::Status ReadNodes22();
  absl::Status ReadNodes41();
  absl::Status ReadNodes41Binary();
  absl::Status ReadNodes40();
  absl::Status ReadNodes40Binary();
  absl::Status FinishNodes(size_t at);
  absl::Status ReadElements22();
  absl::Status ReadElements22Binary();
  absl::Status ReadElements41();
  absl::Status ReadElements41Binary();
  absl::Status UnknownType(size_t at, int64_t type, std::optional<int64_t> first_tag) const;
  absl::Status CheckElementTotal(uint64_t total, size_t at) const {
    if (total <= static_cast<uint64_t>(kMaxId)) return absl::OkStatus();
    return ErrorAt(at, absl::StrCat("the file has ", total, " elements; meshadapt handles at most ", kMaxId));
  }
  absl::Status Physical(int64_t value, size_t at, int32_t* out) const;
  int32_t EntityPhysical(int64_t dim, int64_t tag);
  // Gmsh 4.8 itself writes a too-large total when it saves nodes of entities without a physical group, and
  // the blocks are what the data follows, so a short total is only worth a warning.
  void NodeCountWarning(uint64_t total, uint64_t seen) {
    warnings_.push_back(absl::StrCat(name_, ": the $Nodes header says ", total, " nodes, but its blocks hold ", seen));
  }
  absl::Status UndefinedNode(size_t at, int64_t element, int64_t node) const {
    return ErrorAt(at, absl::StrCat("element ", element, " references node tag ", node,
                                    ", which the $Nodes section does not define"));
  }

  absl::string_view bytes_;
  absl::string_view name_;
  const ReadOptions& options_;
  TextCursor text_;
  bool binary_ = false;
  bool swap_ = false;
  int version_ = 0;  // 22, 40 or 41
  bool have_entities_ = false;
  std::map<std::pair<int, int>, int32_t> entity_physical_;  // (dim, entity tag) -> first physical tag
  std::set<std::pair<int, int>> missing_entities_;
  core::PhysicalNames physical_names_;
  std::vector<int64_t> node_tags_;
  std::vector<double> coords_;
  std::optional<NodeTagMap> nodes_;
  bool have_elements_ = false;
  FileCells cells_;
  FileData data_;
  std::vector<std::string> warnings_;
};

absl::Status Parser::Rebase(absl::Status status, size_t pos) const {
  if (status.ok() || !binary_) return status;
  // TextCursor said "name:line: ..."; in a binary file the byte offset is what helps.
  absl::string_view message = status.message();
  const std::string prefix = absl::StrCat(name_, ":", text_.LineAt(pos), ": ");
  if (absl::StartsWith(message, prefix)) message.remove_prefix(prefix.size());
  return BinaryCursor(bytes_, name_).ErrorAt(pos, message);
}

absl::Status Parser::ErrorAt(size_t pos, absl::string_view message) const {
  return binary_ ? BinaryCursor(bytes_, name_).ErrorAt(pos, message) : text_.ErrorAt(pos, message);
}

absl::Status Parser::Count(int64_t* out, absl::string_view what) {
  const size_t at = SkipSpace();
  RETURN_IF_ERROR(Int(out, what));
  if (*out < 0) return ErrorAt(at, absl::StrCat(what, " is ", *out, "; expected a non-negative count"));
  return absl::OkStatus();
}

absl::Status Parser::EndOfLine(absl::string_view after) {
  const size_t at = text_.pos();
  absl::string_view rest = text_.RestOfLine();
  if (!absl::StripAsciiWhitespace(rest).empty()) {
    return ErrorAt(at, absl::StrCat("expected the end of the line after ", after, ", found '", Clip(rest), "'"));
  }
  return absl::OkStatus();
}

absl::Status Parser::ReadMeshFormat() {
  RETURN_IF_ERROR(Expect("$MeshFormat"));
  const size_t at = SkipSpace();
  const absl::string_view version_token = text_.PeekToken();
  double version = 0;
  RETURN_IF_ERROR(Double(&version, "MSH version"));
  if (version == 2.2) {
    version_ = 22;
  } else if (version == 4.1) {
    version_ = 41;
  } else if (version == 4.0) {  // Gmsh 4.0 writes "4"
    version_ = 40;
  } else {
    return ErrorAt(at, absl::StrCat("unsupported MSH version '", Clip(version_token),
                                    "'; meshadapt reads versions 2.2, 4.0 and 4.1 (Gmsh option Mesh.MshFileVersion)"));
  }
  const size_t type_at = SkipSpace();
  int64_t file_type = 0, data_size = 0;
  RETURN_IF_ERROR(Int(&file_type, "file type (0 for ASCII, 1 for binary)"));
  if (file_type != 0 && file_type != 1) {
    return ErrorAt(type_at, absl::StrCat("file type is ", file_type, "; expected 0 (ASCII) or 1 (binary)"));
  }
  const size_t size_at = SkipSpace();
  RETURN_IF_ERROR(Int(&data_size, "data size"));
  if (file_type == 1) {
    if (data_size != 8) {
      return ErrorAt(size_at, absl::StrCat("data size is ", data_size,
                                           "; meshadapt reads binary files with 8-byte doubles and size_t only"));
    }
    RETURN_IF_ERROR(EndOfLine("the MSH format line"));
    binary_ = true;
    BinaryCursor bin = Binary();
    int32_t one = 0;
    RETURN_IF_ERROR(bin.Read(&one, "the endianness check (binary integer 1)"));
    if (one == 0x01000000) {
      swap_ = true;
    } else if (one != 1) {
      return bin.ErrorAt(text_.pos(), absl::StrCat("expected the binary integer 1 (endianness check), found ", one));
    }
    text_.set_pos(bin.pos());
  }
  return Expect("$EndMeshFormat");
}

// Always text, in both encodings: a count, then `dim tag "name"` per line.
absl::Status Parser::ReadPhysicalNames() {
  int64_t n = 0;
  RETURN_IF_ERROR(Count(&n, "number of physical names"));
  for (int64_t i = 0; i < n; ++i) {
    int64_t dim = 0, tag = 0;
    RETURN_IF_ERROR(Int(&dim, "physical name dimension"));
    const size_t tag_at = SkipSpace();
    RETURN_IF_ERROR(Int(&tag, "physical tag"));
    int32_t physical = 0;
    RETURN_IF_ERROR(Physical(tag, tag_at, &physical));
    const size_t at = SkipSpace();
    absl::string_view rest = text_.RestOfLine();
    while (!rest.empty() && IsSpace(rest.back())) rest.remove_suffix(1);
    if (rest.size() < 2 || rest.front() != '"' || rest.back() != '"') {
      return ErrorAt(at, "expected a quoted physical name");
    }
    physical_names_[{static_cast<int>(dim), physical}] = std::string(rest.substr(1, rest.size() - 2));
  }
  return Expect("$EndPhysicalNames");
}

// $NodeData / $ElementData: string tags (the first is the name), real tags, integer tags (time step,
// components, count), always text; then `tag value` entries (binary files: a 4-byte tag and a double).
// Only kept arrays (ReadOptions::ForArray) are read, at the requested time step (else the last section of
// that name wins, and with all_time_steps each step's section is kept too); entries the section does not
// list stay NaN (refused later as a size).
absl::Status Parser::ReadData(bool nodes, absl::string_view section, size_t at) {
  const size_t start = text_.pos();
  int64_t nstrings = 0;
  RETURN_IF_ERROR(Count(&nstrings, "number of string tags"));
  std::string name;
  for (int64_t i = 0; i < nstrings; ++i) {
    SkipSpace();
    absl::string_view rest = absl::StripAsciiWhitespace(text_.RestOfLine());
    if (rest.size() >= 2 && rest.front() == '"' && rest.back() == '"') rest = rest.substr(1, rest.size() - 2);
    if (i == 0) name = std::string(rest);
  }
  (nodes ? data_.point_names : data_.cell_names).insert(name);
  if (!options_.Keeps(name)) {
    text_.set_pos(start);
    return SkipSection(section, at);
  }
  int64_t nreals = 0, nints = 0;
  RETURN_IF_ERROR(Count(&nreals, "number of real tags"));
  double time = 0;
  for (int64_t i = 0; i < nreals; ++i) {
    double real = 0;
    RETURN_IF_ERROR(Double(&real, "real tag"));
    if (i == 0) time = real;
  }
  RETURN_IF_ERROR(Count(&nints, "number of integer tags"));
  std::vector<int64_t> ints(static_cast<size_t>(std::min<int64_t>(nints, 16)));
  for (int64_t i = 0; i < nints; ++i) {
    int64_t v = 0;
    RETURN_IF_ERROR(Int(&v, "integer tag"));
    if (i < 16) ints[static_cast<size_t>(i)] = v;
  }
  if (ints.size() < 3) return ErrorAt(at, absl::StrCat(section, " ", name, ": expected 3 integer tags"));
  if (options_.time_step >= 0 && ints[0] != options_.time_step) {
    text_.set_pos(start);
    return SkipSection(section, at);
  }
  switch (options_.ForArray(name, ints[1])) {
    case ReadOptions::Action::kRead:
      break;
    case ReadOptions::Action::kSkip:
      text_.set_pos(start);
      return SkipSection(section, at);
    case ReadOptions::Action::kRefuse:
      return ErrorAt(at, absl::StrCat(section, " ", name, ": ", ints[1], " components; expected 1",
                                      options_.vector_arrays ? absl::StrCat(" to ", kMaxComponents) : ""));
  }
  const int ncomp = static_cast<int>(ints[1]);
  const int64_t count = ints[2];
  if (count < 0 || static_cast<uint64_t>(count) > Remaining() / (binary_ ? 4 + 8 * ncomp : 2 * ncomp + 2)) {
    return ErrorAt(at, absl::StrCat(section, " ", name, ": ", count, " entries do not fit the file"));
  }
  if (nodes ? !nodes_ : !have_elements_) {
    return ErrorAt(at, absl::StrCat(section, " comes before ", nodes ? "$Nodes" : "$Elements"));
  }
  std::optional<NodeTagMap> element_map;
  if (!nodes) {
    ASSIGN_OR_RETURN(element_map, NodeTagMap::Build(cells_.ids));
  }
  const NodeTagMap& map = nodes ? *nodes_ : *element_map;
  std::vector<double>& values = (nodes ? data_.point : data_.cell)[name];
  values.assign((nodes ? coords_.size() / 3 : cells_.ids.size()) * ncomp, std::numeric_limits<double>::quiet_NaN());
  if (ncomp != 1) (nodes ? data_.point_components : data_.cell_components)[name] = ncomp;
  const auto undefined = [&](size_t tag_at, int64_t tag) {
    return ErrorAt(tag_at, absl::StrCat(section, " ", name, ": ", nodes ? "node" : "element", " tag ", tag,
                                        " is not defined"));
  };
  if (binary_) {
    RETURN_IF_ERROR(EndOfLine("the integer tags"));
    BinaryCursor bin = Binary();
    for (int64_t i = 0; i < count; ++i) {
      const size_t tag_at = bin.pos();
      int32_t tag = 0;
      RETURN_IF_ERROR(bin.Read(&tag, nodes ? "node tag" : "element tag"));
      const core::Id index = map.Find(tag);
      if (index == kNone) return undefined(tag_at, tag);
      for (int j = 0; j < ncomp; ++j) {
        double v = 0;
        RETURN_IF_ERROR(bin.Read(&v, "value"));
        values[static_cast<size_t>(index) * ncomp + j] = v;
      }
    }
    text_.set_pos(bin.pos());
  } else {
    for (int64_t i = 0; i < count; ++i) {
      const size_t tag_at = SkipSpace();
      int64_t tag = 0;
      RETURN_IF_ERROR(Int(&tag, nodes ? "node tag" : "element tag"));
      const core::Id index = map.Find(tag);
      if (index == kNone) return undefined(tag_at, tag);
      for (int j = 0; j < ncomp; ++j) {
        double v = 0;
        RETURN_IF_ERROR(Double(&v, "value"));
        values[static_cast<size_t>(index) * ncomp + j] = v;
      }
    }
  }
  if (options_.all_time_steps && options_.time_step < 0) {
    FileData::Step& step = data_.steps[ints[0]];
    step.time = time;
    (nodes ? step.point : step.cell)[name] = values;
  }
  return Expect(absl::StrCat("$End", section.substr(1)));
}

absl::Status Parser::SkipSection(absl::string_view section, size_t at) {
  const std::string end = absl::StrCat("$End", section.substr(1));
  size_t p = text_.pos();
  while (true) {
    p = bytes_.find(end, p);
    if (p == absl::string_view::npos) {
      return ErrorAt(at, absl::StrCat("section ", Clip(section), " has no ", Clip(end)));
    }
    const size_t after = p + end.size();
    // The marker must be a whole line of its own: binary payloads may contain the same bytes.
    if (bytes_[p - 1] == '\n' && (after == bytes_.size() || IsSpace(bytes_[after]))) {
      text_.set_pos(after);
      return absl::OkStatus();
    }
    p = after;
  }
}

absl::Status Parser::Physical(int64_t value, size_t at, int32_t* out) const {
  if (value <= INT32_MIN || value > INT32_MAX) {
    return ErrorAt(at, absl::StrCat("physical tag ", value, " does not fit a 32-bit integer"));
  }
  *out = static_cast<int32_t>(value);
  return absl::OkStatus();
}

absl::Status Parser::ReadEntities() {
  if (have_entities_) return ErrorAt(text_.pos(), "second $Entities section");
  have_entities_ = true;
  if (binary_) return ReadEntitiesBinary();
  int64_t counts[4];
  RETURN_IF_ERROR(Count(&counts[0], "number of point entities"));
  RETURN_IF_ERROR(Count(&counts[1], "number of curve entities"));
  RETURN_IF_ERROR(Count(&counts[2], "number of surface entities"));
  RETURN_IF_ERROR(Count(&counts[3], "number of volume entities"));
  for (int dim = 0; dim < 4; ++dim) {
    for (int64_t i = 0; i < counts[dim]; ++i) {
      int64_t tag = 0, nphys = 0, nbound = 0, value = 0;
      double box = 0;
      const size_t at = SkipSpace();
      RETURN_IF_ERROR(Int(&tag, "entity tag"));
      if (tag < INT32_MIN || tag > INT32_MAX) return ErrorAt(at, absl::StrCat("entity tag ", tag, " is out of range"));
      // MSH 4.1 gives a point its coordinates; 4.0 a (degenerate) box.
      for (int k = 0; k < (dim == 0 && version_ == 41 ? 3 : 6); ++k) {
        RETURN_IF_ERROR(Double(&box, "entity bounding box coordinate"));
      }
      RETURN_IF_ERROR(Count(&nphys, "number of physical tags"));
      int32_t first = 0;
      for (int64_t k = 0; k < nphys; ++k) {
        const size_t tag_at = SkipSpace();
        RETURN_IF_ERROR(Int(&value, "physical tag"));
        if (k == 0) RETURN_IF_ERROR(Physical(value, tag_at, &first));
      }
      if (dim > 0) {
        RETURN_IF_ERROR(Count(&nbound, "number of bounding entities"));
        for (int64_t k = 0; k < nbound; ++k) RETURN_IF_ERROR(Int(&value, "bounding entity tag"));
      }
      // Gmsh writes -p for an entity that belongs to physical group p with reversed orientation.
      entity_physical_.emplace(std::make_pair(dim, static_cast<int>(tag)), first < 0 ? -first : first);
    }
  }
  return Expect("$EndEntities");
}

absl::Status Parser::ReadEntitiesBinary() {
  RETURN_IF_ERROR(EndOfLine("$Entities"));
  BinaryCursor bin = Binary();
  uint64_t counts[4];
  RETURN_IF_ERROR(bin.ReadArray(counts, 4, "entity counts"));
  for (int dim = 0; dim < 4; ++dim) {
    // Nothing is allocated per entity; Read / Skip stop a garbage count at the end of the file.
    for (uint64_t i = 0; i < counts[dim]; ++i) {
      int32_t tag = 0, first = 0;
      double box[6];
      uint64_t nphys = 0, nbound = 0;
      RETURN_IF_ERROR(bin.Read(&tag, "entity tag"));
      RETURN_IF_ERROR(bin.ReadArray(box, dim == 0 && version_ == 41 ? 3 : 6, "entity bounding box"));
      RETURN_IF_ERROR(bin.Read(&nphys, "number of physical tags"));
      if (nphys > 0) {
        RETURN_IF_ERROR(bin.Read(&first, "physical tag"));
        if (nphys - 1 > bin.remaining() / 4) return bin.Error("file ends inside the physical tags of an entity");
        RETURN_IF_ERROR(bin.Skip((nphys - 1) * 4, "physical tags"));
      }
      if (dim > 0) {
        RETURN_IF_ERROR(bin.Read(&nbound, "number of bounding entities"));
        if (nbound > bin.remaining() / 4) return bin.Error("file ends inside the bounding entities of an entity");
        RETURN_IF_ERROR(bin.Skip(nbound * 4, "bounding entity tags"));
      }
      if (first == INT32_MIN) return bin.Error("physical tag -2147483648 is out of range");
      entity_physical_.emplace(std::make_pair(dim, static_cast<int>(tag)), first < 0 ? -first : first);
    }
  }
  text_.set_pos(bin.pos());
  return Expect("$EndEntities");
}

absl::Status Parser::FinishNodes(size_t at) {
  if (node_tags_.size() > static_cast<size_t>(kMaxId)) {
    return ErrorAt(at, absl::StrCat("the file has ", node_tags_.size(), " nodes; meshadapt handles at most ", kMaxId));
  }
  absl::StatusOr<NodeTagMap> map = NodeTagMap::Build(node_tags_);
  if (!map.ok()) return ErrorAt(at, map.status().message());
  nodes_ = *std::move(map);
  std::vector<int64_t>().swap(node_tags_);  // the map holds what is needed
  return absl::OkStatus();
}

absl::Status Parser::ReadNodes22() {
  const size_t at = text_.pos();
  if (binary_) RETURN_IF_ERROR(EndOfLine("$Nodes"));
  int64_t n = 0;
  const size_t count_at = SkipSpace();
  RETURN_IF_ERROR(Count(&n, "number of nodes"));
  if (!binary_) {
    if (static_cast<uint64_t>(n) > Remaining() / kMinAsciiNode) {
      return ErrorAt(count_at, absl::StrCat("$Nodes says ", n, " nodes, more than the rest of the file can hold"));
    }
    node_tags_.reserve(n);
    coords_.reserve(3 * n);
    for (int64_t i = 0; i < n; ++i) {
      int64_t tag = 0;
      double xyz[3];
      RETURN_IF_ERROR(Int(&tag, "node tag"));
      RETURN_IF_ERROR(Double(&xyz[0], "node x coordinate"));
      RETURN_IF_ERROR(Double(&xyz[1], "node y coordinate"));
      RETURN_IF_ERROR(Double(&xyz[2], "node z coordinate"));
      node_tags_.push_back(tag);
      coords_.insert(coords_.end(), xyz, xyz + 3);
    }
  } else {
    RETURN_IF_ERROR(EndOfLine("the number of nodes"));
    // Each node is a 4-byte tag and three doubles, packed.
    constexpr size_t kNodeBytes = 4 + 3 * 8;
    BinaryCursor bin = Binary();
    if (static_cast<uint64_t>(n) > bin.remaining() / kNodeBytes) {
      return bin.Error(absl::StrCat("file ends inside $Nodes: ", n, " nodes of ", kNodeBytes, " bytes each, ",
                                    bin.remaining(), " bytes left"));
    }
    node_tags_.resize(n);
    coords_.resize(3 * n);
    const char* p = bytes_.data() + bin.pos();
    for (int64_t i = 0; i < n; ++i, p += kNodeBytes) {
      int32_t tag;
      std::memcpy(&tag, p, 4);
      std::memcpy(&coords_[3 * i], p + 4, 24);
      if (swap_) {
        BinaryCursor::SwapBytes(&tag);
        for (int k = 0; k < 3; ++k) BinaryCursor::SwapBytes(&coords_[3 * i + k]);
      }
      node_tags_[i] = tag;
    }
    RETURN_IF_ERROR(bin.Skip(n * kNodeBytes, "node data"));
    text_.set_pos(bin.pos());
  }
  RETURN_IF_ERROR(Expect("$EndNodes"));
  return FinishNodes(at);
}

absl::Status Parser::ReadNodes41() {
  const size_t at = text_.pos();
  if (binary_) return ReadNodes41Binary();
  int64_t nblocks = 0, total = 0, min_tag = 0, max_tag = 0;
  RETURN_IF_ERROR(Count(&nblocks, "number of node blocks"));
  const size_t total_at = SkipSpace();
  RETURN_IF_ERROR(Count(&total, "number of nodes"));
  RETURN_IF_ERROR(Int(&min_tag, "minimum node tag"));
  RETURN_IF_ERROR(Int(&max_tag, "maximum node tag"));
  if (static_cast<uint64_t>(total) > Remaining() / kMinAsciiNode) {
    return ErrorAt(total_at, absl::StrCat("$Nodes says ", total, " nodes, more than the rest of the file can hold"));
  }
  node_tags_.reserve(total);
  coords_.reserve(3 * total);
  int64_t seen = 0;
  for (int64_t b = 0; b < nblocks; ++b) {
    const size_t block_at = SkipSpace();
    int64_t dim = 0, entity = 0, parametric = 0, n = 0;
    RETURN_IF_ERROR(Int(&dim, "node block entity dimension"));
    RETURN_IF_ERROR(Int(&entity, "node block entity tag"));
    RETURN_IF_ERROR(Int(&parametric, "node block parametric flag"));
    RETURN_IF_ERROR(Count(&n, "number of nodes in the block"));
    if (dim < 0 || dim > 3) return ErrorAt(block_at, absl::StrCat("node block entity dimension ", dim, " is not 0-3"));
    if (parametric != 0 && parametric != 1) {
      return ErrorAt(block_at, absl::StrCat("node block parametric flag is ", parametric, "; expected 0 or 1"));
    }
    if (n > total - seen) {
      return ErrorAt(block_at, absl::StrCat("node block holds ", n, " nodes, but the $Nodes header says ", total,
                                            " in all and ", seen, " came before"));
    }
    const int extra = parametric ? static_cast<int>(dim) : 0;  // u, v, w after x y z
    for (int64_t i = 0; i < n; ++i) {
      int64_t tag = 0;
      RETURN_IF_ERROR(Int(&tag, "node tag"));
      node_tags_.push_back(tag);
    }
    for (int64_t i = 0; i < n; ++i) {
      double xyz[3], uvw;
      RETURN_IF_ERROR(Double(&xyz[0], "node x coordinate"));
      RETURN_IF_ERROR(Double(&xyz[1], "node y coordinate"));
      RETURN_IF_ERROR(Double(&xyz[2], "node z coordinate"));
      for (int k = 0; k < extra; ++k) RETURN_IF_ERROR(Double(&uvw, "node parametric coordinate"));
      coords_.insert(coords_.end(), xyz, xyz + 3);
    }
    seen += n;
  }
  if (seen != total) NodeCountWarning(total, seen);
  RETURN_IF_ERROR(Expect("$EndNodes"));
  return FinishNodes(at);
}

absl::Status Parser::ReadNodes41Binary() {
  const size_t at = text_.pos();
  RETURN_IF_ERROR(EndOfLine("$Nodes"));
  BinaryCursor bin = Binary();
  const size_t header_at = bin.pos();
  uint64_t header[4];  // blocks, nodes, min tag, max tag
  RETURN_IF_ERROR(bin.ReadArray(header, 4, "the $Nodes header"));
  const uint64_t nblocks = header[0], total = header[1];
  constexpr size_t kBlockHeader = 3 * 4 + 8;
  if (total > bin.remaining() / 32) {  // a tag and three doubles per node
    return bin.ErrorAt(header_at, absl::StrCat("$Nodes says ", total, " nodes, more than the ", bin.remaining(),
                                               " bytes left can hold"));
  }
  if (nblocks > bin.remaining() / kBlockHeader) {
    return bin.ErrorAt(header_at, absl::StrCat("$Nodes says ", nblocks, " blocks, more than the ", bin.remaining(),
                                               " bytes left can hold"));
  }
  node_tags_.reserve(total);
  coords_.reserve(3 * total);
  uint64_t seen = 0;
  std::vector<double> with_params;
  for (uint64_t b = 0; b < nblocks; ++b) {
    const size_t block_at = bin.pos();
    int32_t head[3];  // entity dim, entity tag, parametric
    uint64_t n = 0;
    RETURN_IF_ERROR(bin.ReadArray(head, 3, "node block header"));
    RETURN_IF_ERROR(bin.Read(&n, "number of nodes in the block"));
    if (head[0] < 0 || head[0] > 3) {
      return bin.ErrorAt(block_at, absl::StrCat("node block entity dimension ", head[0], " is not 0-3"));
    }
    if (head[2] != 0 && head[2] != 1) {
      return bin.ErrorAt(block_at, absl::StrCat("node block parametric flag is ", head[2], "; expected 0 or 1"));
    }
    if (n > total - seen) {
      return bin.ErrorAt(block_at, absl::StrCat("node block holds ", n, " nodes, but the $Nodes header says ", total,
                                                " in all and ", seen, " came before"));
    }
    // Per node: x y z, then u (v, w) for parametric nodes of curves (surfaces, volumes).
    const size_t per_node = 3 + (head[2] ? static_cast<size_t>(head[0]) : 0);
    if (n > bin.remaining() / (8 + 8 * per_node)) {
      return bin.Error(absl::StrCat("file ends inside a node block: ", n, " nodes of ", 8 + 8 * per_node,
                                    " bytes each, ", bin.remaining(), " bytes left"));
    }
    if (n == 0) continue;  // (ReadArray into an empty vector's null data() would be a null memcpy)
    const size_t old = node_tags_.size();
    node_tags_.resize(old + n);
    RETURN_IF_ERROR(bin.ReadArray(node_tags_.data() + old, n, "node tags"));
    coords_.resize(3 * (old + n));
    if (per_node == 3) {
      RETURN_IF_ERROR(bin.ReadArray(coords_.data() + 3 * old, 3 * n, "node coordinates"));
    } else {
      with_params.resize(per_node * n);
      RETURN_IF_ERROR(bin.ReadArray(with_params.data(), per_node * n, "node coordinates"));
      for (size_t i = 0; i < n; ++i) std::memcpy(&coords_[3 * (old + i)], &with_params[per_node * i], 24);
    }
    seen += n;
  }
  if (seen != total) NodeCountWarning(total, seen);
  text_.set_pos(bin.pos());
  RETURN_IF_ERROR(Expect("$EndNodes"));
  return FinishNodes(at);
}

absl::Status Parser::UnknownType(size_t at, int64_t type, std::optional<int64_t> first_tag) const {
  return ErrorAt(at, absl::StrCat("element ", first_tag ? absl::StrCat(*first_tag) : "block", " has Gmsh type ", type,
                                  " (", gmsh::UnsupportedTypeName(type),
                                  "); meshadapt reads first-order points, lines, triangles, quadrangles, tetrahedra, "
                                  "hexahedra, prisms and pyramids (types 1-7 and 15)"));
}

int32_t Parser::EntityPhysical(int64_t dim, int64_t tag) {
  if (!have_entities_) return 0;
  const std::pair<int, int> key(static_cast<int>(dim), static_cast<int>(tag));
  auto it = entity_physical_.find(key);
  if (it != entity_physical_.end()) return it->second;
  missing_entities_.insert(key);
  return 0;
}

absl::Status Parser::ReadElements22() {
  if (binary_) return ReadElements22Binary();
  int64_t n = 0;
  const size_t count_at = SkipSpace();
  RETURN_IF_ERROR(Count(&n, "number of elements"));
  if (static_cast<uint64_t>(n) > Remaining() / kMinAsciiElement) {
    return ErrorAt(count_at, absl::StrCat("$Elements says ", n, " elements, more than the rest of the file can hold"));
  }
  RETURN_IF_ERROR(CheckElementTotal(n, count_at));
  cells_.Reserve(n, 0);
  for (int64_t i = 0; i < n; ++i) {
    int64_t id = 0, type = 0, ntags = 0, value = 0;
    RETURN_IF_ERROR(Int(&id, "element tag"));
    const size_t type_at = SkipSpace();
    RETURN_IF_ERROR(Int(&type, "element type"));
    const std::optional<ElementKind> kind = gmsh::KindOfType(type);
    if (!kind) return UnknownType(type_at, type, id);
    RETURN_IF_ERROR(Count(&ntags, "number of element tags"));
    int32_t physical = 0;
    for (int64_t t = 0; t < ntags; ++t) {
      const size_t tag_at = SkipSpace();
      RETURN_IF_ERROR(Int(&value, "element tag (physical, elementary, ...)"));
      if (t == 0) RETURN_IF_ERROR(Physical(value, tag_at, &physical));
    }
    for (int j = 0; j < ElementKindVerts(*kind); ++j) {
      RETURN_IF_ERROR(Int(&value, "element node tag"));
      const Id v = nodes_->Find(value);
      if (v == kNone) return UndefinedNode(text_.pos() - 1, id, value);
      cells_.verts.push_back(v);
    }
    cells_.kinds.push_back(*kind);
    cells_.tags.push_back(physical);
    cells_.ids.push_back(id);
  }
  return Expect("$EndElements");
}

absl::Status Parser::ReadElements22Binary() {
  RETURN_IF_ERROR(EndOfLine("$Elements"));
  int64_t n = 0;
  RETURN_IF_ERROR(Count(&n, "number of elements"));
  RETURN_IF_ERROR(EndOfLine("the number of elements"));
  BinaryCursor bin = Binary();
  if (static_cast<uint64_t>(n) > bin.remaining() / 8) {  // at least a tag and one node each
    return bin.Error(
        absl::StrCat("$Elements says ", n, " elements, more than the ", bin.remaining(), " bytes left can hold"));
  }
  RETURN_IF_ERROR(CheckElementTotal(n, bin.pos()));
  cells_.Reserve(n, 0);
  std::vector<int32_t> buf;
  int64_t seen = 0;
  while (seen < n) {
    // A run of elements of one type and tag count: header (type, count, ntags), then per element
    // tag, ntags tags, nodes; all 4-byte ints.
    const size_t block_at = bin.pos();
    int32_t head[3];
    RETURN_IF_ERROR(bin.ReadArray(head, 3, "element block header (type, count, number of tags)"));
    const std::optional<ElementKind> kind = gmsh::KindOfType(head[0]);
    if (!kind) {
      std::optional<int64_t> first;
      int32_t tag;
      if (head[1] > 0 && bin.Read(&tag, "element tag").ok()) first = tag;
      return UnknownType(block_at, head[0], first);
    }
    if (head[1] <= 0 || head[1] > n - seen) {
      return bin.ErrorAt(block_at, absl::StrCat("element block holds ", head[1], " elements; expected 1 to ", n - seen,
                                                " (the $Elements count not yet read)"));
    }
    if (head[2] < 0) return bin.ErrorAt(block_at, absl::StrCat("element block has ", head[2], " tags per element"));
    const int nv = ElementKindVerts(*kind);
    const size_t per = 1 + static_cast<size_t>(head[2]) + nv;
    const size_t count = static_cast<size_t>(head[1]);
    if (count > bin.remaining() / (4 * per)) {
      return bin.Error(absl::StrCat("file ends inside an element block: ", count, " elements of ", per * 4,
                                    " bytes each, ", bin.remaining(), " bytes left"));
    }
    const size_t first_cell = cells_.ids.size(), first_vert = cells_.verts.size();
    cells_.kinds.insert(cells_.kinds.end(), count, *kind);
    cells_.ids.resize(first_cell + count);
    cells_.tags.resize(first_cell + count);
    cells_.verts.resize(first_vert + count * nv);
    const size_t node0 = 1 + static_cast<size_t>(head[2]);  // offset of the nodes in an element record
    for (size_t start = 0; start < count; start += kChunk) {
      const size_t k = std::min(kChunk, count - start);
      const size_t chunk_at = bin.pos();
      buf.resize(k * per);
      RETURN_IF_ERROR(bin.ReadArray(buf.data(), k * per, "element data"));
      for (size_t e = 0; e < k; ++e) {
        const int32_t* r = &buf[e * per];
        const size_t c = first_cell + start + e;
        cells_.ids[c] = r[0];
        cells_.tags[c] = head[2] > 0 ? r[1] : 0;
        Id* out = &cells_.verts[first_vert + (start + e) * nv];
        for (int j = 0; j < nv; ++j) {
          const Id v = nodes_->Find(r[node0 + j]);
          if (v == kNone) return UndefinedNode(chunk_at + 4 * (e * per + node0 + j), r[0], r[node0 + j]);
          out[j] = v;
        }
      }
    }
    seen += head[1];
  }
  text_.set_pos(bin.pos());
  return Expect("$EndElements");
}

absl::Status Parser::ReadElements41() {
  if (binary_) return ReadElements41Binary();
  int64_t nblocks = 0, total = 0, min_tag = 0, max_tag = 0;
  RETURN_IF_ERROR(Count(&nblocks, "number of element blocks"));
  const size_t total_at = SkipSpace();
  RETURN_IF_ERROR(Count(&total, "number of elements"));
  if (version_ == 41) {  // MSH 4.0 has no min / max tags
    RETURN_IF_ERROR(Int(&min_tag, "minimum element tag"));
    RETURN_IF_ERROR(Int(&max_tag, "maximum element tag"));
  }
  if (static_cast<uint64_t>(total) > Remaining() / kMinAsciiElement) {
    return ErrorAt(total_at,
                   absl::StrCat("$Elements says ", total, " elements, more than the rest of the file can hold"));
  }
  RETURN_IF_ERROR(CheckElementTotal(total, total_at));
  cells_.Reserve(total, 0);
  int64_t seen = 0;
  for (int64_t b = 0; b < nblocks; ++b) {
    const size_t block_at = SkipSpace();
    int64_t dim = 0, entity = 0, type = 0, n = 0;
    if (version_ == 41) {
      RETURN_IF_ERROR(Int(&dim, "element block entity dimension"));
      RETURN_IF_ERROR(Int(&entity, "element block entity tag"));
    } else {  // MSH 4.0: tag first
      RETURN_IF_ERROR(Int(&entity, "element block entity tag"));
      RETURN_IF_ERROR(Int(&dim, "element block entity dimension"));
    }
    const size_t type_at = SkipSpace();
    RETURN_IF_ERROR(Int(&type, "element type"));
    RETURN_IF_ERROR(Count(&n, "number of elements in the block"));
    const std::optional<ElementKind> kind = gmsh::KindOfType(type);
    if (!kind) {
      int64_t first = 0;
      return UnknownType(type_at, type, n > 0 && Int(&first, "element tag").ok() ? std::optional(first) : std::nullopt);
    }
    if (n > total - seen) {
      return ErrorAt(block_at, absl::StrCat("element block holds ", n, " elements, but the $Elements header says ",
                                            total, " in all and ", seen, " came before"));
    }
    const int nv = ElementKindVerts(*kind);
    if (static_cast<uint64_t>(n) > Remaining() / (2 * (1 + nv))) {  // 1 + nv tokens of 2 bytes or more each
      return ErrorAt(block_at, absl::StrCat("element block says ", n,
                                            " elements, more than the rest of the file can "
                                            "hold"));
    }
    const int32_t physical = EntityPhysical(dim, entity);
    cells_.verts.reserve(cells_.verts.size() + static_cast<size_t>(n) * nv);
    for (int64_t i = 0; i < n; ++i) {
      int64_t id = 0, tag = 0;
      RETURN_IF_ERROR(Int(&id, "element tag"));
      for (int j = 0; j < nv; ++j) {
        RETURN_IF_ERROR(Int(&tag, "element node tag"));
        const Id v = nodes_->Find(tag);
        if (v == kNone) return UndefinedNode(text_.pos() - 1, id, tag);
        cells_.verts.push_back(v);
      }
      cells_.ids.push_back(id);
    }
    cells_.kinds.insert(cells_.kinds.end(), n, *kind);
    cells_.tags.insert(cells_.tags.end(), n, physical);
    seen += n;
  }
  if (seen != total) {
    return ErrorAt(SkipSpace(),
                   absl::StrCat("the $Elements header says ", total, " elements, but its blocks hold ", seen));
  }
  return Expect("$EndElements");
}

// MSH 4.1 and 4.0 (binary): 4.0's header has no min / max tags, its block headers give the entity tag
// before the dimension, and its element and node tags are 4-byte ints instead of size_t.
absl::Status Parser::ReadElements41Binary() {
  const bool v40 = version_ == 40;
  const size_t tag_bytes = v40 ? 4 : 8;
  RETURN_IF_ERROR(EndOfLine("$Elements"));
  BinaryCursor bin = Binary();
  const size_t header_at = bin.pos();
  uint64_t header[4] = {0, 0, 0, 0};  // blocks, elements[, min tag, max tag]
  RETURN_IF_ERROR(bin.ReadArray(header, v40 ? 2 : 4, "the $Elements header"));
  const uint64_t nblocks = header[0], total = header[1];
  constexpr size_t kBlockHeader = 3 * 4 + 8;
  if (total > bin.remaining() / (2 * tag_bytes)) {  // at least a tag and one node each
    return bin.ErrorAt(header_at, absl::StrCat("$Elements says ", total, " elements, more than the ", bin.remaining(),
                                               " bytes left can hold"));
  }
  if (nblocks > bin.remaining() / kBlockHeader) {
    return bin.ErrorAt(header_at, absl::StrCat("$Elements says ", nblocks, " blocks, more than the ", bin.remaining(),
                                               " bytes left can hold"));
  }
  RETURN_IF_ERROR(CheckElementTotal(total, header_at));
  cells_.Reserve(total, 0);
  std::vector<uint64_t> buf;
  std::vector<int32_t> buf40;
  uint64_t seen = 0;
  for (uint64_t b = 0; b < nblocks; ++b) {
    const size_t block_at = bin.pos();
    int32_t head[3];  // entity dim, entity tag (4.0: tag, dim), element type
    uint64_t n = 0;
    RETURN_IF_ERROR(bin.ReadArray(head, 3, "element block header"));
    RETURN_IF_ERROR(bin.Read(&n, "number of elements in the block"));
    if (v40) std::swap(head[0], head[1]);
    const std::optional<ElementKind> kind = gmsh::KindOfType(head[2]);
    if (!kind) {
      std::optional<int64_t> first;
      uint64_t tag = 0;
      int32_t tag40 = 0;
      if (n > 0 && (v40 ? bin.Read(&tag40, "element tag") : bin.Read(&tag, "element tag")).ok()) {
        first = v40 ? tag40 : static_cast<int64_t>(tag);
      }
      return UnknownType(block_at, head[2], first);
    }
    if (n > total - seen) {
      return bin.ErrorAt(block_at, absl::StrCat("element block holds ", n, " elements, but the $Elements header says ",
                                                total, " in all and ", seen, " came before"));
    }
    const size_t nv = ElementKindVerts(*kind);
    const size_t per = 1 + nv;  // element tag, then its node tags
    if (n > bin.remaining() / (tag_bytes * per)) {
      return bin.Error(absl::StrCat("file ends inside an element block: ", n, " elements of ", per * tag_bytes,
                                    " bytes each, ", bin.remaining(), " bytes left"));
    }
    const int32_t physical = EntityPhysical(head[0], head[1]);
    const size_t first_cell = cells_.ids.size();
    cells_.kinds.insert(cells_.kinds.end(), n, *kind);
    cells_.tags.insert(cells_.tags.end(), n, physical);
    cells_.ids.resize(first_cell + n);
    const size_t first_vert = cells_.verts.size();
    cells_.verts.resize(first_vert + n * nv);
    int64_t* ids = cells_.ids.data() + first_cell;
    Id* verts = cells_.verts.data() + first_vert;
    const NodeTagMap& map = *nodes_;
    // One chunk of `k` records from element `start` on, read into `records` (uint64_t or int32_t).
    auto read_chunk = [&](auto& records, size_t start, size_t k) -> absl::Status {
      const size_t chunk_at = bin.pos();
      records.resize(k * per);
      RETURN_IF_ERROR(bin.ReadArray(records.data(), k * per, "element data"));
      const auto* r = records.data();
      for (size_t e = 0; e < k; ++e, r += per) {
        ids[start + e] = static_cast<int64_t>(r[0]);
        Id* out = verts + (start + e) * nv;
        for (size_t j = 0; j < nv; ++j) {
          const Id v = map.Find(static_cast<int64_t>(r[1 + j]));
          if (v == kNone) {
            return UndefinedNode(chunk_at + tag_bytes * (e * per + 1 + j), static_cast<int64_t>(r[0]),
                                 static_cast<int64_t>(r[1 + j]));
          }
          out[j] = v;
        }
      }
      return absl::OkStatus();
    };
    for (size_t start = 0; start < n; start += kChunk) {
      const size_t k = std::min<size_t>(kChunk, n - start);
      RETURN_IF_ERROR(v40 ? read_chunk(buf40, start, k) : read_chunk(buf, start, k));
    }
    seen += n;
  }
  if (seen != total) {
    return bin.Error(absl::StrCat("the $Elements header says ", total, " elements, but its blocks hold ", seen));
  }
  text_.set_pos(bin.pos());
  return Expect("$EndElements");
}

// MSH 4.0: block headers are `entity-tag dim parametric|type count` (4.1: dim first), the section header
// has no min / max tags, a node's tag and coordinates share a line, and binary tags are 4-byte ints.
absl::Status Parser::ReadNodes40() {
  const size_t at = text_.pos();
  if (binary_) return ReadNodes40Binary();
  int64_t nblocks = 0, total = 0;
  RETURN_IF_ERROR(Count(&nblocks, "number of node blocks"));
  const size_t total_at = SkipSpace();
  RETURN_IF_ERROR(Count(&total, "number of nodes"));
  if (static_cast<uint64_t>(total) > Remaining() / kMinAsciiNode) {
    return ErrorAt(total_at, absl::StrCat("$Nodes says ", total, " nodes, more than the rest of the file can hold"));
  }
  node_tags_.reserve(total);
  coords_.reserve(3 * total);
  int64_t seen = 0;
  for (int64_t b = 0; b < nblocks; ++b) {
    const size_t block_at = SkipSpace();
    int64_t entity = 0, dim = 0, parametric = 0, n = 0;
    RETURN_IF_ERROR(Int(&entity, "node block entity tag"));
    RETURN_IF_ERROR(Int(&dim, "node block entity dimension"));
    RETURN_IF_ERROR(Int(&parametric, "node block parametric flag"));
    RETURN_IF_ERROR(Count(&n, "number of nodes in the block"));
    if (dim < 0 || dim > 3) return ErrorAt(block_at, absl::StrCat("node block entity dimension ", dim, " is not 0-3"));
    if (parametric != 0 && parametric != 1) {
      return ErrorAt(block_at, absl::StrCat("node block parametric flag is ", parametric, "; expected 0 or 1"));
    }
    if (n > total - seen) {
      return ErrorAt(block_at, absl::StrCat("node block holds ", n, " nodes, but the $Nodes header says ", total,
                                            " in all and ", seen, " came before"));
    }
    const int extra = parametric ? static_cast<int>(dim) : 0;
    for (int64_t i = 0; i < n; ++i) {
      int64_t tag = 0;
      double xyz[3], uvw;
      RETURN_IF_ERROR(Int(&tag, "node tag"));
      RETURN_IF_ERROR(Double(&xyz[0], "node x coordinate"));
      RETURN_IF_ERROR(Double(&xyz[1], "node y coordinate"));
      RETURN_IF_ERROR(Double(&xyz[2], "node z coordinate"));
      for (int k = 0; k < extra; ++k) RETURN_IF_ERROR(Double(&uvw, "node parametric coordinate"));
      node_tags_.push_back(tag);
      coords_.insert(coords_.end(), xyz, xyz + 3);
    }
    seen += n;
  }
  if (seen != total) NodeCountWarning(total, seen);
  RETURN_IF_ERROR(Expect("$EndNodes"));
  return FinishNodes(at);
}

absl::Status Parser::ReadNodes40Binary() {
  const size_t at = text_.pos();
  RETURN_IF_ERROR(EndOfLine("$Nodes"));
  BinaryCursor bin = Binary();
  const size_t header_at = bin.pos();
  uint64_t header[2];  // blocks, nodes
  RETURN_IF_ERROR(bin.ReadArray(header, 2, "the $Nodes header"));
  const uint64_t nblocks = header[0], total = header[1];
  constexpr size_t kBlockHeader = 3 * 4 + 8;
  if (total > bin.remaining() / 28) {  // a 4-byte tag and three doubles per node
    return bin.ErrorAt(header_at, absl::StrCat("$Nodes says ", total, " nodes, more than the ", bin.remaining(),
                                               " bytes left can hold"));
  }
  if (nblocks > bin.remaining() / kBlockHeader) {
    return bin.ErrorAt(header_at, absl::StrCat("$Nodes says ", nblocks, " blocks, more than the ", bin.remaining(),
                                               " bytes left can hold"));
  }
  node_tags_.reserve(total);
  coords_.reserve(3 * total);
  uint64_t seen = 0;
  for (uint64_t b = 0; b < nblocks; ++b) {
    const size_t block_at = bin.pos();
    int32_t head[3];  // entity tag, entity dim, parametric
    uint64_t n = 0;
    RETURN_IF_ERROR(bin.ReadArray(head, 3, "node block header"));
    RETURN_IF_ERROR(bin.Read(&n, "number of nodes in the block"));
    if (head[1] < 0 || head[1] > 3) {
      return bin.ErrorAt(block_at, absl::StrCat("node block entity dimension ", head[1], " is not 0-3"));
    }
    if (head[2] != 0 && head[2] != 1) {
      return bin.ErrorAt(block_at, absl::StrCat("node block parametric flag is ", head[2], "; expected 0 or 1"));
    }
    if (n > total - seen) {
      return bin.ErrorAt(block_at, absl::StrCat("node block holds ", n, " nodes, but the $Nodes header says ", total,
                                                " in all and ", seen, " came before"));
    }
    const size_t per_node = 3 + (head[2] ? static_cast<size_t>(head[1]) : 0);
    const size_t node_bytes = 4 + 8 * per_node;
    if (n > bin.remaining() / node_bytes) {
      return bin.Error(absl::StrCat("file ends inside a node block: ", n, " nodes of ", node_bytes, " bytes each, ",
                                    bin.remaining(), " bytes left"));
    }
    for (uint64_t i = 0; i < n; ++i) {
      int32_t tag = 0;
      double xyz[3];
      RETURN_IF_ERROR(bin.Read(&tag, "node tag"));
      RETURN_IF_ERROR(bin.ReadArray(xyz, 3, "node coordinates"));
      RETURN_IF_ERROR(bin.Skip(8 * (per_node - 3), "node parametric coordinates"));
      node_tags_.push_back(tag);
      coords_.insert(coords_.end(), xyz, xyz + 3);
    }
    seen += n;
  }
  if (seen != total) NodeCountWarning(total, seen);
  text_.set_pos(bin.pos());
  RETURN_IF_ERROR(Expect("$EndNodes"));
  return FinishNodes(at);
}

absl::StatusOr<MeshFile> Parser::Parse() {
  RETURN_IF_ERROR(ReadMeshFormat());
  while (!text_.AtEnd()) {
    const size_t at = text_.pos();
    const absl::string_view section = text_.NextToken();
    if (section.size() < 2 || section[0] != '$') {
      return ErrorAt(at, absl::StrCat("expected a section header such as '$Nodes', found '", Clip(section), "'"));
    }
    if (absl::StartsWith(section, "$End")) {
      return ErrorAt(at, absl::StrCat("'", Clip(section), "' closes a section that was never opened"));
    }
    if (section == "$MeshFormat") return ErrorAt(at, "second $MeshFormat section");
    if (section == "$Nodes") {
      if (nodes_) return ErrorAt(at, "second $Nodes section");
      RETURN_IF_ERROR(version_ == 22 ? ReadNodes22() : version_ == 40 ? ReadNodes40() : ReadNodes41());
    } else if (section == "$Elements") {
      if (have_elements_) return ErrorAt(at, "second $Elements section");
      if (!nodes_) return ErrorAt(at, "$Elements comes before $Nodes, so its node tags cannot be resolved");
      have_elements_ = true;
      RETURN_IF_ERROR(version_ == 22 ? ReadElements22() : ReadElements41());
    } else if (section == "$Entities" && version_ != 22) {
      RETURN_IF_ERROR(ReadEntities());
    } else if (section == "$PhysicalNames") {
      RETURN_IF_ERROR(ReadPhysicalNames());
    } else if (section == "$NodeData" || section == "$ElementData") {
      RETURN_IF_ERROR(ReadData(section == "$NodeData", section, at));
    } else {
      // $PartitionedEntities, $Periodic, $ElementNodeData, ... carry nothing the mesh needs.
      RETURN_IF_ERROR(SkipSection(section, at));
    }
  }
  if (!nodes_) return absl::InvalidArgumentError(absl::StrCat(name_, ": the file has no $Nodes section"));
  if (!have_elements_) return absl::InvalidArgumentError(absl::StrCat(name_, ": the file has no $Elements section"));
  ASSIGN_OR_RETURN(MeshFile file, AssembleMeshFile(name_, std::move(coords_), std::move(cells_), std::move(data_)));
  file.warnings.insert(file.warnings.begin(), warnings_.begin(), warnings_.end());
  file.physical_names = std::move(physical_names_);
  for (const auto& [dim, tag] : missing_entities_) {
    file.warnings.push_back(absl::StrCat(name_, ": elements of entity (dimension ", dim, ", tag ", tag,
                                         ") have no $Entities record; their block id is 0"));
  }
  return file;
}

}  // namespace

absl::StatusOr<MeshFile> ParseGmsh(absl::string_view bytes, absl::string_view name, const ReadOptions& options) {
  return Parser(bytes, name, options).Parse();
}

}  // namespace meshadapt::io
