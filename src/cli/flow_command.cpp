// `cutflow flow`: load → initialize φ → run the cut flow → write cut.obj, cut_mesh.obj,
// fields.ply and report.json. On failure report.json is still written, with the error.

#include "cli_args.h"

#include "cutflow/core/errors.h"
#include "cutflow/core/json_writer.h"
#include "cutflow/flow/cut_flow.h"
#include "cutflow/flow/initialize.h"
#include "cutflow/flow/write_outputs.h"
#include "cutflow/mesh/load_mesh.h"
#include "cutflow/mesh/mesh_conversion.h"

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>

namespace cutflow::cli {

namespace {

const std::vector<CliOption> kFlowOptions = {
    {"--output", "OUTDIR", "output directory (also -o); created if missing"},
    {"--init", "SPEC", "initial cut: plane:NX,NY,NZ,D (default: plane through the centroid, "
                       "normal to the longest bounding-box axis)"},
    {"--energy", "NAME", "distortion energy: dirichlet (default)"},
    {"--length", "W", "length weight alpha_L on cut length / sqrt(area) (default 1)"},
    {"--tau", "T", "largest time step, unit-area units (default 0.001; halved as needed)"},
    {"--iters", "N", "maximum number of iterations (default 100; 0 writes the initial cut)"},
    {"--max-move", "H", "largest explicit move of the cut, in mean edge lengths (default 0.5)"},
    {"--stop-tol", "R", "converged when E_total changes by < R per iteration over 10 (default 1e-4)"},
    {"--quiet", "", "no progress output"},
    {"--help", "", "show this help"},
};

const char* kFlowUsage = "cutflow flow MESH -o OUTDIR [options]";
const char* kFlowDescription =
    "Runs the conformal cut flow (Sharp & Crane 2018) with the Dirichlet energy on a two-region\n"
    "cut and writes OUTDIR/report.json, cut.obj (polylines), cut_mesh.obj (faces grouped by\n"
    "region) and fields.ply (per-vertex phi and u). Weights are dimensionless: the surface is\n"
    "scaled to unit area internally; lengths in the report are in input units.";

void write_options(JsonWriter& j, const CutFlowOptions& o, const std::string& init) {
  j.key("options").begin_object();
  j.field("init", init).field("energy", "dirichlet").field("length_weight", o.length_weight);
  j.field("tau", o.time_step).field("max_iterations", o.max_iterations);
  j.field("max_move", o.max_move).field("stop_window", o.stop_window);
  j.field("stop_tolerance", o.stop_tolerance).field("sliver_aspect", o.sliver_aspect);
  j.field("redistance", o.redistance).field("min_edge_fraction", o.cut.min_edge_fraction);
  j.field("normalization", "unit area");
  j.end_object();
}

void write_record(JsonWriter& j, const IterationRecord& r) {
  j.begin_object();
  j.field("iter", r.iter).field("E_dirichlet", r.E_dirichlet).field("E_hencky", r.E_hencky);
  j.field("cut_length", r.cut_length).field("cut_length_over_sqrt_area", r.cut_length_normalized);
  j.field("E_total", r.E_total).field("regions", r.regions).field("cut_vertices", r.crossings);
  j.field("cut_loops", r.cut_loops).field("cut_open_chains", r.cut_open_chains);
  j.field("tau", r.tau).field("seconds", r.seconds);
  j.key("stages").begin_object();
  for (const auto& [name, sec] : r.stages) j.field(name, sec);
  j.end_object();
  j.end_object();
}

std::string report_json(const MeshReport* mesh, const std::string& path, const CutFlowOptions& o,
                        const std::string& init, const CutFlow* flow, const std::string& status,
                        const std::string& stop_reason, const std::string& error,
                        double total_seconds) {
  JsonWriter j;
  j.begin_object();
  j.field("status", status);
  if (!error.empty()) j.field("error", error);
  j.key("input").begin_object();
  j.field("path", path);
  if (mesh) {
    j.field("vertices", mesh->vertices).field("faces", mesh->faces);
    j.key("repairs").begin_object();
    for (const auto& [name, count] : mesh->repairs) j.field(name, count);
    j.end_object();
    j.key("mesh").raw(mesh->to_json());
  }
  j.end_object();
  write_options(j, o, init);
  j.key("iterations").begin_array();
  if (flow)
    for (const auto& r : flow->history()) write_record(j, r);
  j.end_array();
  j.key("final");
  if (flow && !flow->history().empty()) {
    write_record(j, flow->history().back());
  } else {
    j.null();
  }
  j.field("stop_reason", stop_reason.empty() ? std::string("none") : stop_reason);
  j.field("total_seconds", total_seconds);
  j.end_object();
  return j.str() + "\n";
}

}  // namespace

int run_flow(const std::vector<std::string>& argv) {
  const CliArgs args = parse_cli_args(argv, kFlowOptions);
  if (args.has("--help")) {
    std::cout << format_help(kFlowUsage, kFlowDescription, kFlowOptions);
    return 0;
  }
  if (args.positional.size() != 1) throw ArgumentError("flow: expected one MESH argument (see --help)");
  if (!args.has("--output")) throw ArgumentError("flow: missing -o OUTDIR");
  const std::string energy = args.get("--energy", "dirichlet");
  if (energy != "dirichlet") throw ArgumentError("flow: unknown --energy '" + energy + "'");

  CutFlowOptions options;
  options.length_weight = args.get_double("--length", options.length_weight);
  options.time_step = args.get_double("--tau", options.time_step);
  options.max_iterations = args.get_int("--iters", options.max_iterations);
  options.max_move = args.get_double("--max-move", options.max_move);
  options.stop_tolerance = args.get_double("--stop-tol", options.stop_tolerance);
  if (options.length_weight < 0) throw ArgumentError("flow: --length must be >= 0");
  if (!(options.time_step > 0)) throw ArgumentError("flow: --tau must be > 0");
  if (options.max_iterations < 0) throw ArgumentError("flow: --iters must be >= 0");
  if (!(options.max_move > 0)) throw ArgumentError("flow: --max-move must be > 0");
  const bool quiet = args.has("--quiet");
  const bool progress = !quiet && isatty(STDERR_FILENO);

  const std::string mesh_path = args.positional[0];
  const std::filesystem::path outdir = args.get("--output", "");
  std::error_code ec;
  std::filesystem::create_directories(outdir, ec);
  if (ec) throw IoError(outdir.string() + ": cannot create output directory: " + ec.message());
  const std::string report_path = (outdir / "report.json").string();

  const auto t_start = std::chrono::steady_clock::now();
  auto elapsed = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  };
  std::string init_spec = args.get("--init", "");
  std::unique_ptr<LoadResult> loaded;
  std::unique_ptr<CutFlow> flow;
  try {
    loaded = std::make_unique<LoadResult>(load_mesh(mesh_path));
    const TriangleMesh tm = to_triangle_mesh(loaded->mesh);
    init_spec = effective_init_spec(tm, init_spec);
    const Eigen::VectorXd phi0 = initial_level_set(tm, init_spec);
    flow = std::make_unique<CutFlow>(tm, phi0, options);
    if (!quiet) std::cerr << "cutflow: " << mesh_path << ": " << tm.num_vertices() << " vertices, "
                          << tm.num_faces() << " faces\n";
    const StopReason stop = flow->run([&](const IterationRecord& r) {
      if (!progress) return;
      const int width = 30;
      const int filled = options.max_iterations > 0 ? width * r.iter / options.max_iterations : width;
      std::fprintf(stderr, "\r[%-*s] iter %d/%d  E=%.5g  E_D=%.5g  cut=%.4g  %.1fs ", width,
                   std::string(filled, '#').c_str(), r.iter, options.max_iterations, r.E_total,
                   r.E_dirichlet, r.cut_length, elapsed());
    });
    if (progress) std::fprintf(stderr, "\n");

    const TriangleMesh cut_positions = flow->cut_mesh_input_units();
    write_cut_polylines_obj((outdir / "cut.obj").string(), flow->cut(), cut_positions);
    write_cut_mesh_obj((outdir / "cut_mesh.obj").string(), flow->cut(), cut_positions);
    write_fields_ply((outdir / "fields.ply").string(), tm, flow->phi(), flow->parent_u());
    write_file_atomically(report_path, report_json(&loaded->report, mesh_path, options, init_spec,
                                                  flow.get(), "ok", to_string(stop), "",
                                                  elapsed()));
    if (!quiet) {
      const auto& f = flow->history().back();
      std::cerr << "cutflow: " << to_string(stop) << " after " << f.iter << " iterations: E_total "
                << flow->history().front().E_total << " -> " << f.E_total << ", cut length "
                << f.cut_length << "; wrote " << outdir.string() << "\n";
    }
    return 0;
  } catch (const std::exception& e) {
    if (progress) std::fprintf(stderr, "\n");
    try {
      write_file_atomically(report_path,
                            report_json(loaded ? &loaded->report : nullptr, mesh_path, options,
                                        init_spec, flow.get(), "error", "error", e.what(), elapsed()));
    } catch (const std::exception&) {
      // The original error matters more than a failure to record it.
    }
    throw;
  }
}

}  // namespace cutflow::cli
