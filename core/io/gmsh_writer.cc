// SPDX-License-Identifier: Apache-2.0
// Gmsh MSH 2.2 / 4.1 writer, ASCII and binary. Node tags are 1..n, element tags 1..m (mesh cells, then the
// lower-dimensional cells); each distinct (dimension, tag) becomes one entity whose physical tag is the tag.
#include <algorithm>
#include <array>
#include <charconv>
#include <cstdint>
#include <cstring>
#include <limits>
#include <map>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "core/io/gmsh.h"
#include "core/io/gmsh_types.h"

namespace meshadapt::io {
namespace {

using core::Id;

// Appends text and raw bytes to one buffer; numbers via std::to_chars (shortest round-trip doubles).
class Out {
 public:
  void Str(absl::string_view s) { buf_.append(s.data(), s.size()); }
  void Char(char c) { buf_.push_back(c); }
  void Int(int64_t v) {
    char tmp[24];
    const auto r = std::to_chars(tmp, tmp + sizeof tmp, v);
    buf_.append(tmp, r.ptr);
  }
  void Double(double v) {
    char tmp[32];
    const auto r = std::to_chars(tmp, tmp + sizeof tmp, v);
    buf_.append(tmp, r.ptr);
  }
  template <typename T>
  void Raw(T v) {
    buf_.append(reinterpret_cast<const char*>(&v), sizeof v);
  }
  template <typename T>
  void RawArray(const T* v, size_t n) {
    buf_.append(reinterpret_cast<const char*>(v), n * sizeof(T));
  }
  // Room for n bytes to be filled in place, avoiding an append per value in the big loops.
  char* Grow(size_t n) {
    const size_t old = buf_.size();
    buf_.resize(old + n);
    return buf_.data() + old;
  }
  void Reserve(size_t n) { buf_.reserve(n); }
  std::string Take() { return std::move(buf_); }

 private:
  std::string buf_;
};

template <typename T>
char* Put(char* p, T v) {
  std::memcpy(p, &v, sizeof v);
  return p + sizeof v;
}

struct Entity {
  int dim = 0;
  int32_t physical = 0;
  int32_t tag = 0;  // 1.. per dimension
  std::array<double, 6> box = {std::numeric_limits<double>::infinity(),  std::numeric_limits<double>::infinity(),
                               std::numeric_limits<double>::infinity(),  -std::numeric_limits<double>::infinity(),
                               -std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity()};
};

// A run of consecutive elements of one type and entity: one element block.
struct Run {
  int type = 0;
  int entity = 0;  // index into entities
  Id first = 0;    // first element (0-based, mesh cells then lower cells)
  Id count = 0;
};

absl::Status CheckInput(const MeshFile& file) {
  const core::Mesh& m = file.mesh;
  const int k = m.verts_per_cell();
  if (m.coords.size() % 3 != 0) return absl::InvalidArgumentError("mesh coords is not a multiple of 3 long");
  if (m.cell2verts.size() % k != 0) {
    return absl::InvalidArgumentError(absl::StrCat("mesh cell2verts is not a multiple of ", k, " long"));
  }
  if (m.cell_blocks.size() != m.cell2verts.size() / k) {
    return absl::InvalidArgumentError("mesh cell_blocks does not hold one block id per cell");
  }
  const int64_t nverts = static_cast<int64_t>(m.coords.size() / 3);
  const core::LowerDimCells& low = file.lower;
  const int64_t nelems = static_cast<int64_t>(m.cell_blocks.size()) + static_cast<int64_t>(low.types.size());
  if (nverts > core::kMaxId || nelems > core::kMaxId) {
    return absl::InvalidArgumentError("the mesh is too large for 32-bit ids");
  }
  for (Id v : m.cell2verts) {
    if (v < 0 || v >= nverts)
      return absl::InvalidArgumentError(absl::StrCat("mesh cell vertex ", v, " is out of range"));
  }
  if (low.types.empty() && low.verts.empty() && low.tags.empty() && low.offsets.size() <= 1) return absl::OkStatus();
  if (low.offsets.size() != low.types.size() + 1 || low.tags.size() != low.types.size() || low.offsets[0] != 0 ||
      static_cast<size_t>(low.offsets.back()) != low.verts.size()) {
    return absl::InvalidArgumentError("lower-dimensional cell arrays are inconsistent");
  }
  for (size_t c = 0; c < low.types.size(); ++c) {
    const core::LowerCellType type = low.types[c];
    if (gmsh::TypeOfLower(type) == 0 || low.offsets[c + 1] - low.offsets[c] != core::VertsPerLowerCell(type)) {
      return absl::InvalidArgumentError(absl::StrCat("lower-dimensional cell ", c, " is malformed"));
    }
    if (core::LowerCellDim(type) >= core::Dim(m.cell_type)) {
      return absl::InvalidArgumentError(
          absl::StrCat("lower-dimensional cell ", c, " is a ", core::LowerCellTypeName(type),
                       ", not of lower dimension than the ", core::CellTypeName(m.cell_type), " mesh"));
    }
  }
  for (Id v : low.verts) {
    if (v < 0 || v >= nverts) {
      return absl::InvalidArgumentError(absl::StrCat("lower-dimensional cell vertex ", v, " is out of range"));
    }
  }
  return absl::OkStatus();
}

class Writer {
 public:
  Writer(const MeshFile& file, bool binary) : file_(file), mesh_(file.mesh), binary_(binary) {}

  std::string Write41();
  std::string Write22();

 private:
  void Plan();
  int EntityOf(int dim, int32_t physical);
  const Id* ElementVerts(Id e, int* nv) const;
  int32_t ElementPhysical(Id e) const { return e < ncells_ ? mesh_.cell_blocks[e] : file_.lower.tags[e - ncells_]; }
  void MeshFormat(absl::string_view version);
  void Entities41();
  void Nodes41();
  void Elements41();
  void Nodes22();
  void Elements22();
  void PhysicalNames();
  // One $NodeData / $ElementData section: `components` values per node / cell, at time-step tag `step`.
  template <typename T>
  void Data(absl::string_view section, absl::string_view name, const std::vector<T>& values, int components = 1,
            int step = 0, double time = 0);
  // Provenance, then the named arrays (MeshFile::point_data / cell_data, or every one of
  // MeshFile::time_steps; element tags 1..ncells are the cells).
  void Provenance() {
    if (file_.input_node.size() == static_cast<size_t>(mesh_.nverts())) Data("NodeData", "input_node", file_.input_node);
    if (file_.input_cell.size() == static_cast<size_t>(ncells_)) Data("ElementData", "input_cell", file_.input_cell);
    const size_t nsteps = std::max<size_t>(1, file_.time_steps.size());
    for (size_t k = 0; k < nsteps; ++k) {
      const MeshFile::TimeStep* t = file_.time_steps.empty() ? nullptr : &file_.time_steps[k];
      for (const bool points : {true, false}) {
        for (const auto& [name, values] : points ? file_.point_data : file_.cell_data) {
          const std::vector<double>* v = &values;  // an array a step lacks: point_data / cell_data's
          if (t != nullptr) {
            const auto& step = points ? t->point_data : t->cell_data;
            if (const auto it = step.find(name); it != step.end()) v = &it->second;
          }
          Data(points ? "NodeData" : "ElementData", name, *v, file_.Components(points, name), static_cast<int>(k),
               t != nullptr ? t->time : 0);
        }
      }
    }
  }

  const MeshFile& file_;
  const core::Mesh& mesh_;
  const bool binary_;
  Id ncells_ = 0;
  Id nelems_ = 0;
  std::vector<Entity> entities_;
  std::map<std::pair<int, int32_t>, int> entity_index_;
  std::array<int32_t, 4> per_dim_ = {0, 0, 0, 0};
  std::vector<Run> runs_;
  int node_entity_ = -1;  // index into entities_
  Out out_;
};

int Writer::EntityOf(int dim, int32_t physical) {
  auto [it, inserted] = entity_index_.try_emplace({dim, physical}, static_cast<int>(entities_.size()));
  if (inserted) {
    Entity e;
    e.dim = dim;
    e.physical = physical;
    e.tag = ++per_dim_[dim];
    entities_.push_back(e);
  }
  return it->second;
}

const Id* Writer::ElementVerts(Id e, int* nv) const {
  if (e < ncells_) {
    *nv = mesh_.verts_per_cell();
    return mesh_.cell(e);
  }
  const core::LowerDimCells& low = file_.lower;
  const Id c = e - ncells_;
  *nv = low.offsets[c + 1] - low.offsets[c];
  return low.verts.data() + low.offsets[c];
}

void Writer::Plan() {
  ncells_ = mesh_.ncells();
  nelems_ = ncells_ + file_.lower.ncells();
  const int top = core::Dim(mesh_.cell_type);
  // Nodes go in an entity of the top dimension, so one must exist even for a mesh without cells.
  if (ncells_ == 0 && mesh_.nverts() > 0) EntityOf(top, 0);
  int last_dim = -1, last_entity = -1;
  int32_t last_physical = 0;
  for (Id e = 0; e < nelems_; ++e) {
    const bool is_cell = e < ncells_;
    const int type = is_cell ? gmsh::TypeOfCell(mesh_.cell_type) : gmsh::TypeOfLower(file_.lower.types[e - ncells_]);
    const int dim = is_cell ? top : core::LowerCellDim(file_.lower.types[e - ncells_]);
    const int32_t physical = ElementPhysical(e);
    // Block ids come in long runs; skip the map lookup while they do.
    if (dim != last_dim || physical != last_physical || last_entity < 0) {
      last_entity = EntityOf(dim, physical);
      last_dim = dim;
      last_physical = physical;
    }
    if (runs_.empty() || runs_.back().type != type || runs_.back().entity != last_entity) {
      runs_.push_back(Run{type, last_entity, e, 0});
    }
    ++runs_.back().count;
    int nv = 0;
    const Id* v = ElementVerts(e, &nv);
    std::array<double, 6>& box = entities_[last_entity].box;
    for (int j = 0; j < nv; ++j) {
      const double* x = &mesh_.coords[3 * static_cast<size_t>(v[j])];
      for (int d = 0; d < 3; ++d) {
        box[d] = std::min(box[d], x[d]);
        box[3 + d] = std::max(box[3 + d], x[d]);
      }
    }
  }
  for (Entity& e : entities_) {
    if (e.box[0] > e.box[3]) e.box.fill(0.0);  // an entity without vertices (no cells): any box will do
  }
  // Nodes go in a top-dimensional entity; one with a physical group, as gmsh miscounts nodes on others
  // when it re-saves the file.
  for (size_t i = 0; i < entities_.size(); ++i) {
    if (entities_[i].dim != top) continue;
    if (node_entity_ < 0) node_entity_ = static_cast<int>(i);
    if (entities_[i].physical != 0) {
      node_entity_ = static_cast<int>(i);
      break;
    }
  }
}

void Writer::MeshFormat(absl::string_view version) {
  out_.Str("$MeshFormat\n");
  out_.Str(version);
  out_.Str(binary_ ? " 1 8\n" : " 0 8\n");
  if (binary_) {
    out_.Raw<int32_t>(1);  // lets the reader detect the byte order
    out_.Char('\n');
  }
  out_.Str("$EndMeshFormat\n");
}

void Writer::PhysicalNames() {
  if (file_.physical_names.empty()) return;
  out_.Str("$PhysicalNames\n");
  out_.Int(static_cast<int64_t>(file_.physical_names.size()));
  out_.Char('\n');
  for (const auto& [key, name] : file_.physical_names) {
    out_.Int(key.first);
    out_.Char(' ');
    out_.Int(key.second);
    out_.Str(" \"");
    out_.Str(name);
    out_.Str("\"\n");
  }
  out_.Str("$EndPhysicalNames\n");
}

// One scalar per node / mesh cell, tags as written (1-based), at time step 0.
template <typename T>
void Writer::Data(absl::string_view section, absl::string_view name, const std::vector<T>& values, int components,
                  int step, double time) {
  const size_t n = values.size() / static_cast<size_t>(components);
  out_.Str(absl::StrCat("$", section, "\n1\n\"", name, "\"\n1\n"));
  out_.Double(time);
  out_.Str(absl::StrCat("\n3\n", step, "\n", components, "\n", n, "\n"));
  for (size_t i = 0; i < n; ++i) {
    if (binary_) {
      out_.Raw<int32_t>(static_cast<int32_t>(i + 1));
      for (int j = 0; j < components; ++j) out_.Raw<double>(static_cast<double>(values[i * components + j]));
    } else {
      out_.Int(static_cast<int64_t>(i + 1));
      for (int j = 0; j < components; ++j) {
        out_.Char(' ');
        if constexpr (std::is_floating_point_v<T>) {
          out_.Double(values[i * components + j]);
        } else {
          out_.Int(values[i * components + j]);
        }
      }
      out_.Char('\n');
    }
  }
  if (binary_) out_.Char('\n');
  out_.Str(absl::StrCat("$End", section, "\n"));
}

void Writer::Entities41() {
  out_.Str("$Entities\n");
  std::array<std::vector<const Entity*>, 4> by_dim;
  for (const Entity& e : entities_) by_dim[e.dim].push_back(&e);  // tags ascend within each dimension
  if (binary_) {
    for (int d = 0; d < 4; ++d) out_.Raw<uint64_t>(by_dim[d].size());
    for (int d = 0; d < 4; ++d) {
      for (const Entity* e : by_dim[d]) {
        out_.Raw<int32_t>(e->tag);
        out_.RawArray(e->box.data(), d == 0 ? 3 : 6);
        out_.Raw<uint64_t>(e->physical != 0 ? 1 : 0);
        if (e->physical != 0) out_.Raw<int32_t>(e->physical);
        if (d > 0) out_.Raw<uint64_t>(0);  // no bounding entities
      }
    }
    out_.Char('\n');
  } else {
    for (int d = 0; d < 4; ++d) {
      out_.Int(static_cast<int64_t>(by_dim[d].size()));
      out_.Char(d < 3 ? ' ' : '\n');
    }
    for (int d = 0; d < 4; ++d) {
      for (const Entity* e : by_dim[d]) {
        out_.Int(e->tag);
        for (int k = 0; k < (d == 0 ? 3 : 6); ++k) {
          out_.Char(' ');
          out_.Double(e->box[k]);
        }
        out_.Str(e->physical != 0 ? " 1 " : " 0");
        if (e->physical != 0) out_.Int(e->physical);
        out_.Str(d > 0 ? " 0\n" : "\n");
      }
    }
  }
  out_.Str("$EndEntities\n");
}

void Writer::Nodes41() {
  const Id n = mesh_.nverts();
  out_.Str("$Nodes\n");
  const int dim = core::Dim(mesh_.cell_type);
  const int32_t entity = n > 0 ? entities_[node_entity_].tag : 0;
  if (binary_) {
    const uint64_t head[4] = {n > 0 ? 1u : 0u, static_cast<uint64_t>(n), n > 0 ? 1u : 0u, static_cast<uint64_t>(n)};
    out_.RawArray(head, 4);
    if (n > 0) {
      out_.Raw<int32_t>(dim);
      out_.Raw<int32_t>(entity);
      out_.Raw<int32_t>(0);  // not parametric
      out_.Raw<uint64_t>(n);
      char* p = out_.Grow(8 * static_cast<size_t>(n));
      for (Id i = 0; i < n; ++i) p = Put<uint64_t>(p, static_cast<uint64_t>(i) + 1);
      out_.RawArray(mesh_.coords.data(), mesh_.coords.size());
    }
    out_.Char('\n');
  } else {
    out_.Str(n > 0 ? "1 " : "0 ");
    out_.Int(n);
    out_.Str(n > 0 ? " 1 " : " 0 ");
    out_.Int(n);
    out_.Char('\n');
    if (n > 0) {
      out_.Int(dim);
      out_.Char(' ');
      out_.Int(entity);
      out_.Str(" 0 ");
      out_.Int(n);
      out_.Char('\n');
      for (Id i = 0; i < n; ++i) {
        out_.Int(i + 1);
        out_.Char('\n');
      }
      for (Id i = 0; i < n; ++i) {
        const double* x = &mesh_.coords[3 * static_cast<size_t>(i)];
        out_.Double(x[0]);
        out_.Char(' ');
        out_.Double(x[1]);
        out_.Char(' ');
        out_.Double(x[2]);
        out_.Char('\n');
      }
    }
  }
  out_.Str("$EndNodes\n");
}

void Writer::Elements41() {
  out_.Str("$Elements\n");
  const uint64_t m = static_cast<uint64_t>(nelems_);
  if (binary_) {
    const uint64_t head[4] = {runs_.size(), m, m > 0 ? 1u : 0u, m};
    out_.RawArray(head, 4);
  } else {
    out_.Int(static_cast<int64_t>(runs_.size()));
    out_.Char(' ');
    out_.Int(nelems_);
    out_.Str(m > 0 ? " 1 " : " 0 ");
    out_.Int(nelems_);
    out_.Char('\n');
  }
  for (const Run& run : runs_) {
    const Entity& entity = entities_[run.entity];
    if (binary_) {
      out_.Raw<int32_t>(entity.dim);
      out_.Raw<int32_t>(entity.tag);
      out_.Raw<int32_t>(run.type);
      out_.Raw<uint64_t>(run.count);
      int nv = 0;
      ElementVerts(run.first, &nv);
      char* p = out_.Grow(8 * (1 + static_cast<size_t>(nv)) * run.count);
      for (Id e = run.first; e < run.first + run.count; ++e) {
        const Id* v = ElementVerts(e, &nv);
        p = Put<uint64_t>(p, static_cast<uint64_t>(e) + 1);
        for (int j = 0; j < nv; ++j) p = Put<uint64_t>(p, static_cast<uint64_t>(v[j]) + 1);
      }
    } else {
      out_.Int(entity.dim);
      out_.Char(' ');
      out_.Int(entity.tag);
      out_.Char(' ');
      out_.Int(run.type);
      out_.Char(' ');
      out_.Int(run.count);
      out_.Char('\n');
      for (Id e = run.first; e < run.first + run.count; ++e) {
        int nv = 0;
        const Id* v = ElementVerts(e, &nv);
        out_.Int(e + 1);
        for (int j = 0; j < nv; ++j) {
          out_.Char(' ');
          out_.Int(static_cast<int64_t>(v[j]) + 1);
        }
        out_.Char('\n');
      }
    }
  }
  if (binary_) out_.Char('\n');
  out_.Str("$EndElements\n");
}

void Writer::Nodes22() {
  const Id n = mesh_.nverts();
  out_.Str("$Nodes\n");
  out_.Int(n);
  out_.Char('\n');
  if (binary_) {
    char* p = out_.Grow((4 + 24) * static_cast<size_t>(n));
    for (Id i = 0; i < n; ++i) {
      p = Put<int32_t>(p, i + 1);
      std::memcpy(p, &mesh_.coords[3 * static_cast<size_t>(i)], 24);
      p += 24;
    }
    out_.Char('\n');
  } else {
    for (Id i = 0; i < n; ++i) {
      const double* x = &mesh_.coords[3 * static_cast<size_t>(i)];
      out_.Int(i + 1);
      for (int d = 0; d < 3; ++d) {
        out_.Char(' ');
        out_.Double(x[d]);
      }
      out_.Char('\n');
    }
  }
  out_.Str("$EndNodes\n");
}

void Writer::Elements22() {
  out_.Str("$Elements\n");
  out_.Int(nelems_);
  out_.Char('\n');
  // Two tags per element: the physical tag, then the elementary (entity) tag.
  for (const Run& run : runs_) {
    const Entity& entity = entities_[run.entity];
    int nv = 0;
    ElementVerts(run.first, &nv);
    if (binary_) {
      out_.Raw<int32_t>(run.type);
      out_.Raw<int32_t>(run.count);
      out_.Raw<int32_t>(2);
      char* p = out_.Grow(4 * (3 + static_cast<size_t>(nv)) * run.count);
      for (Id e = run.first; e < run.first + run.count; ++e) {
        const Id* v = ElementVerts(e, &nv);
        p = Put<int32_t>(p, e + 1);
        p = Put<int32_t>(p, entity.physical);
        p = Put<int32_t>(p, entity.tag);
        for (int j = 0; j < nv; ++j) p = Put<int32_t>(p, v[j] + 1);
      }
    } else {
      for (Id e = run.first; e < run.first + run.count; ++e) {
        const Id* v = ElementVerts(e, &nv);
        out_.Int(e + 1);
        out_.Char(' ');
        out_.Int(run.type);
        out_.Str(" 2 ");
        out_.Int(entity.physical);
        out_.Char(' ');
        out_.Int(entity.tag);
        for (int j = 0; j < nv; ++j) {
          out_.Char(' ');
          out_.Int(v[j] + 1);
        }
        out_.Char('\n');
      }
    }
  }
  if (binary_) out_.Char('\n');
  out_.Str("$EndElements\n");
}

std::string Writer::Write41() {
  Plan();
  const size_t nv = mesh_.coords.size() / 3;
  out_.Reserve(binary_ ? 1024 + 64 * entities_.size() + 32 * nv + 8 * (mesh_.cell2verts.size() + nelems_) +
                             8 * file_.lower.verts.size() + 20 * runs_.size()
                       : 1024 + 80 * entities_.size() + 64 * nv + 8 * (mesh_.cell2verts.size() + nelems_));
  MeshFormat("4.1");
  PhysicalNames();
  Entities41();
  Nodes41();
  Elements41();
  Provenance();
  return out_.Take();
}

std::string Writer::Write22() {
  Plan();
  MeshFormat("2.2");
  PhysicalNames();
  Nodes22();
  Elements22();
  Provenance();
  return out_.Take();
}

}  // namespace

absl::StatusOr<std::string> FormatGmsh(const MeshFile& file, const WriteOptions& options) {
  if (options.gmsh_version != "4.1" && options.gmsh_version != "2.2") {
    return absl::InvalidArgumentError(
        absl::StrCat("Gmsh version '", options.gmsh_version, "' is not one meshadapt writes; use 4.1 or 2.2"));
  }
  if (options.encoding != Encoding::kAscii && options.encoding != Encoding::kBinary) {
    return absl::InvalidArgumentError(
        absl::StrCat("Gmsh files are ascii or binary, not ", EncodingName(options.encoding)));
  }
  const absl::Status valid = CheckInput(file);
  if (!valid.ok()) return absl::InvalidArgumentError(absl::StrCat("cannot write Gmsh: ", valid.message()));
  if (options.gmsh_version == "4.1") {
    // MSH 4.1 readers (gmsh's own included) take -p as "in group p, orientation reversed".
    auto negative = [](const std::vector<int32_t>& tags) {
      return std::find_if(tags.begin(), tags.end(), [](int32_t t) { return t < 0; });
    };
    for (const std::vector<int32_t>* tags : {&file.mesh.cell_blocks, &file.lower.tags}) {
      if (auto it = negative(*tags); it != tags->end()) {
        return absl::InvalidArgumentError(absl::StrCat(
            "cannot write Gmsh 4.1: ", tags == &file.mesh.cell_blocks ? "block id " : "lower-dimensional cell tag ",
            *it, " is negative, which MSH 4.1 reads as a reversed orientation; write MSH 2.2 or VTK instead"));
      }
    }
  }
  Writer writer(file, options.encoding == Encoding::kBinary);
  return options.gmsh_version == "4.1" ? writer.Write41() : writer.Write22();
}

}  // namespace meshadapt::io
