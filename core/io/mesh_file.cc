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
#include "core/io/abaqus.h"
#include "core/io/exodus.h"
#include "core/io/gmsh.h"
#include "core/io/io_util.h"
#include "core/io/medit.h"
#include "core/io/mfem.h"
#include "core/io/vtk_legacy.h"
#include "core/io/vtu.h"
#include "core/status_macros.h"

namespace meshadapt::io {

bool IsKeptDataArray(absl::string_view name) {
  for (absl::string_view kept : kKeptDataArrays) {
    if (name == kept) return true;
  }
  return false;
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
  if (ext == ".mesh") return FileFormat::kMedit;
  if (ext == ".inp") return FileFormat::kAbaqus;
  return absl::InvalidArgumentError(absl::StrCat(path, ": unknown file extension '", ext,
                                                 "'; expected .msh, .vtk, .vtu, .exo, .mesh or .inp"));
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

absl::StatusOr<MeshFile> ParseMeshFile(absl::string_view bytes, absl::string_view name) {
  // Sniff the first non-blank bytes rather than trusting the extension.
  size_t start = 0;
  while (start < bytes.size() && std::isspace(static_cast<unsigned char>(bytes[start]))) ++start;
  const absl::string_view head = bytes.substr(start, 256);
  if (absl::StartsWith(head, "$MeshFormat")) return ParseGmsh(bytes, name);
  if (absl::StartsWith(head, "# vtk DataFile")) return ParseVtkLegacy(bytes, name);
  if (absl::StartsWith(head, "<?xml") || absl::StartsWith(head, "<VTKFile")) return ParseVtu(bytes, name);
  if (LooksLikeNetcdf(bytes.substr(0, 8))) {
    const TempPath tmp;
    if (tmp.path().empty()) return absl::InternalError("cannot create a scratch file for Exodus");
    RETURN_IF_ERROR(WriteFileBytes(tmp.path(), bytes));
    absl::StatusOr<MeshFile> file = ReadExodus(tmp.path());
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

absl::StatusOr<MeshFile> ReadMeshFile(const std::string& path) {
  ASSIGN_OR_RETURN(FileBytes bytes, FileBytes::Open(path));
  if (LooksLikeNetcdf(bytes.view().substr(0, 8))) return ReadExodus(path);
  return ParseMeshFile(bytes.view(), path);
}

absl::StatusOr<std::string> FormatMeshFile(const MeshFile& file, FileFormat format, const WriteOptions& options) {
  if (options.encoding == Encoding::kBase64 && format != FileFormat::kVtu) {
    return absl::InvalidArgumentError("base64 encoding exists only for .vtu files");
  }
  if (format == FileFormat::kExodus) {
    const TempPath tmp;
    if (tmp.path().empty()) return absl::InternalError("cannot create a scratch file for Exodus");
    RETURN_IF_ERROR(WriteExodus(tmp.path(), file));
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
    case FileFormat::kMfem:
    case FileFormat::kMedit:
    case FileFormat::kAbaqus:
      break;
  }
  return absl::InternalError("unknown format");
}

absl::Status WriteMeshFile(const std::string& path, const MeshFile& file, const WriteOptions& options) {
  ASSIGN_OR_RETURN(FileFormat format, OutputFormatFromPath(path, options));
  if (format == FileFormat::kExodus) return WriteExodus(path, file);
  ASSIGN_OR_RETURN(std::string bytes, FormatMeshFile(file, format, options));
  return WriteFileBytes(path, bytes);
}

}  // namespace meshadapt::io
