// SPDX-License-Identifier: Apache-2.0
// meshadapt-load: a ghz-style load generator for meshadapt-server (docs/performance.md "Load testing").
#include <algorithm>
#include <atomic>
#include <csignal>
#include <fstream>
#include <iostream>
#include <limits>
#include <cmath>
#include <string>
#include <thread>
#include <tuple>
#include <utility>
#include <vector>

#include "CLI/CLI.hpp"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "clients/load/go_duration.h"
#include "clients/load/load_report.h"
#include "clients/load/load_runner.h"
#include "core/grid.h"
#include "core/io/mesh_file.h"
#include "core/validate.h"

namespace {

using namespace meshadapt;  // NOLINT

constexpr int kExitOk = 0, kExitFailed = 1, kExitUsage = 2;

std::atomic<bool> interrupted{false};
extern "C" void OnSigint(int) { interrupted.store(true); }

absl::StatusOr<std::vector<double>> Numbers(const std::string& option, const std::string& text) {
  std::vector<double> values;
  for (absl::string_view token : absl::StrSplit(text, ',')) {
    double x;
    if (!absl::SimpleAtod(token, &x))
      return absl::InvalidArgumentError(absl::StrCat(option, ": '", token, "' is not a number"));
    values.push_back(x);
  }
  return values;
}

// --generate quad:NXxNY | hex:NXxNYxNZ
absl::StatusOr<core::Mesh> Generate(const std::string& spec) {
  const size_t colon = spec.find(':');
  const std::string kind = spec.substr(0, colon);
  const absl::Status usage =
      absl::InvalidArgumentError(absl::StrCat("--generate takes quad:NXxNY or hex:NXxNYxNZ, not '", spec, "'"));
  if (colon == std::string::npos) return usage;
  std::vector<int64_t> n;
  for (absl::string_view token : absl::StrSplit(spec.substr(colon + 1), 'x')) {
    int64_t v;
    if (!absl::SimpleAtoi(token, &v)) return usage;
    n.push_back(v);
  }
  if (kind == "quad" && n.size() == 2) return core::StructuredQuadGrid(n[0], n[1]);
  if (kind == "hex" && n.size() == 3) return core::StructuredHexGrid(n[0], n[1], n[2]);
  return usage;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "meshadapt-load: load generator for meshadapt-server, with ghz's flags. Sends the same Coarsen request from "
      "-c workers, closed loop or at -r calls/s, until -n calls (or for -z), and reports as ghz does (-O)."};
  load::LoadOptions options;
  std::string mesh_path, generate, box, sphere, blocks, report_path, output_path, format = "summary";
  std::string duration_text, max_duration_text, timeout_text = "20s", connect_timeout_text = "10s";
  int64_t requests = 0;
  app.add_option("--server,--host", options.client.target,
                 "HOST:PORT, HOST:PORT,HOST:PORT,... (balanced round-robin) or any gRPC target (dns:///name:port)")
      ->required();
  auto* source = app.add_option_group("mesh", "What to send: exactly one of");
  source->add_option("--mesh", mesh_path, "Mesh file (.msh, .vtk, .vtu)");
  source->add_option("--generate", generate, "quad:NXxNY or hex:NXxNYxNZ: a unit structured grid");
  source->require_option(1);
  auto* region =
      app.add_option_group("region", "Where to coarsen (default: the middle half of the bounding box on each axis)");
  region->add_option("--box", box, "X0,Y0,X1,Y1 or X0,Y0,Z0,X1,Y1,Z1: cells whose centroid is in the box");
  region->add_option("--sphere", sphere, "CX,CY,R or CX,CY,CZ,R: cells whose centroid is within R");
  region->add_option("--block", blocks, "ID[,ID...]: the cells of these blocks");
  region->require_option(0, 1);
  app.add_option("--levels", options.levels, "2:1 coarsening passes per request")
      ->check(CLI::Range(1, 64))
      ->capture_default_str();
  app.add_flag("--dry-run", options.dry_run, "Ask for dry_run (validate and send the mesh back, no coarsening)");
  app.add_option("-c,--concurrency", options.concurrency, "Calls in flight at most (one worker each)")
      ->check(CLI::Range(1, 1024))
      ->capture_default_str();
  app.add_option("-n,--total,--requests", requests, "Calls to make (default 200 when no -z is given)")
      ->check(CLI::PositiveNumber);
  app.add_option("-z,--duration", duration_text,
                 "Go duration (10s, 1m30s; a bare number is seconds): run this long, -n is ignored (as in ghz)");
  app.add_option("-x,--max-duration", max_duration_text,
                 "Go duration: stop after -n calls or this long, whichever comes first (default 10m)");
  app.add_option("-r,--rps", options.rps, "Open loop: start calls at this rate (0: closed loop)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("-t,--timeout", timeout_text, "Go duration: deadline of each call; 0: none")->capture_default_str();
  app.add_option("--connect-timeout", connect_timeout_text, "Go duration to wait for a first connection")
      ->capture_default_str();
  app.add_option("-O,--format", format, "Output format: summary, json, pretty (indented JSON), csv, html")
      ->check(CLI::IsMember({"summary", "json", "pretty", "csv", "html"}))
      ->capture_default_str();
  app.add_option("-o,--output", output_path, "Write the -O output to this file (default: standard output)");
  app.add_option("--report", report_path, "Also write the JSON report (indented) to this file");
  app.add_option("--tls-ca,--cacert", options.client.tls_ca_file,
                 "PEM CA of the server's certificate: connect with TLS");
  app.add_option("--tls-cert,--cert", options.client.tls_cert_file, "PEM client certificate (mutual TLS)");
  app.add_option("--tls-key,--key", options.client.tls_key_file, "PEM key of --tls-cert");
  app.set_version_flag("--version", "meshadapt-load 0.1.0");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? kExitOk : kExitUsage;
  }
  double duration = 0, max_duration = 0;
  for (auto [option, text, seconds] : {std::tuple("-z/--duration", &duration_text, &duration),
                                       std::tuple("-x/--max-duration", &max_duration_text, &max_duration),
                                       std::tuple("-t/--timeout", &timeout_text, &options.timeout_s),
                                       std::tuple("--connect-timeout", &connect_timeout_text,
                                                  &options.connect_timeout_s)}) {
    if (text->empty()) continue;
    absl::StatusOr<double> parsed = load::ParseGoDuration(option, *text);
    if (!parsed.ok()) {
      std::cerr << "meshadapt-load: " << parsed.status().message() << "\n";
      return kExitUsage;
    }
    *seconds = *parsed;
  }
  if (!duration_text.empty() && !(duration > 0)) {
    std::cerr << "meshadapt-load: -z/--duration must be positive\n";
    return kExitUsage;
  }
  if (!(options.connect_timeout_s > 0)) {
    std::cerr << "meshadapt-load: --connect-timeout must be positive\n";
    return kExitUsage;
  }
  if (!duration_text.empty() && !max_duration_text.empty()) {
    std::cerr << "meshadapt-load: give -z/--duration or -x/--max-duration, not both\n";
    return kExitUsage;
  }
  // ghz: -z runs for that long whatever -n says; -x caps a run of -n calls.
  if (duration > 0) {
    options.requests = 0;
    options.duration_s = duration;
  } else {
    options.requests = requests > 0 ? requests : 200;
    options.duration_s = max_duration > 0 ? max_duration : 600;
  }

  absl::StatusOr<core::Mesh> mesh;
  if (!generate.empty()) {
    mesh = Generate(generate);
    if (!mesh.ok()) {
      std::cerr << "meshadapt-load: " << mesh.status().message() << "\n";
      return kExitUsage;
    }
  } else {
    absl::StatusOr<io::MeshFile> file = io::ReadMeshFile(mesh_path);
    if (!file.ok()) {
      std::cerr << "meshadapt-load: " << file.status().message() << "\n";
      return kExitFailed;
    }
    mesh = std::move(file->mesh);
  }
  // Validated (and reoriented) once here, so every call is a valid job.
  core::ValidationReport validation;
  if (absl::Status valid = core::Validate(&*mesh, &validation); !valid.ok()) {
    std::cerr << "meshadapt-load: the mesh is invalid: " << valid.message() << "\n";
    return kExitFailed;
  }
  const bool hex = mesh->cell_type == core::CellType::kHex8;

  core::Region& r = options.region;
  if (!box.empty()) {
    absl::StatusOr<std::vector<double>> v = Numbers("--box", box);
    if (!v.ok() || !(v->size() == 6 || (v->size() == 4 && !hex))) {
      std::cerr << "meshadapt-load: --box takes " << (hex ? "X0,Y0,Z0,X1,Y1,Z1" : "X0,Y0,X1,Y1") << "\n";
      return kExitUsage;
    }
    r.kind = core::Region::Kind::kBox;
    const size_t d = v->size() / 2;
    for (size_t k = 0; k < d; ++k) r.lo[k] = (*v)[k], r.hi[k] = (*v)[d + k];
  } else if (!sphere.empty()) {
    absl::StatusOr<std::vector<double>> v = Numbers("--sphere", sphere);
    if (!v.ok() || !(v->size() == 4 || (v->size() == 3 && !hex))) {
      std::cerr << "meshadapt-load: --sphere takes " << (hex ? "CX,CY,CZ,R" : "CX,CY,R") << "\n";
      return kExitUsage;
    }
    r.kind = core::Region::Kind::kSphere;
    for (size_t k = 0; k + 1 < v->size(); ++k) r.centre[k] = (*v)[k];
    r.radius = v->back();
  } else if (!blocks.empty()) {
    r.kind = core::Region::Kind::kBlocks;
    for (absl::string_view token : absl::StrSplit(blocks, ',')) {
      int32_t id;
      if (!absl::SimpleAtoi(token, &id)) {
        std::cerr << "meshadapt-load: --block: '" << token << "' is not a block id\n";
        return kExitUsage;
      }
      r.blocks.push_back(id);
    }
  } else {
    r.kind = core::Region::Kind::kBox;
    for (int k = 0; k < 3; ++k) {
      double lo = std::numeric_limits<double>::infinity(), hi = -lo;
      for (core::Id v = 0; v < mesh->nverts(); ++v) {
        lo = std::min(lo, mesh->coords[3 * static_cast<size_t>(v) + k]);
        hi = std::max(hi, mesh->coords[3 * static_cast<size_t>(v) + k]);
      }
      r.lo[k] = lo + (hi - lo) / 4;
      r.hi[k] = hi - (hi - lo) / 4;
    }
  }

  // ghz's option keys (durations in nanoseconds, as Go writes them), then the mesh request's.
  auto ns = [](double seconds) { return static_cast<int64_t>(std::llround(seconds * 1e9)); };
  nlohmann::ordered_json recorded;
  recorded["call"] = "meshadapt.v1.MeshAdaptService.Coarsen";
  recorded["host"] = options.client.target;
  if (!options.client.tls_ca_file.empty()) recorded["cacert"] = options.client.tls_ca_file;
  if (!options.client.tls_cert_file.empty()) recorded["cert"] = options.client.tls_cert_file;
  if (!options.client.tls_key_file.empty()) recorded["key"] = options.client.tls_key_file;
  recorded["insecure"] = options.client.tls_ca_file.empty();
  recorded["rps"] = options.rps;
  recorded["concurrency"] = options.concurrency;
  recorded["total"] = options.requests;
  recorded["duration"] = duration > 0 ? ns(duration) : 0;
  recorded["max-duration"] = duration > 0 ? 0 : ns(options.duration_s);
  recorded["timeout"] = ns(options.timeout_s);
  recorded["dial-timeout"] = ns(options.connect_timeout_s);
  recorded["CPUs"] = static_cast<int>(std::thread::hardware_concurrency());
  recorded["mesh"] = generate.empty() ? mesh_path : "generate:" + generate;
  recorded["cellType"] = std::string(core::CellTypeName(mesh->cell_type));
  recorded["cells"] = mesh->ncells();
  recorded["nodes"] = mesh->nverts();
  recorded["region"] = !box.empty()      ? "box:" + box
                       : !sphere.empty() ? "sphere:" + sphere
                       : !blocks.empty() ? "block:" + blocks
                                         : absl::StrCat("box:", r.lo[0], ",", r.lo[1], ",", r.lo[2], ",", r.hi[0], ",",
                                                        r.hi[1], ",", r.hi[2]);
  recorded["levels"] = options.levels;
  recorded["dryRun"] = options.dry_run;

  std::signal(SIGINT, OnSigint);
  std::cerr << "meshadapt-load: " << options.client.target << ": " << mesh->ncells() << " "
            << core::CellTypeName(mesh->cell_type) << " cells per call, concurrency " << options.concurrency << ", "
            << (options.requests > 0 ? absl::StrCat(options.requests, " calls") : "unlimited calls") << " within "
            << load::FormatGoDuration(options.duration_s)
            << (options.rps > 0 ? absl::StrCat(" at ", options.rps, " calls/s") : "") << "\n";
  absl::StatusOr<load::LoadResult> result = load::RunLoad(*mesh, options, &interrupted);
  if (!result.ok()) {
    std::cerr << "meshadapt-load: " << result.status().message() << "\n";
    return absl::IsInvalidArgument(result.status()) ? kExitUsage : kExitFailed;
  }
  const nlohmann::ordered_json report = load::MakeReport(*result, recorded);
  auto write = [&](std::ostream& out, const std::string& how) {
    constexpr auto kReplace = nlohmann::ordered_json::error_handler_t::replace;
    if (how == "json") out << report.dump(-1, ' ', false, kReplace) << "\n";
    if (how == "pretty") out << report.dump(2, ' ', false, kReplace) << "\n";
    if (how == "csv") load::PrintCsv(report, out);
    if (how == "html") load::PrintHtml(report, out);
    if (how == "summary") load::PrintSummary(report, out);
  };
  for (const auto& [path, how] : {std::pair(output_path, format), std::pair(report_path, std::string("pretty"))}) {
    if (path.empty()) continue;
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    write(out, how);
    out.close();
    if (!out) {
      std::cerr << "meshadapt-load: " << path << ": cannot write the report\n";
      return kExitFailed;
    }
  }
  if (output_path.empty()) write(std::cout, format);
  return kExitOk;
}
