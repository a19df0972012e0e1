// SPDX-License-Identifier: Apache-2.0
#include "core/io/abaqus.h"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <map>
#include <optional>
#include <set>

#include "absl/container/flat_hash_map.h"
#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "absl/strings/strip.h"
#include "core/io/assemble.h"
#include "core/io/io_util.h"
#include "core/io/text_mesh.h"
#include "core/io/vtk_common.h"
#include "core/reference_cell.h"
#include "core/status_macros.h"

namespace meshadapt::io {
namespace {

// GENERATE ranges may not make more ids than this in one file (a malformed range must not exhaust memory).
constexpr int64_t kMaxGenerated = 64'000'000;

// The topology an element type names, from its family prefix and node count (suffix letters R, H, I, M,
// T, P, 5 ... do not change it).
struct TypeInfo {
  ElementKind kind = ElementKind::kVertex;
  int nodes = 0;
  bool second_order = false;
  bool skipped = false;  // point / connector elements: no part of the mesh
};

std::optional<TypeInfo> ClassifyType(absl::string_view type) {
  static constexpr absl::string_view kSkippedPrefixes[] = {"MASS", "ROTARYI", "SPRING", "DASHPOT", "CONN", "JOINT"};
  for (absl::string_view p : kSkippedPrefixes) {
    if (absl::StartsWith(type, p)) return TypeInfo{.skipped = true};
  }
  enum Family { kSolid, kPlane, kSurface, kTruss, kBeam, kRigidLine };
  struct Prefix {
    absl::string_view prefix;
    Family family;
  };
  // Longest first where one prefix starts another.
  static constexpr Prefix kPrefixes[] = {
      {"DCC3D", kSolid}, {"DC3D", kSolid},  {"AC3D", kSolid},     {"C3D", kSolid},      {"SC", kSolid},
      {"CPEG", kPlane},  {"CGAX", kPlane},  {"CPE", kPlane},      {"CPS", kPlane},      {"CAX", kPlane},
      {"DC2D", kPlane},  {"DCAX", kPlane},  {"AC2D", kPlane},     {"ACAX", kPlane},     {"SFM3D", kSurface},
      {"STRI", kSurface}, {"M3D", kSurface}, {"R3D", kSurface},   {"DS", kSurface},     {"S", kSurface},
      {"RB2D", kRigidLine}, {"RB3D", kRigidLine}, {"T2D", kTruss}, {"T3D", kTruss},     {"B2", kBeam},
      {"B3", kBeam},
  };
  for (const Prefix& p : kPrefixes) {
    if (!absl::StartsWith(type, p.prefix)) continue;
    const absl::string_view rest = type.substr(p.prefix.size());
    size_t ndigits = 0;
    while (ndigits < rest.size() && absl::ascii_isdigit(static_cast<unsigned char>(rest[ndigits]))) ++ndigits;
    if (ndigits == 0) return std::nullopt;
    int n = 0;
    std::from_chars(rest.data(), rest.data() + ndigits, n);
    TypeInfo t;
    switch (p.family) {
      case kBeam:  // B21 / B31 (2 nodes), B22 / B32 (3), B23 / B33 (2, cubic)
        if (ndigits != 1) return std::nullopt;
        t = n == 2 ? TypeInfo{ElementKind::kLine, 3, true} : TypeInfo{ElementKind::kLine, 2, false};
        if (n < 1 || n > 3) return std::nullopt;
        return t;
      case kTruss:
      case kRigidLine:
        if (n == 2) return TypeInfo{ElementKind::kLine, 2, false};
        if (n == 3) return TypeInfo{ElementKind::kLine, 3, true};
        return std::nullopt;
      case kPlane:
      case kSurface:
        if (p.prefix == "STRI" && n == 65) return TypeInfo{ElementKind::kTriangle, 6, true};
        if (n == 3) return TypeInfo{ElementKind::kTriangle, 3, false};
        if (n == 4) return TypeInfo{ElementKind::kQuad, 4, false};
        if (n == 6) return TypeInfo{ElementKind::kTriangle, 6, true};
        if (n == 8 || n == 9) return TypeInfo{ElementKind::kQuad, n, true};
        return std::nullopt;
      case kSolid:
        switch (n) {
          case 4:
            return TypeInfo{ElementKind::kTet, 4, false};
          case 5:
            return TypeInfo{ElementKind::kPyramid, 5, false};
          case 6:
            return TypeInfo{ElementKind::kWedge, 6, false};
          case 8:
            return TypeInfo{ElementKind::kHex, 8, false};
          case 10:
            return TypeInfo{ElementKind::kTet, 10, true};
          case 13:
            return TypeInfo{ElementKind::kPyramid, 13, true};
          case 15:
            return TypeInfo{ElementKind::kWedge, 15, true};
          case 20:
          case 27:
            return TypeInfo{ElementKind::kHex, n, true};
          default:
            return std::nullopt;
        }
    }
  }
  return std::nullopt;
}

// A keyword line: the name upper-cased with single spaces, parameters by upper-cased key.
struct Keyword {
  std::string name;
  std::map<std::string, std::string> params;
  std::string Param(const std::string& key) const {
    const auto it = params.find(key);
    return it == params.end() ? std::string() : it->second;
  }
  bool Has(const std::string& key) const { return params.count(key) > 0; }
};

Keyword ParseKeyword(absl::string_view line) {
  Keyword k;
  std::vector<absl::string_view> parts = absl::StrSplit(line.substr(1), ',');
  for (char c : absl::StripAsciiWhitespace(parts[0])) {
    if (absl::ascii_isspace(static_cast<unsigned char>(c))) {
      if (!k.name.empty() && k.name.back() != ' ') k.name += ' ';
    } else {
      k.name += absl::ascii_toupper(static_cast<unsigned char>(c));
    }
  }
  for (size_t i = 1; i < parts.size(); ++i) {
    const size_t eq = parts[i].find('=');
    const std::string key = absl::AsciiStrToUpper(absl::StripAsciiWhitespace(parts[i].substr(0, eq)));
    if (key.empty()) continue;
    absl::string_view value = eq == absl::string_view::npos ? "" : absl::StripAsciiWhitespace(parts[i].substr(eq + 1));
    if (value.size() >= 2 && value.front() == '"' && value.back() == '"') value = value.substr(1, value.size() - 2);
    k.params[key] = std::string(value);
  }
  return k;
}

bool ParseInt(absl::string_view t, int64_t* out) {
  if (!t.empty() && t[0] == '+') t.remove_prefix(1);
  auto [ptr, ec] = std::from_chars(t.data(), t.data() + t.size(), *out);
  return ec == std::errc() && ptr == t.data() + t.size();
}

bool ParseDouble(absl::string_view t, double* out) {
  if (!t.empty() && t[0] == '+') t.remove_prefix(1);
  std::string fixed;
  if (t.find_first_of("dD") != absl::string_view::npos) {  // Fortran exponents: 1.0D+03
    fixed = std::string(t);
    for (char& c : fixed) {
      if (c == 'd' || c == 'D') c = 'e';
    }
    t = fixed;
  }
  auto [ptr, ec] = std::from_chars(t.data(), t.data() + t.size(), *out);
  return ec == std::errc() && ptr == t.data() + t.size();
}

// The comma-separated fields of a data line, blanks dropped, into *out (reused: no allocation per line).
const std::vector<absl::string_view>& Fields(absl::string_view line, std::vector<absl::string_view>* out) {
  out->clear();
  size_t start = 0;
  while (start <= line.size()) {
    size_t end = line.find(',', start);
    if (end == absl::string_view::npos) end = line.size();
    const absl::string_view f = absl::StripAsciiWhitespace(line.substr(start, end - start));
    if (!f.empty()) out->push_back(f);
    start = end + 1;
  }
  return *out;
}

// A *ELSET / *NSET as written: ids, and the names of other sets it takes in.
struct RawSet {
  std::string name;  // first spelling
  std::vector<int64_t> ids;
  std::vector<std::string> elsets;  // *NSET, ELSET=: the nodes of these element sets
  int line = 0;
};

struct SurfaceEntry {
  std::string elset;  // upper-cased; empty when `element` is given
  int64_t element = 0;
  int face = 0;  // 1..6
  int line = 0;
};

struct Surface {
  std::string name;
  std::vector<SurfaceEntry> entries;
};

// Id per name in one id space (blocks, side sets or node sets): names of the writer's form keep their
// number, others get the smallest unused one in the order asked.
class IdSpace {
 public:
  explicit IdSpace(std::vector<absl::string_view> patterns) : patterns_(std::move(patterns)) {}
  // Reserves the id a generated name carries; call for all names before Id().
  void Reserve(const std::string& upper) {
    if (const std::optional<int32_t> n = Generated(upper)) used_.insert(*n);
  }
  int32_t Id(const std::string& upper) {
    const auto it = ids_.find(upper);
    if (it != ids_.end()) return it->second;
    int32_t id;
    if (const std::optional<int32_t> n = Generated(upper)) {
      id = *n;
    } else {
      while (used_.count(next_)) ++next_;
      id = next_;
      used_.insert(id);
    }
    ids_[upper] = id;
    return id;
  }
  std::optional<int32_t> Generated(const std::string& upper) const {
    for (absl::string_view p : patterns_) {
      absl::string_view rest = upper;
      if (!absl::ConsumePrefix(&rest, p)) continue;
      absl::ConsumePrefix(&rest, "_");
      int64_t n = 0;
      if (!rest.empty() && absl::ascii_isdigit(static_cast<unsigned char>(rest[0])) && ParseInt(rest, &n) &&
          n <= INT32_MAX) {
        return static_cast<int32_t>(n);
      }
    }
    return std::nullopt;
  }

 private:
  std::vector<absl::string_view> patterns_;
  std::map<std::string, int32_t> ids_;
  std::set<int32_t> used_;
  int32_t next_ = 1;
};

class AbaqusReader {
 public:
  AbaqusReader(absl::string_view bytes, absl::string_view name) : text_(bytes), name_(name) {}
  absl::StatusOr<MeshFile> Read();

 private:
  absl::Status Error(int line, absl::string_view message) const {
    return absl::InvalidArgumentError(absl::StrCat(name_, ":", line, ": ", message));
  }
  absl::Status OnKeyword(const Keyword& k, int line);
  absl::Status OnData(absl::string_view data, int line);
  absl::Status SetData(RawSet* set, bool generate, const std::map<std::string, RawSet>& pool,
                       absl::string_view data, int line);
  RawSet* OpenSet(std::map<std::string, RawSet>* pool, std::vector<std::string>* order, const std::string& name,
                  int line);
  std::string Unprefixed(const std::string& upper) const;
  absl::StatusOr<MeshFile> Assemble();

  absl::string_view text_;
  absl::string_view name_;
  std::vector<std::string> warnings_;
  // Nodes.
  std::vector<int64_t> node_tags_;
  std::vector<double> coords_;
  // Elements: file id, kind, node tags, the ELSET= of their *ELEMENT (upper-cased, may be empty), line.
  std::vector<int64_t> elem_ids_;
  std::vector<ElementKind> elem_kinds_;
  std::vector<int64_t> elem_nodes_;
  std::vector<std::string> elem_sets_;
  std::vector<int> elem_lines_;
  // Sets and surfaces by upper-cased name, with their order of first definition.
  std::map<std::string, RawSet> elsets_, nsets_;
  std::vector<std::string> elset_order_, nset_order_;
  std::set<std::string> section_elsets_;
  std::map<std::string, Surface> surfaces_;
  std::vector<std::string> surface_order_;
  int64_t generated_ = 0;
  // The keyword whose data lines follow.
  enum class Mode { kSkip, kNode, kElement, kElset, kNset, kSurface, kInstance };
  Mode mode_ = Mode::kSkip;
  TypeInfo type_;
  std::string type_name_;
  std::string current_elset_;
  RawSet* current_set_ = nullptr;
  bool generate_ = false;
  Surface* current_surface_ = nullptr;
  std::vector<int64_t> pending_;  // fields of an element that continues on the next line
  std::vector<absl::string_view> fields_;
  int pending_line_ = 0;
  // Parts and instances.
  int parts_ = 0, instances_ = 0, instance_lines_ = 0;
  std::string instance_;
  std::array<double, 3> translation_ = {0, 0, 0};
};

bool LooksLikeKeywordLine(absl::string_view line) { return !line.empty() && line[0] == '*'; }

absl::Status AbaqusReader::OnKeyword(const Keyword& k, int line) {
  if (!pending_.empty()) {
    return Error(pending_line_, absl::StrCat("element ", pending_[0], " ends before its ", type_.nodes, " nodes"));
  }
  mode_ = Mode::kSkip;
  if (k.name == "INCLUDE") {
    return Error(line, absl::StrCat("*INCLUDE (", k.Param("INPUT"), "): meshadapt reads one self-contained file"));
  }
  if (k.name == "PART") {
    if (++parts_ > 1) {
      return Error(line, "a second *PART: meshadapt reads the flat layout or one part with one instance only");
    }
  } else if (k.name == "INSTANCE") {
    if (++instances_ > 1) {
      return Error(line, "a second *INSTANCE: meshadapt reads the flat layout or one part with one instance only");
    }
    instance_ = absl::AsciiStrToUpper(k.Param("NAME"));
    mode_ = Mode::kInstance;
    instance_lines_ = 0;
  } else if (k.name == "NODE") {
    mode_ = Mode::kNode;
    if (k.Has("NSET")) {
      current_set_ = OpenSet(&nsets_, &nset_order_, k.Param("NSET"), line);
    } else {
      current_set_ = nullptr;
    }
  } else if (k.name == "ELEMENT") {
    type_name_ = absl::AsciiStrToUpper(k.Param("TYPE"));
    if (type_name_.empty()) return Error(line, "*ELEMENT without TYPE=");
    const std::optional<TypeInfo> t = ClassifyType(type_name_);
    if (!t) {
      return Error(line, absl::StrCat("element type ", type_name_.substr(0, 40),
                                      " is not one meshadapt knows (it reads quadrilateral and hexahedral types)"));
    }
    type_ = *t;
    if (type_.skipped) {
      warnings_.push_back(absl::StrCat(name_, ":", line, ": ", type_name_, " elements are no part of the mesh; skipped"));
      return absl::OkStatus();
    }
    mode_ = Mode::kElement;
    current_elset_.clear();
    if (k.Has("ELSET")) {
      current_elset_ = absl::AsciiStrToUpper(k.Param("ELSET"));
      OpenSet(&elsets_, &elset_order_, k.Param("ELSET"), line);
    }
  } else if (k.name == "ELSET" || k.name == "NSET") {
    const bool elset = k.name == "ELSET";
    const std::string set_name = k.Param(elset ? "ELSET" : "NSET");
    if (set_name.empty()) return Error(line, absl::StrCat("*", k.name, " without ", k.name, "="));
    current_set_ = elset ? OpenSet(&elsets_, &elset_order_, set_name, line) : OpenSet(&nsets_, &nset_order_, set_name, line);
    generate_ = k.Has("GENERATE");
    mode_ = elset ? Mode::kElset : Mode::kNset;
    if (!elset && k.Has("ELSET")) {
      current_set_->elsets.push_back(absl::AsciiStrToUpper(k.Param("ELSET")));
      mode_ = Mode::kSkip;
    }
  } else if (k.name == "SURFACE") {
    const std::string type = absl::AsciiStrToUpper(k.Param("TYPE"));
    const std::string surface = k.Param("NAME");
    if (!type.empty() && type != "ELEMENT") {
      warnings_.push_back(absl::StrCat(name_, ":", line, ": *SURFACE ", surface, " of TYPE=", type, " skipped"));
      return absl::OkStatus();
    }
    if (surface.empty()) return Error(line, "*SURFACE without NAME=");
    const std::string upper = absl::AsciiStrToUpper(surface);
    auto [it, inserted] = surfaces_.try_emplace(upper);
    if (inserted) {
      it->second.name = surface;
      surface_order_.push_back(upper);
    }
    current_surface_ = &it->second;
    mode_ = Mode::kSurface;
  } else if (absl::EndsWith(k.name, "SECTION")) {
    if (k.Has("ELSET")) section_elsets_.insert(absl::AsciiStrToUpper(k.Param("ELSET")));
  }
  return absl::OkStatus();
}

RawSet* AbaqusReader::OpenSet(std::map<std::string, RawSet>* pool, std::vector<std::string>* order,
                              const std::string& set_name, int line) {
  const std::string upper = absl::AsciiStrToUpper(set_name);
  auto [it, inserted] = pool->try_emplace(upper);
  if (inserted) {
    it->second.name = set_name;
    it->second.line = line;
    order->push_back(upper);
  }
  return &it->second;
}

std::string AbaqusReader::Unprefixed(const std::string& upper) const {
  if (!instance_.empty() && upper.size() > instance_.size() + 1 && absl::StartsWith(upper, instance_) &&
      upper[instance_.size()] == '.') {
    return upper.substr(instance_.size() + 1);
  }
  return upper;
}

absl::Status AbaqusReader::SetData(RawSet* set, bool generate, const std::map<std::string, RawSet>& pool,
                                   absl::string_view data, int line) {
  const std::vector<absl::string_view>& f = Fields(data, &fields_);
  if (generate) {
    if (f.size() < 2 || f.size() > 3) return Error(line, "GENERATE expects first, last[, step]");
    int64_t a = 0, b = 0, step = 1;
    if (!ParseInt(f[0], &a) || !ParseInt(f[1], &b) || (f.size() == 3 && !ParseInt(f[2], &step)) || step < 1 || b < a ||
        a < -core::kMaxId || b > INT64_MAX / 2) {
      return Error(line, "GENERATE expects integers first <= last and a positive step");
    }
    const int64_t count = (b - a) / step + 1;
    if (count > kMaxGenerated - generated_) {
      return Error(line, absl::StrCat("GENERATE ranges make more than ", kMaxGenerated, " ids"));
    }
    generated_ += count;
    for (int64_t id = a; id <= b; id += step) set->ids.push_back(id);
    return absl::OkStatus();
  }
  for (absl::string_view t : f) {
    int64_t id = 0;
    double real = 0;
    if (ParseInt(t, &id)) {
      set->ids.push_back(id);
      continue;
    }
    // meshio writes ids as 1.0, 2.0, ...
    if (ParseDouble(t, &real) && real == std::floor(real) && std::abs(real) < 1e15) {
      set->ids.push_back(static_cast<int64_t>(real));
      continue;
    }
    // Another set by name: its members so far.
    const auto it = pool.find(Unprefixed(absl::AsciiStrToUpper(t)));
    if (it == pool.end() || &it->second == set) {
      return Error(line, absl::StrCat("'", t.substr(0, 40), "' is neither an id nor a set defined before"));
    }
    if (static_cast<int64_t>(it->second.ids.size()) > kMaxGenerated - generated_) {
      return Error(line, absl::StrCat("sets hold more than ", kMaxGenerated, " ids"));
    }
    generated_ += static_cast<int64_t>(it->second.ids.size());
    set->ids.insert(set->ids.end(), it->second.ids.begin(), it->second.ids.end());
  }
  return absl::OkStatus();
}

absl::Status AbaqusReader::OnData(absl::string_view data, int line) {
  switch (mode_) {
    case Mode::kSkip:
      return absl::OkStatus();
    case Mode::kInstance: {
      // Positioning lines: a translation, then a rotation.
      const std::vector<absl::string_view>& f = Fields(data, &fields_);
      if (++instance_lines_ > 1) {
        return Error(line, "a rotated *INSTANCE: meshadapt applies a translation only");
      }
      for (size_t i = 0; i < 3 && i < f.size(); ++i) {
        if (!ParseDouble(f[i], &translation_[i])) return Error(line, "expected the instance translation");
      }
      return absl::OkStatus();
    }
    case Mode::kNode: {
      const std::vector<absl::string_view>& f = Fields(data, &fields_);
      int64_t id = 0;
      if (f.empty() || !ParseInt(f[0], &id)) return Error(line, "expected a node: id, x[, y[, z]]");
      if (f.size() > 4) return Error(line, absl::StrCat("node ", id, ": more than 3 coordinates"));
      double x[3] = {0, 0, 0};
      for (size_t i = 1; i < f.size(); ++i) {
        if (!ParseDouble(f[i], &x[i - 1])) {
          return Error(line, absl::StrCat("node ", id, ": expected a coordinate, found '", f[i].substr(0, 40), "'"));
        }
      }
      if (node_tags_.size() >= static_cast<size_t>(core::kMaxId)) return Error(line, "too many nodes");
      node_tags_.push_back(id);
      coords_.insert(coords_.end(), x, x + 3);
      if (current_set_ != nullptr) current_set_->ids.push_back(id);
      return absl::OkStatus();
    }
    case Mode::kElement: {
      if (pending_.empty()) pending_line_ = line;
      for (absl::string_view t : Fields(data, &fields_)) {
        int64_t v = 0;
        if (!ParseInt(t, &v)) return Error(line, absl::StrCat("expected an element id or node, found '", t.substr(0, 40), "'"));
        pending_.push_back(v);
      }
      if (static_cast<int>(pending_.size()) < 1 + type_.nodes) return absl::OkStatus();  // continues
      if (static_cast<int>(pending_.size()) > 1 + type_.nodes) {
        return Error(pending_line_, absl::StrCat("element ", pending_[0], " of type ", type_name_, " lists ",
                                                 pending_.size() - 1, " nodes; the type has ", type_.nodes));
      }
      if (type_.second_order) {
        return Error(pending_line_, absl::StrCat("element ", pending_[0], " is ", type_name_, ", a ", type_.nodes,
                                                 "-node second-order ", ElementKindName(type_.kind),
                                                 "; meshadapt reads first-order quadrilaterals and hexahedra only"));
      }
      if (elem_ids_.size() >= static_cast<size_t>(core::kMaxId)) return Error(line, "too many elements");
      elem_ids_.push_back(pending_[0]);
      elem_kinds_.push_back(type_.kind);
      elem_nodes_.insert(elem_nodes_.end(), pending_.begin() + 1, pending_.end());
      elem_sets_.push_back(current_elset_);
      elem_lines_.push_back(pending_line_);
      if (!current_elset_.empty()) elsets_[current_elset_].ids.push_back(pending_[0]);
      pending_.clear();
      return absl::OkStatus();
    }
    case Mode::kElset:
      return SetData(current_set_, generate_, elsets_, data, line);
    case Mode::kNset:
      return SetData(current_set_, generate_, nsets_, data, line);
    case Mode::kSurface: {
      const std::vector<absl::string_view>& f = Fields(data, &fields_);
      if (f.empty()) return absl::OkStatus();
      SurfaceEntry e;
      e.line = line;
      if (!ParseInt(f[0], &e.element)) e.elset = Unprefixed(absl::AsciiStrToUpper(f[0]));
      const std::string label = f.size() > 1 ? absl::AsciiStrToUpper(f[1]) : std::string();
      if (label.size() == 2 && label[0] == 'S' && label[1] >= '1' && label[1] <= '6') {
        e.face = label[1] - '0';
        current_surface_->entries.push_back(std::move(e));
      } else {
        warnings_.push_back(absl::StrCat(name_, ":", line, ": surface ", current_surface_->name, ": face label '",
                                         label.substr(0, 20), "' skipped (meshadapt reads S1..S6)"));
      }
      return absl::OkStatus();
    }
  }
  return absl::OkStatus();
}

absl::StatusOr<MeshFile> AbaqusReader::Read() {
  int line_no = 0;
  size_t pos = 0;
  while (pos < text_.size()) {
    size_t end = text_.find('\n', pos);
    if (end == absl::string_view::npos) end = text_.size();
    absl::string_view line = absl::StripAsciiWhitespace(text_.substr(pos, end - pos));
    pos = end + 1;
    ++line_no;
    if (line.empty() || absl::StartsWith(line, "**")) continue;
    if (LooksLikeKeywordLine(line)) {
      RETURN_IF_ERROR(OnKeyword(ParseKeyword(line), line_no));
    } else {
      RETURN_IF_ERROR(OnData(line, line_no));
    }
  }
  if (!pending_.empty()) {
    return Error(pending_line_, absl::StrCat("element ", pending_[0], " ends before its ", type_.nodes, " nodes"));
  }
  return Assemble();
}

absl::StatusOr<MeshFile> AbaqusReader::Assemble() {
  if (node_tags_.empty()) return absl::InvalidArgumentError(absl::StrCat(name_, ": the file has no *NODE data"));
  ASSIGN_OR_RETURN(const NodeTagMap nodes, NodeTagMap::Build(node_tags_));
  if (translation_ != std::array<double, 3>{0, 0, 0}) {
    for (size_t i = 0; i < coords_.size(); ++i) coords_[i] += translation_[i % 3];
  }
  const size_t nelems = elem_ids_.size();
  FileCells cells;
  cells.Reserve(nelems, elem_nodes_.size());
  for (size_t e = 0, at = 0; e < nelems; ++e) {
    const int k = ElementKindVerts(elem_kinds_[e]);
    for (int i = 0; i < k; ++i) {
      const core::Id v = nodes.Find(elem_nodes_[at + i]);
      if (v == core::kNone) {
        return Error(elem_lines_[e], absl::StrCat("element ", elem_ids_[e], " references node ", elem_nodes_[at + i],
                                                  ", which no *NODE defines"));
      }
      cells.verts.push_back(v);
    }
    at += k;
    cells.kinds.push_back(elem_kinds_[e]);
    cells.ids.push_back(elem_ids_[e]);
    cells.tags.push_back(0);
  }
  RETURN_IF_ERROR(CheckCellKinds(name_, cells, [&](size_t c) { return elem_lines_[c]; }));
  int top = 0;
  for (ElementKind k : cells.kinds) top = std::max(top, ElementKindDim(k));
  absl::flat_hash_map<int64_t, size_t> elem_index;
  elem_index.reserve(nelems);
  for (size_t e = 0; e < nelems; ++e) {
    if (!elem_index.try_emplace(elem_ids_[e], e).second) {
      return Error(elem_lines_[e], absl::StrCat("element id ", elem_ids_[e], " defined twice"));
    }
  }
  // Ids that name no element are skipped with one warning per set (meshio writes such sets).
  std::set<const RawSet*> warned;
  auto members = [&](const RawSet& set, std::vector<size_t>* out) -> absl::Status {
    out->clear();
    int64_t missing = 0;
    for (int64_t id : set.ids) {
      const auto it = elem_index.find(id);
      if (it == elem_index.end()) {
        ++missing;
        continue;
      }
      out->push_back(it->second);
    }
    if (missing > 0 && warned.insert(&set).second) {
      warnings_.push_back(absl::StrCat(name_, ":", set.line, ": element set ", set.name, ": ", missing,
                                       " ids name no element; ignored"));
    }
    return absl::OkStatus();
  };

  // Blocks: ELSET= of *ELEMENT, then section sets, then the other sets, each in file order.
  std::set<std::string> surface_sets;
  for (const std::string& s : surface_order_) {
    for (const SurfaceEntry& e : surfaces_[s].entries) {
      if (!e.elset.empty()) surface_sets.insert(e.elset);
    }
  }
  std::vector<const std::string*> owner(nelems, nullptr);
  for (size_t e = 0; e < nelems; ++e) {
    if (!elem_sets_[e].empty()) owner[e] = &elsets_.find(elem_sets_[e])->first;
  }
  // Names that are no Abaqus label (meshio writes its gmsh:bounding_entities data as a set) are ignored.
  std::set<std::string> ignored;
  for (const std::string& s : elset_order_) {
    if (s.find(':') != std::string::npos) {
      ignored.insert(s);
      warnings_.push_back(absl::StrCat(name_, ":", elsets_.at(s).line, ": element set ", elsets_.at(s).name,
                                       " is no Abaqus label (it has a ':'); ignored"));
    }
  }
  std::vector<size_t> m;
  for (int pass = 0; pass < 2; ++pass) {
    for (const std::string& s : elset_order_) {
      const bool section = section_elsets_.count(s) > 0;
      if ((pass == 0) != section || surface_sets.count(s) || ignored.count(s) ||
          (pass == 1 && absl::StartsWith(s, "_"))) {
        continue;
      }
      const RawSet& set = elsets_.at(s);
      RETURN_IF_ERROR(members(set, &m));
      for (size_t e : m) {
        if (owner[e] == nullptr) owner[e] = &elsets_.find(s)->first;
      }
    }
  }
  IdSpace blocks({"BLOCK"}), sides({"SIDESET", "SURFACE"}), node_ids({"NODESET"});
  for (const std::string& s : elset_order_) {
    blocks.Reserve(s);
    sides.Reserve(s);
  }
  for (const std::string& s : surface_order_) sides.Reserve(s);
  for (const std::string& s : nset_order_) node_ids.Reserve(s);
  MeshFile file;
  auto name_it = [&](IdSpace& space, const std::string& upper, const std::string& spelled, int dim) {
    const int32_t id = space.Id(upper);
    if (!space.Generated(upper)) file.physical_names[{dim, id}] = spelled;
    return id;
  };
  // Ids in file order of the sets, so they do not depend on which elements come first.
  std::map<const std::string*, int32_t> block_of, side_of;
  std::vector<char> has_top(elset_order_.size(), 0), has_lower(elset_order_.size(), 0);
  std::map<const std::string*, size_t> order_of;
  for (size_t i = 0; i < elset_order_.size(); ++i) order_of[&elsets_.find(elset_order_[i])->first] = i;
  for (size_t e = 0; e < nelems; ++e) {
    if (owner[e] == nullptr) continue;
    (ElementKindDim(cells.kinds[e]) == top ? has_top : has_lower)[order_of[owner[e]]] = 1;
  }
  std::map<std::string, int64_t> owned;
  for (size_t i = 0; i < elset_order_.size(); ++i) {
    const std::string& upper = elset_order_[i];
    const std::string* key = &elsets_.find(upper)->first;
    if (has_top[i]) block_of[key] = name_it(blocks, upper, elsets_[upper].name, top);
    if (has_lower[i]) side_of[key] = name_it(sides, upper, elsets_[upper].name, top - 1);
  }
  for (size_t e = 0; e < nelems; ++e) {
    if (owner[e] == nullptr) continue;
    ++owned[*owner[e]];
    cells.tags[e] = ElementKindDim(cells.kinds[e]) == top ? block_of[owner[e]] : side_of[owner[e]];
  }
  for (const std::string& s : elset_order_) {
    if (surface_sets.count(s) || ignored.count(s) || absl::StartsWith(s, "_")) continue;
    const RawSet& set = elsets_.at(s);
    std::set<int64_t> distinct(set.ids.begin(), set.ids.end());
    const int64_t got = owned.count(s) ? owned[s] : 0;
    if (got != static_cast<int64_t>(distinct.size())) {
      warnings_.push_back(absl::StrCat(name_, ":", set.line, ": element set ", set.name, ": ",
                                       static_cast<int64_t>(distinct.size()) - got, " of its ", distinct.size(),
                                       " elements are in earlier sets' blocks; the set is not kept as a block"));
    }
  }

  // Surfaces: each face as a lower-dimensional cell (the facet's nodes) tagged with the surface's side-set id.
  std::vector<size_t> elem_at(nelems + 1, 0);
  for (size_t e = 0; e < nelems; ++e) elem_at[e + 1] = elem_at[e] + ElementKindVerts(cells.kinds[e]);
  const bool hex = top == 3;
  for (const std::string& s : surface_order_) {
    const Surface& surface = surfaces_[s];
    const int32_t id = name_it(sides, s, surface.name, top - 1);
    for (const SurfaceEntry& entry : surface.entries) {
      if (entry.elset.empty()) {
        const auto it = elem_index.find(entry.element);
        if (it == elem_index.end()) {
          return Error(entry.line, absl::StrCat("surface ", surface.name, ": element ", entry.element, " is not defined"));
        }
        m.assign(1, it->second);
      } else {
        const auto it = elsets_.find(entry.elset);
        if (it == elsets_.end()) {
          return Error(entry.line,
                       absl::StrCat("surface ", surface.name, ": element set ", entry.elset, " is not defined"));
        }
        RETURN_IF_ERROR(members(it->second, &m));
      }
      for (size_t e : m) {
        const ElementKind kind = cells.kinds[e];
        if (ElementKindDim(kind) != top || entry.face > (hex ? 6 : 4)) {
          warnings_.push_back(absl::StrCat(name_, ":", entry.line, ": surface ", surface.name, ": face S", entry.face,
                                           " of element ", elem_ids_[e], " (", ElementKindName(kind), ") skipped"));
          continue;
        }
        // Abaqus face Sk is our local facet k-1 (both number hex faces bottom, top, front, right, back, left
        // and quad edges from the first node on).
        const core::Id* v = cells.verts.data() + elem_at[e];
        core::Id facet[4];
        for (int i = 0; i < (hex ? 4 : 2); ++i) {
          facet[i] = v[hex ? core::Hex8::kFacet2Verts[entry.face - 1][i] : core::Quad4::kFacet2Verts[entry.face - 1][i]];
        }
        cells.kinds.push_back(hex ? ElementKind::kQuad : ElementKind::kLine);
        cells.verts.insert(cells.verts.end(), facet, facet + (hex ? 4 : 2));
        cells.tags.push_back(id);
        cells.ids.push_back(elem_ids_[e]);
      }
    }
  }
  // Node sets: each node as a point tagged with the set's id.
  for (const std::string& s : nset_order_) {
    RawSet& set = nsets_[s];
    for (const std::string& es : set.elsets) {
      const auto it = elsets_.find(Unprefixed(es));
      if (it == elsets_.end()) return Error(set.line, absl::StrCat("node set ", set.name, ": element set ", es, " is not defined"));
      RETURN_IF_ERROR(members(it->second, &m));
      for (size_t e : m) {
        for (size_t i = elem_at[e]; i < elem_at[e + 1]; ++i) set.ids.push_back(node_tags_[cells.verts[i]]);
      }
    }
    if (set.ids.empty()) continue;
    const int32_t id = name_it(node_ids, s, set.name, 0);
    int64_t missing = 0;
    for (int64_t tag : set.ids) {
      const core::Id v = nodes.Find(tag);
      if (v == core::kNone) {
        ++missing;
        continue;
      }
      cells.kinds.push_back(ElementKind::kVertex);
      cells.verts.push_back(v);
      cells.tags.push_back(id);
      cells.ids.push_back(tag);
    }
    if (missing > 0) {
      warnings_.push_back(absl::StrCat(name_, ":", set.line, ": node set ", set.name, ": ", missing,
                                       " ids name no node; ignored"));
    }
  }
  ASSIGN_OR_RETURN(MeshFile assembled, AssembleMeshFile(name_, std::move(coords_), std::move(cells)));
  assembled.physical_names = std::move(file.physical_names);
  assembled.warnings.insert(assembled.warnings.begin(), warnings_.begin(), warnings_.end());
  if (!hex && !PlanarZ0(assembled.mesh)) {
    assembled.warnings.push_back(absl::StrCat(name_, ": quadrilaterals with z != 0 read as a planar quad mesh"));
  }
  return assembled;
}

// An Abaqus label: letters, digits and _ - . kept, others replaced by '_'. It starts with a letter (a
// label must not start with a digit, and the reader takes no block from a set whose name starts with '_').
std::string Label(absl::string_view name) {
  std::string out;
  for (char c : name) {
    out += absl::ascii_isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.' ? c : '_';
  }
  if (!out.empty() && !absl::ascii_isalpha(static_cast<unsigned char>(out[0]))) out.insert(0, "set");
  return out;
}

void AppendIdList(std::string* out, const std::vector<int64_t>& ids) {
  for (size_t i = 0; i < ids.size(); ++i) {
    vtk::AppendInt(out, ids[i]);
    *out += (i + 1) % 16 == 0 || i + 1 == ids.size() ? "\n" : ", ";
  }
}

}  // namespace

bool LooksLikeAbaqus(absl::string_view head) {
  size_t i = 0;
  while (i < head.size() && absl::ascii_isspace(static_cast<unsigned char>(head[i]))) ++i;
  return i < head.size() && head[i] == '*';
}

absl::StatusOr<MeshFile> ParseAbaqus(absl::string_view bytes, absl::string_view name) {
  return AbaqusReader(bytes, name).Read();
}

absl::StatusOr<std::string> FormatAbaqus(const MeshFile& file, std::vector<std::string>* warnings) {
  const core::Mesh& mesh = file.mesh;
  const bool hex = mesh.cell_type == core::CellType::kHex8;
  const WritableSets w = SetsToWrite(file);
  const int dim = hex || !PlanarZ0(mesh) ? 3 : 2;
  int64_t renamed = 0;
  // The label for a set: its name made a label, unless that is empty or taken; else `fallback`.
  auto label = [&](std::set<std::string>* taken, const std::string& set_name, const std::string& fallback) {
    std::string l = Label(set_name);
    if (l.empty() || !taken->insert(absl::AsciiStrToUpper(l)).second) {
      if (!set_name.empty()) ++renamed;
      l = fallback;
      taken->insert(absl::AsciiStrToUpper(l));
    }
    return l;
  };
  std::string out = "*HEADING\nwritten by meshadapt\n*NODE\n";
  for (core::Id v = 0; v < mesh.nverts(); ++v) {
    vtk::AppendInt(&out, v + 1);
    for (int d = 0; d < dim; ++d) {
      out += ", ";
      vtk::AppendDouble(&out, mesh.coords[3 * static_cast<size_t>(v) + d]);
    }
    out += '\n';
  }
  absl::StrAppend(&out, "*ELEMENT, TYPE=", hex ? "C3D8" : "CPS4", "\n");
  for (core::Id c = 0; c < mesh.ncells(); ++c) {
    vtk::AppendInt(&out, c + 1);
    for (int i = 0; i < mesh.verts_per_cell(); ++i) {
      out += ", ";
      vtk::AppendInt(&out, mesh.cell(c)[i] + 1);
    }
    out += '\n';
  }
  std::map<int32_t, std::vector<int64_t>> block_cells;
  for (core::Id c = 0; c < mesh.ncells(); ++c) block_cells[mesh.cell_blocks[c]].push_back(c + 1);
  std::set<std::string> elset_labels, surface_labels, nset_labels;
  for (const auto& [block, ids] : block_cells) {
    const auto it = w.sets.block_names.find(block);
    const std::string l =
        label(&elset_labels, it == w.sets.block_names.end() ? "" : it->second, absl::StrCat("block", block));
    absl::StrAppend(&out, "*ELSET, ELSET=", l, "\n");
    AppendIdList(&out, ids);
  }
  // Lower cells that are no set, by type, each tag an element set.
  int64_t next_elem = mesh.ncells() + 1, dropped = 0;
  std::map<std::pair<core::LowerCellType, int32_t>, std::vector<core::Id>> lower;
  for (core::Id c = 0; c < w.rest.ncells(); ++c) {
    if (w.rest.types[c] == core::LowerCellType::kVertex) {
      ++dropped;
      continue;
    }
    lower[{w.rest.types[c], w.rest.tags[c]}].push_back(c);
  }
  std::map<int32_t, std::vector<int64_t>> lower_sets;
  for (const auto& [key, list] : lower) {
    const auto [type, tag] = key;
    const absl::string_view abaqus = type == core::LowerCellType::kLine ? (dim == 3 ? "T3D2" : "T2D2")
                                     : type == core::LowerCellType::kTriangle ? "S3"
                                                                              : "S4";
    absl::StrAppend(&out, "*ELEMENT, TYPE=", abaqus, "\n");
    for (core::Id c : list) {
      vtk::AppendInt(&out, next_elem);
      lower_sets[tag].push_back(next_elem++);
      for (core::Id i = w.rest.offsets[c]; i < w.rest.offsets[c + 1]; ++i) {
        out += ", ";
        vtk::AppendInt(&out, w.rest.verts[i] + 1);
      }
      out += '\n';
    }
  }
  std::map<int32_t, std::string> side_names;
  for (const core::SideSet& s : w.sets.side_sets) side_names[s.id] = s.name;
  for (const auto& [tag, ids] : lower_sets) {
    // The side-set id space: a tag shared with a side set keeps the surface's name.
    auto it = file.physical_names.find({core::Dim(mesh.cell_type) - 1, tag});
    std::string set_name = side_names.count(tag) ? side_names[tag] : it != file.physical_names.end() ? it->second : "";
    std::string l = Label(set_name);
    if (l.empty()) l = absl::StrCat("sideset", tag);
    absl::StrAppend(&out, "*ELSET, ELSET=", l, "\n");
    AppendIdList(&out, ids);
  }
  for (const core::NodeSet& s : w.sets.node_sets) {
    if (s.nodes.empty()) continue;
    absl::StrAppend(&out, "*NSET, NSET=", label(&nset_labels, s.name, absl::StrCat("nodeset", s.id)), "\n");
    std::vector<int64_t> ids(s.nodes.begin(), s.nodes.end());
    for (int64_t& v : ids) ++v;
    AppendIdList(&out, ids);
  }
  for (const core::SideSet& s : w.sets.side_sets) {
    absl::StrAppend(&out, "*SURFACE, TYPE=ELEMENT, NAME=", label(&surface_labels, s.name, absl::StrCat("sideset", s.id)),
                    "\n");
    for (core::Id k = 0; k < s.size(); ++k) absl::StrAppend(&out, s.cells[k] + 1, ", S", s.local_facets[k] + 1, "\n");
  }
  WarnDropped(warnings, "Abaqus", dropped, "lower-dimensional points that are no node set");
  if (warnings != nullptr && renamed > 0) {
    warnings->push_back(absl::StrCat("Abaqus: ", renamed, " set names repeated (case-insensitively) or empty after "
                                     "making them labels; written as blockN / sidesetN / nodesetN"));
  }
  return out;
}

}  // namespace meshadapt::io
