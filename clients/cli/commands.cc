// SPDX-License-Identifier: Apache-2.0
#include "clients/cli/commands.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <type_traits>
#include <utility>

#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "absl/strings/string_view.h"
#include "clients/cli/render/histogram_plot.h"
#include "clients/cli/refine_remote.h"
#include "clients/cli/render/surface.h"
#include "clients/coarsen_client.h"
#include "clients/health_client.h"
#include "core/boundary_model.h"
#include "core/field_transfer.h"
#include "core/io/vtk_common.h"
#include "core/parallel.h"
#include "core/provenance.h"
#include "core/quality.h"
#include "core/region.h"
#include "core/region_piece.h"
#include "core/size_field.h"
#include "core/validate.h"
#include "nlohmann/json.hpp"

namespace meshadapt::cli {
namespace {

using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point since) { return std::chrono::duration<double>(Clock::now() - since).count(); }

struct Info {
  io::MeshFile file;
  core::MeshSets sets;  // io::CollectSets: Exodus sets and block names, Gmsh / VTK physical groups
  core::ValidationReport report;
  absl::Status validation;
  core::QualitySummary quality;
  double read_seconds = 0;
};

// The bounding box over the nodes the cells use (unused nodes may be anywhere).
void BoundingBox(const core::Mesh& mesh, double lo[3], double hi[3]) {
  for (int k = 0; k < 3; ++k) {
    lo[k] = std::numeric_limits<double>::infinity();
    hi[k] = -std::numeric_limits<double>::infinity();
  }
  for (core::Id v = 0; v < mesh.nverts(); ++v) {
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::min(lo[k], mesh.coords[3 * static_cast<int64_t>(v) + k]);
      hi[k] = std::max(hi[k], mesh.coords[3 * static_cast<int64_t>(v) + k]);
    }
  }
}

std::map<int32_t, int64_t> CountBy(const std::vector<int32_t>& tags) {
  std::map<int32_t, int64_t> counts;
  for (int32_t t : tags) ++counts[t];
  return counts;
}

std::map<std::string, int64_t> LowerCounts(const core::LowerDimCells& lower) {
  std::map<std::string, int64_t> counts;
  for (core::LowerCellType t : lower.types) ++counts[std::string(core::LowerCellTypeName(t))];
  return counts;
}

void PrintText(const std::string& path, const Info& info, std::ostream& out) {
  const core::Mesh& mesh = info.file.mesh;
  out << "file:       " << path << "\n";
  out << "cell type:  " << core::CellTypeName(mesh.cell_type) << "\n";
  out << "nodes:      " << mesh.nverts() << "\n";
  out << "cells:      " << mesh.ncells() << "\n";
  double lo[3], hi[3];
  BoundingBox(mesh, lo, hi);
  out << absl::StrFormat("bounds:     [%g, %g] x [%g, %g] x [%g, %g]\n", lo[0], hi[0], lo[1], hi[1], lo[2], hi[2]);
  out << "blocks:    ";
  for (const auto& [block, n] : CountBy(mesh.cell_blocks)) {
    const auto name = info.sets.block_names.find(block);
    out << " " << block << (name == info.sets.block_names.end() ? "" : " \"" + name->second + "\"") << " (" << n
        << " cells)";
  }
  out << "\n";
  for (const core::SideSet& s : info.sets.side_sets) {
    out << "side set:   " << s.id << (s.name.empty() ? "" : " \"" + s.name + "\"") << " (" << s.size() << " facets)\n";
  }
  for (const core::NodeSet& s : info.sets.node_sets) {
    out << "node set:   " << s.id << (s.name.empty() ? "" : " \"" + s.name + "\"") << " (" << s.size() << " nodes)\n";
  }
  if (info.file.lower.ncells() > 0) {
    out << "lower-dim: ";
    for (const auto& [type, n] : LowerCounts(info.file.lower)) out << " " << n << " " << type;
    out << " (tags:";
    for (const auto& [tag, n] : CountBy(info.file.lower.tags)) out << " " << tag;
    out << ")\n";
  }
  if (info.validation.ok()) {
    out << absl::StrFormat("quality:    scaled Jacobian min %.4f (cell %d), mean %.4f, max %.4f\n", info.quality.min,
                           info.quality.min_cell, info.quality.mean, info.quality.max);
    out << "histogram: ";
    constexpr double kWidth = 2.0 / core::QualitySummary::kBins;
    for (int b = 0; b < core::QualitySummary::kBins; ++b) {
      if (info.quality.histogram[b] == 0) continue;
      out << absl::StrFormat(" [%.1f,%.1f):%d", -1 + b * kWidth, -1 + (b + 1) * kWidth, info.quality.histogram[b]);
    }
    out << "\n";
    out << "validation: valid\n";
  } else {
    out << "validation: INVALID: " << info.validation.message() << "\n";
  }
  for (const std::string& w : info.file.warnings) out << "warning:    " << w << "\n";
  for (const std::string& w : info.report.warnings) out << "warning:    " << w << "\n";
}

void PrintJson(const std::string& path, const Info& info, std::ostream& out) {
  const core::Mesh& mesh = info.file.mesh;
  nlohmann::ordered_json j;
  j["file"] = path;
  j["cell_type"] = std::string(core::CellTypeName(mesh.cell_type));
  j["nodes"] = mesh.nverts();
  j["cells"] = mesh.ncells();
  double lo[3], hi[3];
  BoundingBox(mesh, lo, hi);
  j["bounds"] = {{"min", {lo[0], lo[1], lo[2]}}, {"max", {hi[0], hi[1], hi[2]}}};
  nlohmann::ordered_json blocks = nlohmann::ordered_json::array();
  for (const auto& [block, n] : CountBy(mesh.cell_blocks)) {
    nlohmann::ordered_json b = {{"id", block}};
    if (const auto name = info.sets.block_names.find(block); name != info.sets.block_names.end()) b["name"] = name->second;
    b["cells"] = n;
    blocks.push_back(std::move(b));
  }
  j["blocks"] = blocks;
  nlohmann::ordered_json side_sets = nlohmann::ordered_json::array();
  for (const core::SideSet& s : info.sets.side_sets) {
    side_sets.push_back({{"id", s.id}, {"name", s.name}, {"facets", s.size()}});
  }
  j["side_sets"] = side_sets;
  nlohmann::ordered_json node_sets = nlohmann::ordered_json::array();
  for (const core::NodeSet& s : info.sets.node_sets) {
    node_sets.push_back({{"id", s.id}, {"name", s.name}, {"nodes", s.size()}});
  }
  j["node_sets"] = node_sets;
  nlohmann::ordered_json lower = nlohmann::ordered_json::object();
  for (const auto& [type, n] : LowerCounts(info.file.lower)) lower[type] = n;
  j["lower_dim_cells"] = lower;
  nlohmann::ordered_json lower_tags = nlohmann::ordered_json::array();
  for (const auto& [tag, n] : CountBy(info.file.lower.tags)) lower_tags.push_back({{"tag", tag}, {"cells", n}});
  j["lower_dim_tags"] = lower_tags;
  if (info.validation.ok()) {
    j["quality"] = {{"scaled_jacobian_min", info.quality.min},       {"scaled_jacobian_mean", info.quality.mean},
                    {"scaled_jacobian_max", info.quality.max},       {"min_cell", info.quality.min_cell},
                    {"histogram_bins", core::QualitySummary::kBins}, {"histogram", info.quality.histogram}};
  }
  j["valid"] = info.validation.ok();
  if (!info.validation.ok()) j["error"] = std::string(info.validation.message());
  std::vector<std::string> warnings = info.file.warnings;
  warnings.insert(warnings.end(), info.report.warnings.begin(), info.report.warnings.end());
  j["warnings"] = warnings;
  j["read_seconds"] = info.read_seconds;
  out << j.dump(2) << "\n";
}

// --- coarsen: region options ---

// A region option parsed before the mesh is read; some checks need the cell type or count.
struct RegionArg {
  core::Region region;
  int numbers = 0;                                  // --box / --sphere: how many were given
  std::vector<std::pair<int64_t, int64_t>> ranges;  // --cells, inclusive
  std::shared_ptr<core::SizeField> size;            // --size-box / --size-ball / --size-threshold / --size-field
  bool size_2d = false;                             // given in the x-y form (QUAD4 meshes only)
  std::string size_file;                            // --size-field: values read once the mesh is
  std::string size_array = "target_size";           // --size-field FILE:NAME
  std::string size_side_set;                        // --size-threshold ...;sideset=NAME_OR_ID
};

absl::StatusOr<std::vector<double>> ParseNumbers(const std::string& option, absl::string_view text) {
  std::vector<double> values;
  for (absl::string_view token : absl::StrSplit(text, ',')) {
    double x;
    if (!absl::SimpleAtod(token, &x)) {
      return absl::InvalidArgumentError(absl::StrCat("--", option, ": '", token, "' is not a number"));
    }
    values.push_back(x);
  }
  return values;
}

absl::StatusOr<int64_t> ParseCellId(absl::string_view token, absl::string_view whole) {
  int64_t id;
  if (!absl::SimpleAtoi(token, &id) || id < 0 || id > core::kMaxId) {
    return absl::InvalidArgumentError(absl::StrCat("--cells: '", whole, "' is not a cell id or range (e.g. 3,4,7-12)"));
  }
  return id;
}

// Cell ids and inclusive ranges "A-B", separated by commas or whitespace.
absl::StatusOr<std::vector<std::pair<int64_t, int64_t>>> ParseCellRanges(absl::string_view text) {
  std::vector<std::pair<int64_t, int64_t>> ranges;
  for (absl::string_view token : absl::StrSplit(text, absl::ByAnyChar(", \t\r\n"), absl::SkipEmpty())) {
    const size_t dash = token.find('-');
    if (dash == absl::string_view::npos) {
      absl::StatusOr<int64_t> id = ParseCellId(token, token);
      if (!id.ok()) return id.status();
      ranges.emplace_back(*id, *id);
      continue;
    }
    absl::StatusOr<int64_t> a = ParseCellId(token.substr(0, dash), token);
    if (!a.ok()) return a.status();
    absl::StatusOr<int64_t> b = ParseCellId(token.substr(dash + 1), token);
    if (!b.ok()) return b.status();
    if (*a > *b) return absl::InvalidArgumentError(absl::StrCat("--cells: range '", token, "' runs backwards"));
    ranges.emplace_back(*a, *b);
  }
  if (ranges.empty()) return absl::InvalidArgumentError("--cells: no cell ids given");
  return ranges;
}

// --size-box X0,Y0[,Z0],X1,Y1[,Z1],VIN,VOUT,THICKNESS; --size-ball CX,CY[,CZ],R,VIN,VOUT,THICKNESS;
// --size-threshold DIST_MIN,DIST_MAX,SIZE_MIN,SIZE_MAX;points=X,Y,Z[;X,Y,Z...] | ;box=X0,Y0,Z0,X1,Y1,Z1
// | ;sideset=NAME_OR_ID [;sigmoid]; --size-field FILE[:NAME] (docs/coarsening.md "Size fields").
absl::Status ParseSizeArg(const std::string& option, const std::string& text, RegionArg* arg) {
  auto field = std::make_shared<core::SizeField>();
  if (option == "size-box" || option == "size-ball") {
    absl::StatusOr<std::vector<double>> v = ParseNumbers(option, text);
    if (!v.ok()) return v.status();
    const bool box = option == "size-box";
    const size_t n2 = box ? 7 : 6, n3 = box ? 9 : 7;
    if (v->size() != n2 && v->size() != n3) {
      return absl::InvalidArgumentError(
          absl::StrCat("--", option, " takes ",
                       box ? "X0,Y0,X1,Y1,VIN,VOUT,THICKNESS or X0,Y0,Z0,X1,Y1,Z1,VIN,VOUT,THICKNESS"
                           : "CX,CY,R,VIN,VOUT,THICKNESS or CX,CY,CZ,R,VIN,VOUT,THICKNESS",
                       ", not ", v->size(), " numbers"));
    }
    arg->size_2d = v->size() == n2;
    const size_t d = arg->size_2d ? 2 : 3;
    if (box) {
      field->kind = core::SizeField::Kind::kBox;
      for (size_t k = 0; k < d; ++k) {
        field->lo[k] = (*v)[k];
        field->hi[k] = (*v)[d + k];
      }
    } else {
      field->kind = core::SizeField::Kind::kBall;
      for (size_t k = 0; k < d; ++k) field->centre[k] = (*v)[k];
      field->radius = (*v)[d];
    }
    const size_t at = v->size() - 3;
    field->v_in = (*v)[at];
    field->v_out = (*v)[at + 1];
    field->thickness = (*v)[at + 2];
  } else if (option == "size-threshold") {
    field->kind = core::SizeField::Kind::kThreshold;
    core::ThresholdField& t = field->threshold;
    std::vector<std::string> parts = absl::StrSplit(text, ';');
    absl::StatusOr<std::vector<double>> head = ParseNumbers(option, parts[0]);
    if (!head.ok()) return head.status();
    if (head->size() != 4) {
      return absl::InvalidArgumentError(
          "--size-threshold takes DIST_MIN,DIST_MAX,SIZE_MIN,SIZE_MAX;points=X,Y,Z[;X,Y,Z...] or "
          "DIST_MIN,DIST_MAX,SIZE_MIN,SIZE_MAX;box=X0,Y0,Z0,X1,Y1,Z1 (then ;sigmoid if wanted)");
    }
    t.dist_min = (*head)[0];
    t.dist_max = (*head)[1];
    t.size_min = (*head)[2];
    t.size_max = (*head)[3];
    bool source = false, in_points = false;
    for (size_t i = 1; i < parts.size(); ++i) {
      absl::string_view part = parts[i];
      if (part == "sigmoid") {
        t.sigmoid = true;
        in_points = false;
        continue;
      }
      if (absl::ConsumePrefix(&part, "sideset=")) {
        if (source) return absl::InvalidArgumentError("--size-threshold: give one source");
        if (part.empty()) return absl::InvalidArgumentError("--size-threshold: sideset= takes a side set name or id");
        t.source = core::ThresholdField::Source::kFacets;
        arg->size_side_set = std::string(part);
        source = true;
        in_points = false;
        continue;
      }
      const bool points = absl::ConsumePrefix(&part, "points=");
      const bool box = !points && absl::ConsumePrefix(&part, "box=");
      if ((points || box) && source) return absl::InvalidArgumentError("--size-threshold: give one source");
      if (!points && !box && !in_points) {
        return absl::InvalidArgumentError(
            absl::StrCat("--size-threshold: '", parts[i], "' is not points=..., box=... or sigmoid"));
      }
      absl::StatusOr<std::vector<double>> v = ParseNumbers(option, part);
      if (!v.ok()) return v.status();
      if (box) {
        if (v->size() != 6) return absl::InvalidArgumentError("--size-threshold: box= takes X0,Y0,Z0,X1,Y1,Z1");
        t.source = core::ThresholdField::Source::kBox;
        for (int k = 0; k < 3; ++k) {
          t.lo[k] = (*v)[k];
          t.hi[k] = (*v)[3 + k];
        }
      } else {
        if (v->size() % 3 != 0) {
          return absl::InvalidArgumentError("--size-threshold: points= takes X,Y,Z per point (z 0 for QUAD4)");
        }
        t.source = core::ThresholdField::Source::kPoints;
        t.points.insert(t.points.end(), v->begin(), v->end());
      }
      source = true;
      in_points = points || (in_points && !box);
    }
    if (!source) {
      return absl::InvalidArgumentError("--size-threshold: give a source, points=..., box=... or sideset=...");
    }
  } else if (option == "size-field") {
    // Per-node or per-cell values: the kind is known once the file is read.
    field->kind = core::SizeField::Kind::kNodeValues;
    arg->size_file = text;
    // FILE:NAME, unless what follows the last ':' looks like part of a path.
    const size_t colon = text.rfind(':');
    if (colon != std::string::npos && colon > 0 && colon + 1 < text.size() &&
        text.find('/', colon) == std::string::npos) {
      arg->size_file = text.substr(0, colon);
      arg->size_array = text.substr(colon + 1);
    }
  }
  arg->size = std::move(field);
  return absl::OkStatus();
}

// NOT_FOUND only for a --cells file that exists but cannot be read (an input error, not usage).
absl::StatusOr<RegionArg> ParseRegionArg(const std::string& option, const std::string& text) {
  RegionArg arg;
  core::Region& r = arg.region;
  if (absl::StartsWith(option, "size-")) {
    if (absl::Status s = ParseSizeArg(option, text, &arg); !s.ok()) return s;
    return arg;
  }
  if (option == "box") {
    absl::StatusOr<std::vector<double>> v = ParseNumbers(option, text);
    if (!v.ok()) return v.status();
    if (v->size() != 4 && v->size() != 6) {
      return absl::InvalidArgumentError(
          absl::StrCat("--box takes X0,Y0,X1,Y1 or X0,Y0,Z0,X1,Y1,Z1, not ", v->size(), " numbers"));
    }
    r.kind = core::Region::Kind::kBox;
    const size_t d = v->size() / 2;
    for (size_t k = 0; k < d; ++k) {
      r.lo[k] = (*v)[k];
      r.hi[k] = (*v)[d + k];
    }
    arg.numbers = static_cast<int>(v->size());
  } else if (option == "sphere") {
    absl::StatusOr<std::vector<double>> v = ParseNumbers(option, text);
    if (!v.ok()) return v.status();
    if (v->size() != 3 && v->size() != 4) {
      return absl::InvalidArgumentError(
          absl::StrCat("--sphere takes CX,CY,R or CX,CY,CZ,R, not ", v->size(), " numbers"));
    }
    r.kind = core::Region::Kind::kSphere;
    for (size_t k = 0; k + 1 < v->size(); ++k) r.centre[k] = (*v)[k];
    r.radius = v->back();
    arg.numbers = static_cast<int>(v->size());
  } else if (option == "cells") {
    r.kind = core::Region::Kind::kCells;
    std::string list = text;
    std::error_code ec;
    if (std::filesystem::is_regular_file(text, ec)) {
      std::ifstream in(text, std::ios::binary);
      std::ostringstream content;
      content << in.rdbuf();
      if (!in) return absl::NotFoundError(absl::StrCat(text, ": cannot read the cell list"));
      list = content.str();
    }
    absl::StatusOr<std::vector<std::pair<int64_t, int64_t>>> ranges = ParseCellRanges(list);
    if (!ranges.ok()) {
      if (list == text) {
        return absl::InvalidArgumentError(
            absl::StrCat(ranges.status().message(), "; '", text, "' is not an existing file either"));
      }
      return absl::InvalidArgumentError(absl::StrCat(text, ": ", ranges.status().message()));
    }
    arg.ranges = *std::move(ranges);
  } else if (option == "block") {
    r.kind = core::Region::Kind::kBlocks;
    for (absl::string_view token : absl::StrSplit(text, ',')) {
      int32_t block;
      if (!absl::SimpleAtoi(token, &block)) {
        return absl::InvalidArgumentError(absl::StrCat("--block: '", token, "' is not a block id"));
      }
      r.blocks.push_back(block);
    }
  } else {
    return absl::InvalidArgumentError("give exactly one of --box, --sphere, --cells, --block");
  }
  return arg;
}

// Expands --cells ranges against the mesh. A range past the end stops at the first id out of range, so the
// core names it without the list growing without bound.
void ExpandCells(const std::vector<std::pair<int64_t, int64_t>>& ranges, core::Id ncells, std::vector<core::Id>* out) {
  for (const auto& [a, b] : ranges) {
    for (int64_t id = a; id <= b; ++id) {
      out->push_back(static_cast<core::Id>(id));
      if (id >= ncells) break;
    }
  }
}

absl::string_view RegionKindName(core::Region::Kind kind) {
  switch (kind) {
    case core::Region::Kind::kBox:
      return "box";
    case core::Region::Kind::kSphere:
      return "sphere";
    case core::Region::Kind::kCells:
      return "cells";
    case core::Region::Kind::kBlocks:
      return "blocks";
  }
  return "unknown";
}

template <typename Key>
nlohmann::ordered_json CountsToJson(const std::map<Key, int64_t>& counts) {
  nlohmann::ordered_json j = nlohmann::ordered_json::object();
  for (const auto& [key, n] : counts) {
    if constexpr (std::is_same_v<Key, std::string>) {
      j[key] = n;
    } else {
      j[std::to_string(key)] = n;
    }
  }
  return j;
}

// The output format from the path's extension, with the encoding checked against it; prints the problem.
absl::StatusOr<io::FileFormat> OutputFormat(const std::string& path, const io::WriteOptions& write, std::ostream& err) {
  absl::StatusOr<io::FileFormat> format = io::OutputFormatFromPath(path, write);
  if (!format.ok()) {
    err << "meshadapt: " << format.status().message() << "\n";
    return format;
  }
  if (write.encoding == io::Encoding::kBase64 && *format != io::FileFormat::kVtu) {
    err << "meshadapt: --base64 applies to .vtu output only\n";
    return absl::InvalidArgumentError("--base64 applies to .vtu output only");
  }
  return format;
}

// One line redrawn in place: the server's stage, that stage's fraction and the time since the call began.
// Redrawn on each progress event and every 200 ms between them (so the time moves during a long pass).
class ProgressBar {
 public:
  explicit ProgressBar(std::ostream* err) : err_(err), start_(Clock::now()) {
    ticker_ = std::thread([this] {
      std::unique_lock<std::mutex> lock(mu_);
      while (!done_) {
        if (ticked_.wait_for(lock, std::chrono::milliseconds(200), [this] { return done_; })) break;
        DrawLocked();
      }
    });
  }
  ~ProgressBar() {
    {
      std::lock_guard<std::mutex> lock(mu_);
      done_ = true;
      if (drawn_) *err_ << "\r\033[K" << std::flush;  // erase: the summary line follows
    }
    ticked_.notify_all();
    ticker_.join();
  }
  void Update(const std::string& stage, double fraction) {
    std::lock_guard<std::mutex> lock(mu_);
    stage_ = stage;
    fraction_ = std::clamp(fraction, 0.0, 1.0);
    DrawLocked();
  }

 private:
  void DrawLocked() {
    constexpr int kWidth = 30;
    const int filled = static_cast<int>(std::lround(fraction_ * kWidth));
    *err_ << absl::StrFormat("\r\033[Kmeshadapt: [%s%s] %3d%% %-10s %6.1f s", std::string(filled, '#'),
                             std::string(kWidth - filled, '.'), std::lround(100 * fraction_), stage_, Seconds(start_))
          << std::flush;
    drawn_ = true;
  }

  std::ostream* err_;
  const Clock::time_point start_;
  std::mutex mu_;
  std::condition_variable ticked_;
  bool done_ = false, drawn_ = false;
  std::string stage_ = "uploading";  // until the server's first event (QUEUED: the mesh has arrived)
  double fraction_ = 0;
  std::thread ticker_;
};

// The same job on a meshadapt-server: the reply's mesh and diagnostics stand in for core::Coarsen's.
absl::StatusOr<core::CoarsenResult> CoarsenOnServer(const CoarsenCommandOptions& options, const core::Mesh& mesh,
                                                    const core::CoarsenOptions& coarsen, std::ostream& err,
                                                    std::vector<core::Field>* fields,
                                                    std::vector<core::FieldTransferReport>* field_reports) {
  absl::StatusOr<std::unique_ptr<client::CoarsenClient>> client = ConnectToServer(options);
  if (!client.ok()) return client.status();
  absl::StatusOr<client::CoarsenReply> reply;
  {
    std::optional<ProgressBar> bar;
    client::CallOptions call;
    if (!fields->empty()) call.fields = fields;
    if (options.progress) {
      bar.emplace(&err);
      call.on_progress = [&bar](const std::string& stage, double fraction) { bar->Update(stage, fraction); };
    }
    // Region-only: the piece around the region travels instead of the mesh when it pays (or when forced).
    std::optional<core::RegionPiece> piece;
    const auto cut_start = Clock::now();
    if (options.region_only != "never" && !coarsen.size_field && fields->empty()) {
      absl::StatusOr<core::RegionPiece> cut = core::CutRegionPiece(mesh, coarsen, coarsen.validation.get());
      if (!cut.ok()) return cut.status();
      if (options.region_only == "always" || core::RegionPiecePays(*cut, mesh)) piece = *std::move(cut);
    } else if (options.region_only == "always") {
      return absl::InvalidArgumentError("--region-only always: not with a size field or --transfer");
    }
    const double cut_ms = 1000 * Seconds(cut_start);
    core::CoarsenOptions stitch_options = coarsen;
    if (piece && !options.report.empty() && !stitch_options.boundary_model) {
      // The report's corner and curve counts are the whole mesh's: its model, built only when a report is asked.
      absl::StatusOr<core::BoundaryModel> model = core::BoundaryModel::Build(
          mesh, {.feature_angle_deg = coarsen.feature_angle_deg, .hausd = coarsen.hausd});
      if (model.ok()) stitch_options.boundary_model = std::make_shared<const core::BoundaryModel>(*std::move(model));
    }
    reply = piece ? (*client)->CoarsenPiece(mesh, stitch_options, *piece, call) : (*client)->Coarsen(mesh, coarsen, call);
    if (reply.ok() && piece) reply->cut_ms = cut_ms;
  }
  if (reply.ok() && options.service_stats) {
    std::string stages;
    for (const core::StageTime& t : reply->server_timing) absl::StrAppendFormat(&stages, " %s %.1f", t.stage, t.ms);
    err << absl::StrFormat(
        "meshadapt: service: %s; sent %d bytes, received %d bytes; server ms:%s; client cut %.1f ms, stitch %.1f ms\n",
        reply->piece_cells > 0 ? absl::StrFormat("region-only (a piece of %d of %d cells)", reply->piece_cells,
                                                 mesh.ncells())
                               : std::string("whole mesh"),
        reply->bytes_sent, reply->bytes_received, stages, reply->cut_ms, reply->stitch_ms);
  }
  if (!reply.ok()) return ServerCallStatus(options, reply.status());
  core::CoarsenResult result;
  result.mesh = std::move(reply->mesh);
  result.diagnostics = std::move(reply->diagnostics);
  result.old_verts2new_verts = std::move(reply->old_verts2new_verts);
  result.new_cells2old_cells = std::move(reply->new_cells2old_cells);
  result.sets = std::move(reply->sets);
  if (!fields->empty()) {
    *fields = std::move(reply->fields);
    *field_reports = std::move(reply->field_reports);
  }
  return result;
}

// The input file's point and cell arrays --transfer names (all but the --quality-field ones when none are
// named), as fields; with several time steps (Exodus), one field per array and step, named NAME@STEP (from
// 1), so one transfer (and one service call) moves them all. INVALID_ARGUMENT naming an array the file lacks
// or a --categorical name that is no cell array.
absl::StatusOr<std::vector<core::Field>> FieldsToTransfer(const CoarsenCommandOptions& options,
                                                          const io::MeshFile& file, std::vector<FieldOrigin>* origin,
                                                          std::vector<std::string>* not_carried) {
  std::vector<core::Field> fields;
  if (!options.transfer) {
    if (!options.categorical.empty()) return absl::InvalidArgumentError("--categorical needs --transfer");
    return fields;
  }
  std::vector<std::string> names;
  for (const std::string& name : options.transfer_names) {
    if (!name.empty()) names.push_back(name);  // a bare --transfer gives one empty value
  }
  if (names.empty()) {
    // Not the arrays the writers make themselves, nor --quality-field's, which describe the input mesh.
    auto reserved = [](const std::string& name) {
      return name == "scaled_jacobian" || name == "coarsened" || name == "block_id" || name == "input_cell" ||
             name == "input_node" || io::vtk::BlockIdPriority(name) >= 0;
    };
    for (const auto* data : {&file.point_data, &file.cell_data}) {
      for (const auto& [name, values] : *data) {
        if (!reserved(name)) names.push_back(name);
      }
    }
    // Arrays the file has that the readers did not keep (no numeric array of 1 to 9 components per node or
    // cell): said, not silently lost.
    for (const auto& [listed, data] : {std::pair{&file.point_array_names, &file.point_data},
                                       std::pair{&file.cell_array_names, &file.cell_data}}) {
      for (const std::string& name : *listed) {
        if (!reserved(name) && !data->count(name)) not_carried->push_back(name);
      }
    }
  }
  for (const std::string& name : names) {
    bool on_points = false;
    int components = 1;
    absl::StatusOr<const std::vector<double>*> values = io::FindDataArray(file, name, &on_points, &components);
    if (!values.ok()) return absl::InvalidArgumentError(absl::StrCat("--transfer: ", values.status().message()));
    core::Field f;
    f.name = name;
    f.association = on_points ? core::FieldAssociation::kPoint : core::FieldAssociation::kCell;
    f.components = components;
    f.values = **values;
    if (std::find(options.categorical.begin(), options.categorical.end(), name) != options.categorical.end()) {
      if (on_points) return absl::InvalidArgumentError(absl::StrCat("--categorical: ", name, " is a point array"));
      if (components != 1) {
        return absl::InvalidArgumentError(absl::StrCat("--categorical: ", name, " has ", components, " components"));
      }
      f.kind = core::CellFieldKind::kCategorical;
    }
    fields.push_back(std::move(f));
  }
  for (const std::string& name : options.categorical) {
    if (std::find(names.begin(), names.end(), name) == names.end()) {
      return absl::InvalidArgumentError(absl::StrCat("--categorical: ", name, " is not among the arrays transferred"));
    }
  }
  origin->clear();
  if (file.time_steps.size() < 2) {
    for (const core::Field& f : fields) origin->push_back({f.name, -1});
    return fields;
  }
  std::vector<core::Field> stepped;
  for (size_t k = 0; k < file.time_steps.size(); ++k) {
    const io::MeshFile::TimeStep& t = file.time_steps[k];
    for (const core::Field& f : fields) {
      const auto& data = f.association == core::FieldAssociation::kPoint ? t.point_data : t.cell_data;
      core::Field g = f;
      g.name = absl::StrCat(f.name, "@", k + 1);
      if (const auto it = data.find(f.name); it != data.end()) g.values = it->second;
      stepped.push_back(std::move(g));
      origin->push_back({f.name, static_cast<int>(k)});
    }
  }
  return stepped;
}

// Completes the size field parts that need the mesh: --size-field's values (the file's point array
// NAME, default target_size, else its cell array; at --time-step) and --size-threshold's sideset=. Returns an exit code, or -1 to go on.
int ResolveSizeField(const RegionArg& arg, int time_step, const core::Mesh& input, const core::MeshSets& sets,
                     std::ostream& err) {
  core::SizeField& field = *arg.size;
  if (!arg.size_file.empty()) {
    io::ReadOptions read;
    read.data_arrays = {arg.size_array};
    read.time_step = time_step;
    absl::StatusOr<io::MeshFile> file = io::ReadMeshFile(arg.size_file, read);
    if (!file.ok()) {
      err << "meshadapt: --size-field: " << file.status().message() << "\n";
      return kExitInvalid;
    }
    bool on_points = false;
    absl::StatusOr<const std::vector<double>*> values = io::FindDataArray(*file, arg.size_array, &on_points);
    if (!values.ok()) {
      err << "meshadapt: --size-field " << arg.size_file << ": " << values.status().message() << "\n";
      return kExitUsage;
    }
    const size_t want = on_points ? input.nverts() : input.ncells();
    if ((*values)->size() != want) {
      err << "meshadapt: --size-field " << arg.size_file << ": " << (on_points ? "point" : "cell") << " array "
          << arg.size_array << " has " << (*values)->size() << " values, but the input mesh has " << want
          << (on_points ? " nodes\n" : " cells\n");
      return kExitUsage;
    }
    field.kind = on_points ? core::SizeField::Kind::kNodeValues : core::SizeField::Kind::kCellValues;
    field.values = **values;
  }
  if (!arg.size_side_set.empty()) {
    int32_t id = 0;
    const bool numeric = absl::SimpleAtoi(arg.size_side_set, &id);
    const core::SideSet* found = nullptr;
    for (const core::SideSet& s : sets.side_sets) {
      if (s.name == arg.size_side_set || (numeric && s.id == id)) {
        found = &s;
        break;
      }
    }
    if (found == nullptr) {
      std::vector<std::string> names;
      for (const core::SideSet& s : sets.side_sets) names.push_back(s.name.empty() ? absl::StrCat(s.id) : s.name);
      err << "meshadapt: --size-threshold: sideset=" << arg.size_side_set << " is no side set of the input ("
          << (names.empty() ? std::string("it has none") : "it has " + absl::StrJoin(names, ", ")) << ")\n";
      return kExitUsage;
    }
    absl::StatusOr<std::vector<core::Id>> facets = core::SideSetFacetNodes(input, *found);
    if (!facets.ok()) {
      err << "meshadapt: " << facets.status().message() << "\n";
      return kExitInvalid;
    }
    field.threshold.facet_nodes = *std::move(facets);
    field.threshold.side_set_id = found->id;
  }
  return -1;
}

}  // namespace

int RunInfo(const InfoOptions& options, std::ostream& out, std::ostream& err) {
  const auto start = Clock::now();
  absl::StatusOr<io::MeshFile> file = io::ReadMeshFile(options.path);
  if (!file.ok()) {
    err << "meshadapt: " << file.status().message() << "\n";
    return kExitInvalid;
  }
  Info info;
  info.file = *std::move(file);
  info.read_seconds = Seconds(start);
  core::LowerDimCells rest;
  info.sets = io::CollectSets(info.file, &rest);
  info.validation = core::Validate(&info.file.mesh, &info.report);
  if (info.validation.ok()) info.quality = core::Summarize(core::ScaledJacobians(info.file.mesh));
  if (options.json) {
    PrintJson(options.path, info, out);
  } else {
    PrintText(options.path, info, out);
  }
  return info.validation.ok() ? kExitOk : kExitInvalid;
}

int RunValidate(const std::string& path, std::ostream& out, std::ostream& err, int threads) {
  absl::StatusOr<io::MeshFile> file = io::ReadMeshFile(path);
  if (!file.ok()) {
    err << "meshadapt: " << file.status().message() << "\n";
    return kExitInvalid;
  }
  core::ValidationReport report;
  report.threads = core::ResolveThreads(threads);
  const absl::Status status = core::Validate(&file->mesh, &report);
  for (const std::string& w : file->warnings) err << "warning: " << w << "\n";
  for (const std::string& w : report.warnings) err << "warning: " << w << "\n";
  if (!status.ok()) {
    err << path << ": invalid: " << status.message() << "\n";
    return kExitInvalid;
  }
  out << path << ": valid " << core::CellTypeName(file->mesh.cell_type) << " mesh, " << file->mesh.ncells()
      << " cells, " << file->mesh.nverts() << " nodes\n";
  return kExitOk;
}

int RunConvert(const ConvertOptions& options, std::ostream& out, std::ostream& err) {
  absl::StatusOr<io::FileFormat> format = OutputFormat(options.out, options.write, err);
  if (!format.ok()) return kExitUsage;
  const auto start = Clock::now();
  absl::StatusOr<io::MeshFile> file = io::ReadMeshFile(options.in);
  if (!file.ok()) {
    err << "meshadapt: " << file.status().message() << "\n";
    return kExitInvalid;
  }
  const double read_seconds = Seconds(start);
  if (options.validate) {
    core::ValidationReport report;
    report.threads = core::ResolveThreads(options.threads);
    const absl::Status status = core::Validate(&file->mesh, &report);
    for (const std::string& w : report.warnings) err << "warning: " << w << "\n";
    if (!status.ok()) {
      err << options.in << ": invalid: " << status.message() << " (use --no-validate to convert anyway)\n";
      return kExitInvalid;
    }
  }
  if (options.quality_field) file->cell_data["scaled_jacobian"] = core::ScaledJacobians(file->mesh);
  const auto write_start = Clock::now();
  std::vector<std::string> write_warnings;
  const absl::Status written = io::WriteMeshFile(options.out, *file, options.write, &write_warnings);
  for (const std::string& w : write_warnings) err << "warning: " << w << "\n";
  if (!written.ok()) {
    err << "meshadapt: " << written.message() << "\n";
    return kExitInvalid;
  }
  for (const std::string& w : write_warnings) err << "warning: " << options.out << ": " << w << "\n";
  out << absl::StrFormat(
      "%s -> %s: %d %s cells, %d nodes, %d lower-dimensional cells; %s %s%s (read %.3f s, write %.3f s)\n", options.in,
      options.out, file->mesh.ncells(), core::CellTypeName(file->mesh.cell_type), file->mesh.nverts(),
      file->lower.ncells(), io::FileFormatName(*format),
      *format == io::FileFormat::kMfem || *format == io::FileFormat::kMedit || *format == io::FileFormat::kAbaqus
          ? "ascii"
          : io::EncodingName(options.write.encoding),
      *format == io::FileFormat::kGmsh ? " " + options.write.gmsh_version : "", read_seconds, Seconds(write_start));
  return kExitOk;
}

int RunHealth(const HealthOptions& options, std::ostream& out, std::ostream& err) {
  client::ClientOptions client_options;
  client_options.target = options.server;
  client_options.tls_ca_file = options.tls_ca;
  client_options.tls_cert_file = options.tls_cert;
  client_options.tls_key_file = options.tls_key;
  client_options.timeout_s = options.timeout_s;
  const std::string what = options.service.empty() ? options.server : options.server + " (" + options.service + ")";
  absl::StatusOr<std::string> status = client::CheckHealth(client_options, options.service);
  if (!status.ok()) {
    err << "meshadapt: health of " << what << ": " << absl::StatusCodeToString(status.status().code()) << ": "
        << status.status().message() << "\n";
    return kExitInvalid;
  }
  if (*status != "SERVING") {
    err << "meshadapt: " << what << ": " << *status << "\n";
    return kExitInvalid;
  }
  out << what << ": SERVING\n";
  return kExitOk;
}

namespace {

// The 7 bins of core::SizeFitCounts, as the report names them.
constexpr std::array<const char*, core::SizeFitCounts::kBins> kFitBins = {"<0.25",   "0.25-0.5", "0.5-0.7", "0.7-1.4",
                                                                           "1.4-2",   "2-4",      ">4"};

nlohmann::ordered_json FitJson(const core::SizeFitCounts& c) {
  nlohmann::ordered_json h = nlohmann::ordered_json::object();
  for (int b = 0; b < core::SizeFitCounts::kBins; ++b) h[kFitBins[b]] = c.histogram[b];
  return {{"count", c.count}, {"within_07_14", c.within_07_14}, {"within_factor_2", c.within_factor_2}, {"histogram", h}};
}

nlohmann::ordered_json GradationJson(const core::SizeGradation& g) {
  nlohmann::ordered_json j = {{"hgrad", g.hgrad}, {"cells_lowered", g.cells_lowered}, {"max_ratio", g.max_ratio}};
  j["max_ratio_cells"] = g.max_ratio_cells[0] == core::kNone ? nlohmann::ordered_json::array()
                                                             : nlohmann::ordered_json{g.max_ratio_cells[0], g.max_ratio_cells[1]};
  j["note"] = core::GradationNote(g);
  return j;
}

// Per level: the region, the cell counts and the fit before and after.
nlohmann::ordered_json LevelsJson(const std::vector<core::SizeLevelGain>& levels) {
  nlohmann::ordered_json a = nlohmann::ordered_json::array();
  for (const core::SizeLevelGain& l : levels) {
    a.push_back({{"level", l.level},
                 {"region_cells", l.region_cells},
                 {"cells_before", l.cells_before},
                 {"cells_after", l.cells_after},
                 {"within_factor_2_before", l.before.within_2x},
                 {"within_factor_2_after", l.after.within_2x},
                 {"within_07_14_before", l.before.within_band},
                 {"within_07_14_after", l.after.within_band},
                 {"kept", l.kept}});
  }
  return a;
}

// The size-fit table: one row per set (cells, edges, and those the field asked to coarsen), the 7 bins,
// the share in [0.7, 1.4] and within 2x; then the first-level figure and the gradation.
void PrintSizeFit(const core::SizeFit& f, std::ostream& out) {
  out << absl::StrFormat("size fit: achieved / target size; asked: from the %d input cells whose target is >= 1.41 x their size\n",
                         f.asked_input_cells);
  out << absl::StrFormat("  %-12s", "");
  for (const char* bin : kFitBins) out << absl::StrFormat(" %8s", bin);
  out << absl::StrFormat(" %9s %9s\n", "0.7-1.4", "within 2x");
  for (const auto& [name, c] : {std::pair<const char*, const core::SizeFitCounts*>{"cells", &f.cell_fit},
                                {"edges", &f.edge_fit},
                                {"asked cells", &f.asked_cell_fit},
                                {"asked edges", &f.asked_edge_fit}}) {
    out << absl::StrFormat("  %-12s", name);
    for (int64_t n : c->histogram) out << absl::StrFormat(" %8d", n);
    out << absl::StrFormat(" %8.1f%% %8.1f%%\n", 100 * c->within_07_14, 100 * c->within_factor_2);
  }
  out << absl::StrFormat("  first level's region: %d coarsened cells, %.1f%% within a factor of 2; all cells %.1f%%\n",
                         f.coarsened_cells, 100 * f.coarsened_within_factor_2, 100 * f.within_factor_2);
  for (const core::SizeLevelGain& l : f.levels) {
    out << absl::StrFormat("  level %d: region %d cells, %d -> %d cells, within 2x %.1f%% -> %.1f%%, "
                           "0.7-1.4 %.1f%% -> %.1f%%%s\n",
                           l.level, l.region_cells, l.cells_before, l.cells_after, 100 * l.before.within_2x,
                           100 * l.after.within_2x, 100 * l.before.within_band, 100 * l.after.within_band,
                           l.kept ? "" : " (not kept: the fit went down)");
  }
  if (const std::string note = core::GradationNote(f.gradation); !note.empty()) {
    out << "  gradation: " << note << "\n";
  } else {
    out << absl::StrFormat("  gradation: %s, largest neighbour ratio of the field x%.3g\n",
                           f.gradation.hgrad == 0 ? std::string("off") : absl::StrCat("hgrad ", f.gradation.hgrad),
                           f.gradation.max_ratio);
  }
}

}  // namespace

nlohmann::ordered_json DiagnosticsToJson(const core::CoarsenDiagnostics& d) {
  nlohmann::ordered_json j;
  j["input"] = {{"cells", d.input_cells},
                {"nodes", d.input_nodes},
                {"min_scaled_jacobian", d.min_scaled_jacobian_before},
                {"mean_scaled_jacobian", d.mean_scaled_jacobian_before}};
  j["output"] = {{"cells", d.output_cells},
                 {"nodes", d.output_nodes},
                 {"min_scaled_jacobian", d.min_scaled_jacobian_after},
                 {"mean_scaled_jacobian", d.mean_scaled_jacobian_after},
                 {"inverted_cells", d.inverted_cells_after},
                 {"conforming", d.conforming_after}};
  j["region"] = {{"cells_before", d.region_cells_before}, {"cells_after", d.region_cells_after}};
  j["levels_run"] = d.levels_run;
  j["passes_run"] = d.passes_run;
  j["passes_skipped"] = d.passes_skipped;
  j["level_methods"] = d.level_methods;
  j["chords"] = {{"considered", d.chords_considered},
                 {"paired", d.chords_paired},
                 {"extracted", d.chords_extracted},
                 {"rejected", CountsToJson(d.chords_rejected)}};
  j["operations_backed_out"] = {{"total", d.operations_backed_out}, {"by_reason", CountsToJson(d.backed_out)}};
  j["doublets_removed"] = d.doublets_removed;
  j["boundary"] = {{"max_deviation", d.boundary.max_deviation},
                   {"max_deviation_ratio", d.boundary.max_deviation_ratio},
                   {"measure_before", d.boundary.measure_before},
                   {"measure_after", d.boundary.measure_after},
                   {"corners", d.boundary.corners},
                   {"corners_kept", d.boundary.corners_kept},
                   {"feature_nodes", d.boundary.feature_nodes},
                   {"feature_nodes_kept", d.boundary.feature_nodes_kept},
                   {"smooth_parts", d.boundary.smooth_parts},
                   {"feature_curves", d.boundary.feature_curves}};
  j["transition_valence"] = CountsToJson(d.transition_valence);
  auto counts = [](const std::vector<core::CoarsenDiagnostics::Count>& v, const char* unit) {
    nlohmann::ordered_json a = nlohmann::ordered_json::array();
    for (const auto& c : v) {
      a.push_back({{"id", c.id}, {"name", c.name}, {std::string(unit) + "_before", c.before},
                   {std::string(unit) + "_after", c.after}});
    }
    return a;
  };
  j["blocks"] = counts(d.blocks, "cells");
  j["side_sets"] = counts(d.side_sets, "facets");
  j["node_sets"] = counts(d.node_sets, "nodes");
  j["set_guard_backouts"] = d.set_guard_backouts;
  j["notes"] = d.notes;
  nlohmann::ordered_json stages = nlohmann::ordered_json::array();
  for (const core::StageTime& t : d.timing) stages.push_back({{"stage", t.stage}, {"ms", t.ms}});
  j["timing_ms"] = {{"total", d.total_ms}, {"stages", stages}};
  if (d.size_fit) {
    const core::SizeFit& f = *d.size_fit;
    static constexpr const char* kBins[core::SizeFit::kBins] = {"<0.25", "0.25-0.5", "0.5-1", "1-2", "2-4", ">4"};
    auto histogram = [](const std::array<int64_t, core::SizeFit::kBins>& h) {
      nlohmann::ordered_json o = nlohmann::ordered_json::object();
      for (int b = 0; b < core::SizeFit::kBins; ++b) o[kBins[b]] = h[b];
      return o;
    };
    j["size_fit"] = {{"cells", f.cells},
                     {"within_factor_2", f.within_factor_2},
                     {"histogram", histogram(f.histogram)},
                     {"coarsened_cells", f.coarsened_cells},
                     {"coarsened_within_factor_2", f.coarsened_within_factor_2},
                     {"coarsened_histogram", histogram(f.coarsened_histogram)},
                     {"level_region_cells", f.level_region_cells},
                     {"bins", kFitBins},
                     {"cell_fit", FitJson(f.cell_fit)},
                     {"edge_fit", FitJson(f.edge_fit)},
                     {"asked_input_cells", f.asked_input_cells},
                     {"asked_cell_fit", FitJson(f.asked_cell_fit)},
                     {"asked_edge_fit", FitJson(f.asked_edge_fit)},
                     {"gradation", GradationJson(f.gradation)},
                     {"levels", LevelsJson(f.levels)}};
  }
  return j;
}

int RunCoarsen(const CoarsenCommandOptions& options, std::ostream& out, std::ostream& err) {
  absl::StatusOr<io::FileFormat> format = OutputFormat(options.out, options.write, err);
  if (!format.ok()) return kExitUsage;
  if (!options.report_plot.empty()) {
    if (const absl::StatusOr<render::ImageFormat> plot = render::ImageFormatFromPath(options.report_plot); !plot.ok()) {
      err << "meshadapt: --report-plot: " << plot.status().message() << "\n";
      return kExitUsage;
    }
  }
  absl::StatusOr<RegionArg> arg = ParseRegionArg(options.region_option, options.region_value);
  if (!arg.ok()) {
    err << "meshadapt: " << arg.status().message() << "\n";
    return absl::IsInvalidArgument(arg.status()) ? kExitUsage : kExitInvalid;
  }
  if (!options.hgrad.empty()) {
    double h = 0;
    if (!arg->size) {
      err << "meshadapt: --hgrad goes with a size field (--size-box, --size-ball, --size-threshold, --size-field)\n";
      return kExitUsage;
    }
    if (options.hgrad != "off" && !(absl::SimpleAtod(options.hgrad, &h) && std::isfinite(h) && h > 1)) {
      err << "meshadapt: --hgrad: '" << options.hgrad << "' is neither a number > 1 nor off\n";
      return kExitUsage;
    }
    arg->size->hgrad = h;  // off: 0
  }
  const auto start = Clock::now();
  absl::StatusOr<io::MeshFile> file = io::ReadMeshFile(options.in, TransferReadOptions(options));
  if (!file.ok()) {
    err << "meshadapt: " << file.status().message() << "\n";
    return kExitInvalid;
  }
  for (const std::string& w : file->warnings) err << "warning: " << w << "\n";
  std::vector<FieldOrigin> field_origin;
  std::vector<core::Field> transferred;
  std::vector<core::Field>* const fields = &transferred;
  if (const int code = TransferredFields(options, *file, fields, &field_origin, err); code >= 0) return code;
  std::vector<core::FieldTransferReport> field_reports;
  // Shared with core::Coarsen, which takes the input's quality and coincident nodes from it.
  auto validation_ptr = std::make_shared<core::ValidationReport>();
  core::ValidationReport& validation = *validation_ptr;
  validation.keep_facet2opp = options.server.empty();  // for the boundary model, below
  // A region-only request needs the input's quality too (the piece's gates, the stitched report).
  validation.keep_quality = options.server.empty() || options.region_only != "never";
  validation.threads = core::ResolveThreads(options.threads);
  const absl::Status valid = core::Validate(&file->mesh, &validation);
  for (const std::string& w : validation.warnings) err << "warning: " << w << "\n";
  if (!valid.ok()) {
    err << options.in << ": invalid: " << valid.message() << "\n";
    return kExitInvalid;
  }
  const core::Mesh& input = file->mesh;
  if (arg->size && input.cell_type == core::CellType::kHex8 && arg->size_2d) {
    err << "meshadapt: " << options.in << " is a HEX8 mesh: give --" << options.region_option << " with z\n";
    return kExitUsage;
  }
  // The x-y forms (--box with 4 numbers, --sphere with 3) are ambiguous on a HEX8 mesh.
  const bool is_box = arg->region.kind == core::Region::Kind::kBox;
  if (input.cell_type == core::CellType::kHex8 && arg->numbers == (is_box ? 4 : 3)) {
    err << "meshadapt: " << options.in << " is a HEX8 mesh: give --" << options.region_option << " with z ("
        << (is_box ? "X0,Y0,Z0,X1,Y1,Z1" : "CX,CY,CZ,R") << ")\n";
    return kExitUsage;
  }
  core::CoarsenOptions coarsen;
  // Side sets, node sets and block names (Exodus sets, Gmsh / VTK physical groups); other lower cells follow
  // their nodes.
  core::LowerDimCells rest;
  coarsen.sets = io::CollectSets(*file, &rest);
  if (validation.reoriented && !file->sets.side_sets.empty()) {
    err << "meshadapt: " << options.in << ": the cells were reoriented, so the file's side sets no longer name "
        << "their facets; write the mesh with the other orientation\n";
    return kExitInvalid;
  }
  if (arg->size) {
    if (const int code = ResolveSizeField(*arg, options.time_step, input, coarsen.sets, err); code >= 0) return code;
  }
  coarsen.region = arg->region;
  coarsen.levels = options.levels;
  coarsen.feature_angle_deg = options.feature_angle_deg;
  coarsen.hausd = options.hausd;
  coarsen.size_field = arg->size;
  coarsen.input_validated = true;  // core::Validate above
  coarsen.threads = options.threads;
  // The boundary model from the adjacency Validate built (a size field builds its own). When the options
  // are bad Build fails and Coarsen reports it, in its order of checks.
  if (!arg->size && !validation.facet2opp.empty()) {
    absl::StatusOr<core::BoundaryModel> model = core::BoundaryModel::Build(
        input, {.feature_angle_deg = coarsen.feature_angle_deg, .hausd = coarsen.hausd}, &validation.facet2opp);
    if (model.ok()) coarsen.boundary_model = std::make_shared<const core::BoundaryModel>(*std::move(model));
  }
  std::vector<core::Id>().swap(validation.facet2opp);  // freed, not just cleared
  if (validation.keep_quality) coarsen.validation = std::move(validation_ptr);
  ExpandCells(arg->ranges, input.ncells(), &coarsen.region.cells);
  // A region that selects no cell is no work. In-process it is a note and the mesh written unchanged (exit 0);
  // the service refuses it (INVALID_ARGUMENT). The CLI gives the in-process answer on both paths.
  bool on_server = !options.server.empty();
  if (on_server && !coarsen.size_field) {
    const absl::StatusOr<std::vector<uint8_t>> selected = core::SelectRegion(input, coarsen.region);
    on_server = !selected.ok() || std::count(selected->begin(), selected->end(), 1) > 0;
  }
  const auto coarsen_start = Clock::now();
  absl::StatusOr<core::CoarsenResult> result =
      on_server ? CoarsenOnServer(options, input, coarsen, err, &*fields, &field_reports) : core::Coarsen(input, coarsen);
  const double coarsen_ms = 1000 * Seconds(coarsen_start);
  if (result.ok() && !on_server && !fields->empty()) {
    // The server transfers the fields itself; in-process the same core code runs here.
    absl::StatusOr<core::FieldTransfer> transfer =
        core::FieldTransfer::Build(input, result->mesh, result->old_verts2new_verts, result->new_cells2old_cells);
    absl::StatusOr<std::vector<core::Field>> moved =
        transfer.ok() ? core::TransferFields(*transfer, *fields, &field_reports) : transfer.status();
    if (!moved.ok()) {
      err << "meshadapt: " << moved.status().message() << "\n";
      return kExitInvalid;
    }
    *fields = *std::move(moved);
  }
  coarsen.boundary_model.reset();  // not needed for writing: its memory goes before the output's buffer comes
  coarsen.validation.reset();
  if (!result.ok()) {
    err << "meshadapt: " << result.status().message() << "\n";
    return kExitInvalid;
  }
  const core::CoarsenDiagnostics& d = result->diagnostics;
  io::MeshFile written;
  written.mesh = std::move(result->mesh);  // not copied: a copy is a whole mesh more at the peak
  const core::Mesh& output = written.mesh;
  // Sets come back from the coarsening (never emptied); the other lower-dimensional cells follow their
  // nodes, and a group of them that loses every cell is reported.
  written.sets = result->sets;
  written.physical_names = file->physical_names;
  if (options.provenance) {
    written.input_cell = result->new_cells2old_cells;
    written.input_node =
        core::OutputNodeSources(input, output, result->old_verts2new_verts, result->new_cells2old_cells);
  }
  PutTransferredFields(*file, field_origin, &*fields, &written);
  if (options.quality_field) {
    const std::vector<uint8_t> changed =
        core::ChangedCells(input, output, result->old_verts2new_verts, result->new_cells2old_cells);
    written.cell_data["coarsened"] = std::vector<double>(changed.begin(), changed.end());
    written.cell_data["scaled_jacobian"] = core::ScaledJacobians(output);
  }
  std::vector<double> quality_before;
  if (!options.report_plot.empty()) quality_before = core::ScaledJacobians(input);
  file->mesh = core::Mesh();  // the input is not needed past here: one mesh less at the write's peak
  core::Id dropped = 0;
  written.lower = core::RenumberLowerCells(rest, result->old_verts2new_verts, &dropped);
  if (dropped > 0) {
    std::set<int32_t> before(rest.tags.begin(), rest.tags.end());
    std::set<int32_t> after(written.lower.tags.begin(), written.lower.tags.end());
    err << "note: " << dropped << " lower-dimensional cells collapsed with their nodes and were dropped\n";
    for (int32_t tag : before) {
      if (!after.count(tag)) err << "warning: lower-dimensional set " << tag << " lost all its cells\n";
    }
  }
  KeepTheStepsTheFormatHolds(*format, options.out, &written, err);
  std::vector<std::string> write_warnings;
  const absl::Status status = io::WriteMeshFile(options.out, written, options.write, &write_warnings);
  for (const std::string& w : write_warnings) err << "warning: " << w << "\n";
  if (!status.ok()) {
    err << "meshadapt: " << status.message() << "\n";
    return kExitInvalid;
  }
  for (const std::string& w : write_warnings) err << "warning: " << options.out << ": " << w << "\n";
  if (!options.report.empty()) {
    nlohmann::ordered_json j = DiagnosticsToJson(d);
    j["input"]["path"] = options.in;
    j["output"]["path"] = options.out;
    j["output"]["lower_dim_cells"] = written.lower.ncells();
    j["region"]["kind"] = arg->size ? options.region_option : std::string(RegionKindName(coarsen.region.kind));
    j["levels_requested"] = options.levels;
    if (!fields->empty()) {
      nlohmann::ordered_json moved = nlohmann::ordered_json::array();
      for (size_t i = 0; i < fields->size() && i < field_reports.size(); ++i) {
        const core::FieldTransferReport& r = field_reports[i];
        moved.push_back({{"name", (*fields)[i].name},
                         {"association", (*fields)[i].association == core::FieldAssociation::kPoint ? "point" : "cell"},
                         {"kind", (*fields)[i].kind == core::CellFieldKind::kCategorical ? "categorical" : "conservative"},
                         {"integral_before", r.integral_before},
                         {"integral_after", r.integral_after},
                         {"volume_before", r.volume_before},
                         {"volume_after", r.volume_after},
                         {"max_change_unmoved", r.max_change_unmoved},
                         {"extrapolated", r.extrapolated}});
      }
      j["field_transfers"] = std::move(moved);
    }
    std::ofstream report(options.report, std::ios::binary | std::ios::trunc);
    report << j.dump(2) << "\n";
    report.close();
    if (!report) {
      err << "meshadapt: " << options.report << ": cannot write the report\n";
      return kExitInvalid;
    }
  }
  if (!options.report_plot.empty()) {
    const auto after = written.cell_data.find("scaled_jacobian");
    std::vector<render::Series> series = {
        {absl::StrCat("before (", d.input_cells, " cells)"), std::move(quality_before)},
        {absl::StrCat("after (", d.output_cells, " cells)"),
         after != written.cell_data.end() ? after->second : core::ScaledJacobians(output)}};
    const absl::Status plotted = render::DrawHistogramPlot(options.report_plot, 900, 560, series);
    if (!plotted.ok()) {
      err << "meshadapt: " << plotted.message() << "\n";
      return kExitInvalid;
    }
  }
  for (const std::string& note : d.notes) out << "note: " << note << "\n";
  if (!fields->empty()) {
    out << "fields:";
    for (size_t i = 0; i < fields->size(); ++i) {
      out << (i ? ", " : " ") << (*fields)[i].name;
      if (i < field_reports.size() && (*fields)[i].association == core::FieldAssociation::kCell &&
          (*fields)[i].kind == core::CellFieldKind::kConservative) {
        const core::FieldTransferReport& r = field_reports[i];
        out << absl::StrFormat(" (integral %.9g -> %.9g)", r.integral_before, r.integral_after);
      }
    }
    out << " transferred\n";
  }
  if (!d.side_sets.empty() || !d.node_sets.empty() || d.blocks.size() > 1) {
    auto line = [&out](absl::string_view what, absl::string_view unit, const std::vector<core::CoarsenDiagnostics::Count>& counts) {
      if (counts.empty()) return;
      out << what << ":";
      for (size_t i = 0; i < counts.size(); ++i) {
        const auto& c = counts[i];
        out << (i ? ", " : " ") << c.id << (c.name.empty() ? "" : " (" + c.name + ")") << " " << c.before << " -> "
            << c.after;
      }
      out << " " << unit << "\n";
    };
    line("blocks", "cells", d.blocks);
    line("side sets", "facets", d.side_sets);
    line("node sets", "nodes", d.node_sets);
  }
  if (d.size_fit) PrintSizeFit(*d.size_fit, out);
  out << absl::StrFormat(
      "%s -> %s: cells %d -> %d, region cells %d -> %d, min scaled Jacobian %.4f, coarsening %.3f s (total %.3f s)\n",
      options.in, options.out, d.input_cells, d.output_cells, d.region_cells_before, d.region_cells_after,
      d.min_scaled_jacobian_after, coarsen_ms / 1000, Seconds(start));
  return kExitOk;
}

// --- shared with the refine and adapt commands (refine_command.cc) ---

int ResolveRegionOption(const std::string& option, const std::string& value, int time_step, const std::string& in,
                        const core::Mesh& input, const core::MeshSets& sets, core::Region* region,
                        std::shared_ptr<core::SizeField>* size, std::ostream& err) {
  absl::StatusOr<RegionArg> arg = ParseRegionArg(option, value);
  if (!arg.ok()) {
    err << "meshadapt: " << arg.status().message() << "\n";
    return absl::IsInvalidArgument(arg.status()) ? kExitUsage : kExitInvalid;
  }
  const bool hex = input.cell_type == core::CellType::kHex8;
  if (arg->size && hex && arg->size_2d) {
    err << "meshadapt: " << in << " is a HEX8 mesh: give --" << option << " with z\n";
    return kExitUsage;
  }
  const bool is_box = arg->region.kind == core::Region::Kind::kBox;
  if (!arg->size && hex && arg->numbers == (is_box ? 4 : 3)) {
    err << "meshadapt: " << in << " is a HEX8 mesh: give --" << option << " with z ("
        << (is_box ? "X0,Y0,Z0,X1,Y1,Z1" : "CX,CY,CZ,R") << ")\n";
    return kExitUsage;
  }
  if (arg->size) {
    if (const int code = ResolveSizeField(*arg, time_step, input, sets, err); code >= 0) return code;
  }
  *region = arg->region;
  ExpandCells(arg->ranges, input.ncells(), &region->cells);
  *size = arg->size;
  return -1;
}

io::ReadOptions TransferReadOptions(const CoarsenCommandOptions& options) {
  io::ReadOptions read;
  if (options.transfer) {
    read.all_data_arrays = std::all_of(options.transfer_names.begin(), options.transfer_names.end(),
                                       [](const std::string& name) { return name.empty(); });
    read.data_arrays.insert(read.data_arrays.end(), options.transfer_names.begin(), options.transfer_names.end());
    read.time_step = options.transfer_time_step;
    read.all_time_steps = options.transfer_time_step < 0;  // every step, unless one is asked for
    read.vector_arrays = true;
  }
  return read;
}

int TransferredFields(const CoarsenCommandOptions& options, const io::MeshFile& file, std::vector<core::Field>* fields,
                      std::vector<FieldOrigin>* origin, std::ostream& err) {
  std::vector<std::string> not_carried;
  absl::StatusOr<std::vector<core::Field>> got = FieldsToTransfer(options, file, origin, &not_carried);
  for (const std::string& name : not_carried) {
    err << "warning: --transfer: array " << name << " is not carried (not a numeric array of 1 to "
        << io::kMaxComponents << " values per node or cell)\n";
  }
  if (!got.ok()) {
    err << "meshadapt: " << got.status().message() << "\n";
    return kExitInvalid;
  }
  *fields = *std::move(got);
  return -1;
}

void KeepTheStepsTheFormatHolds(io::FileFormat format, const std::string& out, io::MeshFile* written,
                                std::ostream& err) {
  if (written->time_steps.size() > 1 && format != io::FileFormat::kExodus && format != io::FileFormat::kGmsh) {
    err << "warning: " << out << ": only the last of " << written->time_steps.size()
        << " time steps written (this format holds one; write .exo or .msh for all)\n";
    written->time_steps.clear();
  }
}

void PutTransferredFields(const io::MeshFile& in, const std::vector<FieldOrigin>& origin,
                          std::vector<core::Field>* fields, io::MeshFile* written) {
  if (!in.time_steps.empty() && !fields->empty()) {
    written->time_steps.resize(in.time_steps.size());
    for (size_t k = 0; k < in.time_steps.size(); ++k) written->time_steps[k].time = in.time_steps[k].time;
  }
  for (size_t i = 0; i < fields->size(); ++i) {
    core::Field& f = (*fields)[i];
    const FieldOrigin& o = origin[i];
    const bool point = f.association == core::FieldAssociation::kPoint;
    if (o.step >= 0) {
      io::MeshFile::TimeStep& t = written->time_steps[o.step];
      (point ? t.point_data : t.cell_data)[o.name] = f.values;
      if (o.step + 1 < static_cast<int>(written->time_steps.size())) continue;  // the last step also goes below
    }
    if (f.components != 1) (point ? written->point_components : written->cell_components)[o.name] = f.components;
    (point ? written->point_data : written->cell_data)[o.name] = std::move(f.values);
  }
}

absl::StatusOr<io::FileFormat> CheckOutputFormat(const std::string& path, const io::WriteOptions& write,
                                                 std::ostream& err) {
  return OutputFormat(path, write, err);
}

}  // namespace meshadapt::cli
