// SPDX-License-Identifier: Apache-2.0
#include "core/io/mesh_file.h"

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <cstdlib>
#include <set>
#include <unistd.h>

#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "core/io/abaqus.h"
#include "core/io/cgns.h"
#include "core/io/exodus.h"
#include "core/io/gmsh.h"
#include "core/io/io_util.h"
#include "core/io/medit.h"
#include "core/io/mfem.h"
#include "core/io/vtk_common.h"
#include "core/io/vtk_legacy.h"
#include "core/io/vtu.h"
#include "core/status_macros.h"

namespace meshadapt::io {

bool ReadOptions::Named(absl::string_view name) const {
  return std::find(data_arrays.begin(), data_arrays.end(), name) != data_arrays.end();
}

ReadOptions::Action ReadOptions::ForArray(absl::string_view name, int64_t components) const {
  if (!Keeps(name)) return Action::kSkip;
  if (components == 1) return Action::kRead;
  if (vector_arrays) return components >= 1 && components <= kMaxComponents ? Action::kRead : Action::kRefuse;
  return Named(name) ? Action::kRefuse : Action::kSkip;
}

int MeshFile::Components(bool points, const std::string& name) const {
  const std::map<std::string, int>& m = points ? point_components : cell_components;
  const auto it = m.find(name);
  return it == m.end() ? 1 : it->second;
}

bool ReadOptions::Keeps(absl::string_view name) const {
  if (std::find(data_arrays.begin(), data_arrays.end(), name) != data_arrays.end()) return true;
  // Everything else with all_data_arrays, but the arrays the readers take blocks and provenance from.
  return all_data_arrays && vtk::BlockIdPriority(name) < 0 && name != "input_cell" && name != "input_node";
}

absl::StatusOr<const std::vector<double>*> FindDataArray(const MeshFile& file, absl::string_view name,
                                                         bool* on_points, int* components) {
  const std::string key(name);
  for (const bool points : {true, false}) {
    const auto& data = points ? file.point_data : file.cell_data;
    if (const auto it = data.find(key); it != data.end()) {
      *on_points = points;
      if (components != nullptr) *components = file.Components(points, key);
      return &it->second;
    }
  }
  const auto list = [](const std::vector<std::string>& names) {
    return names.empty() ? std::string("none") : absl::StrJoin(names, ", ");
  };
  const bool listed = std::find(file.point_array_names.begin(), file.point_array_names.end(), key) !=
                          file.point_array_names.end() ||
                      std::find(file.cell_array_names.begin(), file.cell_array_names.end(), key) !=
                          file.cell_array_names.end();
  return absl::InvalidArgumentError(absl::StrCat(
      listed ? "the file's array " : "the file has no point or cell array ", name,
      listed ? " is not a numeric array with one tuple per node or mesh cell" : "", " (point arrays: ",
      list(file.point_array_names), "; cell arrays: ", list(file.cell_array_names), ")"));
}

absl::Status CheckDataArrays(const MeshFile& file) {
  for (const auto* data : {&file.point_data, &file.cell_data}) {
    const bool cells = data == &file.cell_data;
    for (const auto& [name, values] : *data) {
      const char* what = cells ? "cell data" : "point data";
      const int components = file.Components(!cells, name);
      if (components < 1 || components > kMaxComponents) {
        return absl::InvalidArgumentError(absl::StrCat(what, " array ", name, ": ", components,
                                                       " components; 1 to ", kMaxComponents, " are written"));
      }
      const size_t want = static_cast<size_t>(cells ? file.mesh.ncells() : file.mesh.nverts()) * components;
      const bool word = !name.empty() && std::all_of(name.begin(), name.end(), [](char c) {
        return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.';
      });
      if (!word || name == "block_id" || name == "input_cell" || name == "input_node") {
        return absl::InvalidArgumentError(absl::StrCat(what, " array '", name,
                                                       "': not a name the writers take (letters, digits, _ - .; "
                                                       "not block_id, input_cell or input_node)"));
      }
      if (values.size() != want) {
        return absl::InvalidArgumentError(absl::StrCat(what, " array ", name, " has ", values.size(), " values for ",
                                                       cells ? file.mesh.ncells() : file.mesh.nverts(),
                                                       cells ? " cells" : " nodes", " of ", components,
                                                       components == 1 ? " component" : " components"));
      }
    }
  }
  // Each time step holds arrays of point_data / cell_data (the variables are defined from those), sized alike.
  for (size_t k = 0; k < file.time_steps.size(); ++k) {
    const MeshFile::TimeStep& t = file.time_steps[k];
    for (const auto& [data, all] : {std::pair{&t.point_data, &file.point_data}, std::pair{&t.cell_data, &file.cell_data}}) {
      for (const auto& [name, values] : *data) {
        const auto it = all->find(name);
        if (it == all->end() || values.size() != it->second.size()) {
          return absl::InvalidArgumentError(absl::StrCat("time step ", k + 1, ": array ", name,
                                                         " is not one of the mesh's data arrays or has ",
                                                         values.size(), " values"));
        }
      }
    }
  }
  return absl::OkStatus();
}

absl::string_view FileFormatName(FileFormat format) {
  switch (format) {
    case FileFormat::kGmsh:
      return "gmsh";
    case FileFormat::kVtkLegacy:
      return "vtk";
    case FileFormat::kVtu:
      return "vtu";
    case FileFormat::kExodus:
      return "exodus";
    case FileFormat::kCgns:
      return "cgns";
    case FileFormat::kMfem:
      return "mfem";
    case FileFormat::kMedit:
      return "medit";
    case FileFormat::kAbaqus:
      return "abaqus";
  }
  return "?";
}

namespace {

// A scratch file for formats whose library wants a path (Exodus); removed when this goes away.
class TempPath {
 public:
  TempPath() {
    const char* dir = std::getenv("TMPDIR");
    std::string tmpl = absl::StrCat(dir && *dir ? dir : "/tmp", "/meshadapt-XXXXXX");
    const int fd = mkstemp(tmpl.data());
    if (fd >= 0) {
      close(fd);
      path_ = tmpl;
    }
  }
  TempPath(const TempPath&) = delete;
  TempPath& operator=(const TempPath&) = delete;
  ~TempPath() {
    if (!path_.empty()) std::remove(path_.c_str());
  }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

// Gmsh and VTK carry sets as lower-dimensional cells (and Gmsh names as physical names).
MeshFile Flatten(const MeshFile& file) {
  MeshFile out = file;
  out.sets = core::MeshSets();
  const core::LowerDimCells extra = core::LowerCellsFromSets(file.mesh, file.sets, &out.physical_names);
  for (core::Id c = 0; c < extra.ncells(); ++c) {
    out.lower.Add(extra.types[c], extra.verts.data() + extra.offsets[c], extra.tags[c]);
  }
  return out;
}

// Files a library reads by path: CGNS (ADF, or HDF5 with a CGNS tree) or Exodus (netCDF, netCDF-4).
absl::StatusOr<MeshFile> ReadLibraryFile(const std::string& path, absl::string_view head, const ReadOptions& options) {
  if (LooksLikeAdf(head) || (absl::StartsWith(head, "\x89HDF") && IsCgnsFile(path))) return ReadCgns(path);
  // A .cgns name on an HDF5 file without a CGNS tree: libcgns says what is wrong, not libexodus.
  if (absl::StartsWith(head, "\x89HDF") && absl::EndsWithIgnoreCase(path, ".cgns")) return ReadCgns(path);
  return ReadExodus(path, options);
}

}  // namespace

core::MeshSets CollectSets(const MeshFile& file, core::LowerDimCells* rest) {
  core::MeshSets sets = file.sets;
  const core::MeshSets lower = core::SetsFromLowerCells(file.mesh, file.lower, file.physical_names, rest);
  std::set<int32_t> side_ids, node_ids;
  for (const core::SideSet& s : sets.side_sets) side_ids.insert(s.id);
  for (const core::NodeSet& s : sets.node_sets) node_ids.insert(s.id);
  for (const core::SideSet& s : lower.side_sets) {
    if (!side_ids.count(s.id)) sets.side_sets.push_back(s);
  }
  for (const core::NodeSet& s : lower.node_sets) {
    if (!node_ids.count(s.id)) sets.node_sets.push_back(s);
  }
  for (const auto& [id, name] : lower.block_names) sets.block_names.emplace(id, name);
  return sets;
}

absl::string_view EncodingName(Encoding encoding) {
  switch (encoding) {
    case Encoding::kAscii:
      return "ascii";
    case Encoding::kBinary:
      return "binary";
    case Encoding::kBase64:
      return "base64";
  }
  return "?";
}

absl::StatusOr<FileFormat> FormatFromPath(absl::string_view path) {
  const size_t dot = path.rfind('.');
  const std::string ext = dot == absl::string_view::npos ? "" : absl::AsciiStrToLower(path.substr(dot));
  if (ext == ".msh") return FileFormat::kGmsh;
  if (ext == ".vtk") return FileFormat::kVtkLegacy;
  if (ext == ".vtu") return FileFormat::kVtu;
  if (ext == ".exo" || ext == ".e" || ext == ".ex2") return FileFormat::kExodus;
  if (ext == ".cgns") return FileFormat::kCgns;
  if (ext == ".mesh") return FileFormat::kMedit;
  if (ext == ".inp") return FileFormat::kAbaqus;
  return absl::InvalidArgumentError(absl::StrCat(path, ": unknown file extension '", ext,
                                                 "'; expected .msh, .vtk, .vtu, .exo, .cgns, .mesh or .inp"));
}

absl::StatusOr<FileFormat> OutputFormatFromPath(absl::string_view path, const WriteOptions& options) {
  ASSIGN_OR_RETURN(FileFormat format, FormatFromPath(path));
  if (format == FileFormat::kMedit) {
    if (options.mesh_format != FileFormat::kMedit && options.mesh_format != FileFormat::kMfem) {
      return absl::InvalidArgumentError(".mesh is written as MEDIT or MFEM only");
    }
    return options.mesh_format;
  }
  return format;
}

absl::StatusOr<MeshFile> ParseMeshFile(absl::string_view bytes, absl::string_view name,
                                       const ReadOptions& options) {
  // Sniff the first non-blank bytes rather than trusting the extension.
  size_t start = 0;
  while (start < bytes.size() && std::isspace(static_cast<unsigned char>(bytes[start]))) ++start;
  const absl::string_view head = bytes.substr(start, 256);
  if (absl::StartsWith(head, "$MeshFormat")) return ParseGmsh(bytes, name, options);
  if (absl::StartsWith(head, "# vtk DataFile")) return ParseVtkLegacy(bytes, name, options);
  if (absl::StartsWith(head, "<?xml") || absl::StartsWith(head, "<VTKFile")) return ParseVtu(bytes, name, options);
  if (LooksLikeNetcdf(bytes.substr(0, 8)) || LooksLikeAdf(bytes.substr(0, 64))) {
    const TempPath tmp;
    if (tmp.path().empty()) return absl::InternalError("cannot create a scratch file for Exodus / CGNS");
    RETURN_IF_ERROR(WriteFileBytes(tmp.path(), bytes));
    absl::StatusOr<MeshFile> file = ReadLibraryFile(tmp.path(), bytes.substr(0, 64), options);
    if (!file.ok()) return absl::Status(file.status().code(), absl::StrCat(name, ": ", file.status().message()));
    return file;
  }
  // .mesh is MFEM or MEDIT: the content decides; the first line tells.
  if (LooksLikeMfem(head)) return ParseMfem(bytes, name);
  if (LooksLikeMedit(bytes.substr(0, 4096))) return ParseMedit(bytes, name);
  if (LooksLikeAbaqus(head)) return ParseAbaqus(bytes, name);
  if (bytes.empty()) return absl::InvalidArgumentError(absl::StrCat(name, ": the file is empty"));
  // Content that matches nothing: the extension's reader words what is wrong.
  const absl::StatusOr<FileFormat> by_name = FormatFromPath(name);
  if (by_name.ok() && *by_name == FileFormat::kMedit) return ParseMedit(bytes, name);
  if (by_name.ok() && *by_name == FileFormat::kAbaqus) return ParseAbaqus(bytes, name);
  return absl::InvalidArgumentError(absl::StrCat(
      name,
      ": byte offset 0: not a mesh file meshadapt reads (expected '$MeshFormat' for Gmsh, '# vtk DataFile' "
      "for VTK legacy, '<VTKFile' for VTU, 'MFEM mesh v1.0' for MFEM, 'MeshVersionFormatted' for MEDIT or an "
      "Abaqus *keyword)"));
}

absl::StatusOr<MeshFile> ReadMeshFile(const std::string& path, const ReadOptions& options) {
  ASSIGN_OR_RETURN(FileBytes bytes, FileBytes::Open(path));
  const absl::string_view head = bytes.view().substr(0, 64);
  if (LooksLikeNetcdf(head.substr(0, 8)) || LooksLikeAdf(head)) return ReadLibraryFile(path, head, options);
  if (absl::StatusOr<FileFormat> format = FormatFromPath(path); format.ok() && *format == FileFormat::kCgns) {
    return ReadCgns(path);
  }
  return ParseMeshFile(bytes.view(), path, options);
}

absl::StatusOr<std::string> FormatMeshFile(const MeshFile& file, FileFormat format, const WriteOptions& options) {
  if (options.encoding == Encoding::kBase64 && format != FileFormat::kVtu) {
    return absl::InvalidArgumentError("base64 encoding exists only for .vtu files");
  }
  RETURN_IF_ERROR(CheckDataArrays(file));
  if (format == FileFormat::kExodus || format == FileFormat::kCgns) {
    const TempPath tmp;
    if (tmp.path().empty()) return absl::InternalError("cannot create a scratch file for Exodus / CGNS");
    RETURN_IF_ERROR(format == FileFormat::kExodus ? WriteExodus(tmp.path(), file) : WriteCgns(tmp.path(), file));
    return ReadFileBytes(tmp.path());
  }
  // MFEM, MEDIT and Abaqus take the sets in any form (CollectSets).
  if (format == FileFormat::kMfem) return FormatMfem(file, options.warnings);
  if (format == FileFormat::kMedit) return FormatMedit(file, options.warnings);
  if (format == FileFormat::kAbaqus) return FormatAbaqus(file, options.warnings);
  if (!file.sets.side_sets.empty() || !file.sets.node_sets.empty() || !file.sets.block_names.empty()) {
    return FormatMeshFile(Flatten(file), format, options);
  }
  switch (format) {
    case FileFormat::kGmsh:
      return FormatGmsh(file, options);
    case FileFormat::kVtkLegacy:
      return FormatVtkLegacy(file, options);
    case FileFormat::kVtu:
      return FormatVtu(file, options);
    case FileFormat::kExodus:
    case FileFormat::kCgns:
    case FileFormat::kMfem:
    case FileFormat::kMedit:
    case FileFormat::kAbaqus:
      break;
  }
  return absl::InternalError("unknown format");
}

absl::Status WriteMeshFile(const std::string& path, const MeshFile& file, const WriteOptions& options,
                           std::vector<std::string>* warnings) {
  WriteOptions with = options;
  if (warnings != nullptr) with.warnings = warnings;
  ASSIGN_OR_RETURN(FileFormat format, OutputFormatFromPath(path, with));
  RETURN_IF_ERROR(CheckDataArrays(file));
  if (format == FileFormat::kExodus || format == FileFormat::kCgns) {
    int64_t dropped = 0;
    RETURN_IF_ERROR(format == FileFormat::kExodus ? WriteExodus(path, file, &dropped) : WriteCgns(path, file, &dropped));
    if (dropped > 0 && with.warnings != nullptr) {
      with.warnings->push_back(absl::StrCat(
          path, ": ", dropped, " lower-dimensional cells not written (",
          format == FileFormat::kExodus ? "Exodus has no form for cells with tag 0, cells that are no facet of the mesh, "
                                          "or lines of a hex mesh"
                                        : "CGNS sections hold only the mesh's facets here: lines of a hex mesh, triangles",
          ")"));
    }
    return absl::OkStatus();
  }
  ASSIGN_OR_RETURN(std::string bytes, FormatMeshFile(file, format, with));
  return WriteFileBytes(path, bytes);
}

}  // namespace meshadapt::io
