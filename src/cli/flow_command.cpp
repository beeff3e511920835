// `cutflow flow` and `cutflow flatten`: load → initialize φ → run the cut flow (two regions, or
// N regions for the clustering/label initializations) → flatten → write cut.obj, cut_mesh.obj,
// pattern.svg, fields.ply and report.json. On failure report.json is still written, with the
// error, and the exception reaches main() for its exit code.

#include "cli_args.h"

#include "cutflow/core/errors.h"
#include "cutflow/core/json_writer.h"
#include "cutflow/flatten/chart_report.h"
#include "cutflow/flatten/flatten_cut.h"
#include "cutflow/flatten/write_pattern.h"
#include "cutflow/flatten/write_preview.h"
#include "cutflow/flow/cut_flow.h"
#include "cutflow/flow/initialize.h"
#include "cutflow/flow/interrupt.h"
#include "cutflow/flow/multi_region_flow.h"
#include "cutflow/flow/write_outputs.h"
#include "cutflow/levelset/multi_level_set.h"
#include "cutflow/mesh/load_mesh.h"
#include "cutflow/mesh/mesh_conversion.h"
#include "cutflow/mesh/mesh_quality.h"
#include "cutflow/mesh/remesh.h"
#include "cutflow/solve/linear_solver.h"

#include <signal.h>
#include <unistd.h>

#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>

namespace cutflow::cli {

namespace {

const std::vector<CliOption> kFlowOptions = {
    {"--output", "OUTDIR", "output directory (also -o); created if missing"},
    {"--init", "SPEC", "initial cut (default: plane through the centroid, normal to the longest "
                       "axis, one per connected component): plane:NX,NY,NZ,D | "
                       "plane-per-component | normals:K | random:K[,SEED] | meancurv:K | "
                       "patch:X,Y,Z,R | labels:FILE"},
    {"--remesh", "TARGET", "isotropic remeshing first, to TARGET x the mean edge length (use 1 "
                           "for the mean); every output is on the remeshed surface"},
    {"--refine-curvature", "BOUND", "then split edges until each face's integrated curvature "
                                    "|K_f| < BOUND (face count capped); outputs on that surface"},
    {"--energy", "NAME", "distortion energy: dirichlet (default), rescaled, hencky"},
    {"--length", "W", "length weight alpha_L on cut length / sqrt(area) (default 1; hencky 0.05)"},
    {"--tau", "T", "largest time step, unit-area units (default 0.0625; halved as needed)"},
    {"--iters", "N", "maximum number of iterations (default 100; 0 writes the initial cut)"},
    {"--max-move", "H", "largest explicit move of the cut, in mean edge lengths (default 0.5)"},
    {"--step", "MODE", "step control: line-search (default: backtracking on E_total; two "
                       "regions: tau doubled after an accepted step, moves <= 2 edges), adaptive "
                       "(tau halved until the cut moves <= --max-move), fixed (--tau every step, "
                       "no move limit; two regions only)"},
    {"--band", "B", "redistance only within B mean edge lengths of the cut (default 8; 0 = "
                    "everywhere); fields.ply's phi is clamped to +-band beyond"},
    {"--threads", "T", "BLAS threads in the factorizations (default 1: the Yamabe blocks run on "
                       "all cores instead, byte-identical results on every machine)"},
    {"--smooth-velocity", "S", "smooth the cut's velocity along the cut over S mean edge lengths "
                               "(default: 2 with N regions and --length <= 0.1, else 0 = the paper's raw velocity)"},
    {"--stop-tol", "R", "converged when the lowest E_total fell by < R per iteration over the last "
                        "30, with at most 1 in 4 of them backtracking (default 1e-5)"},
    {"--no-flatten", "", "skip flattening (no UVs, pattern.svg or distortion metrics)"},
    {"--units", "U", "the input's length unit, mm | cm | m | in: the pattern prints at true size "
                     "(without it, scaled to fit one sheet)"},
    {"--sheet", "SIZE", "paper for the pattern: A4 (default) | A3 | A2 | A1 | A0 | letter | WxHmm; "
                        "pattern-1.svg ... when the panels need several sheets"},
    {"--svg-scale", "S", "millimetres on paper per input unit (overrides --units and the fit)"},
    {"--seam-allowance", "D", "draw a seam-allowance outline at distance D (input units)"},
    {"--quiet", "", "no progress output"},
    {"--help", "", "show this help"},
};

const char* kFlowUsage = "cutflow flow MESH -o OUTDIR [options]";
const char* kFlowDescription =
    "Runs the conformal cut flow (Sharp & Crane 2018), then cuts every patch to a disk and\n"
    "flattens it at true scale. `plane:` starts from a two-region cut; the other initializations\n"
    "start from N regions meeting at triple points. Writes OUTDIR/report.json,\n"
    "cut.obj (the cut as polylines or segments), cut_mesh.obj (the split mesh, one group per\n"
    "patch, a vt per corner unless --no-flatten), pattern.svg (true-scale panels with seam\n"
    "labels) and fields.ply (per-vertex phi or region, and u). Weights are dimensionless: the\n"
    "surface is scaled to unit area internally; lengths in the report are in input units.\n"
    "With --remesh and/or --refine-curvature the flow runs on the preprocessed surface and ALL\n"
    "outputs (fields.ply, cut.obj, cut_mesh.obj, pattern.svg) are on that surface, not the\n"
    "input's; report.json input.remeshed gives the counts before and after.";

const std::vector<CliOption> kFlattenOptions = {
    {"--output", "OUTDIR", "output directory (also -o); created if missing"},
    {"--labels", "FILE", "region id per vertex or per face, one integer a line"},
    {"--units", "U", "the input's length unit, mm | cm | m | in: the pattern prints at true size "
                     "(without it, scaled to fit one sheet)"},
    {"--sheet", "SIZE", "paper for the pattern: A4 (default) | A3 | A2 | A1 | A0 | letter | WxHmm; "
                        "pattern-1.svg ... when the panels need several sheets"},
    {"--svg-scale", "S", "millimetres on paper per input unit (overrides --units and the fit)"},
    {"--seam-allowance", "D", "draw a seam-allowance outline at distance D (input units)"},
    {"--quiet", "", "no progress output"},
    {"--help", "", "show this help"},
};

const char* kFlattenUsage = "cutflow flatten MESH --labels FILE -o OUTDIR [options]";
const char* kFlattenDescription =
    "Flattens a given cut without running the flow: the regions of FILE are cut to disks and\n"
    "flattened at true scale, with the same outputs and metrics as `cutflow flow`.";

bool is_multi_region_init(const std::string& spec) {
  const std::string kind = spec.substr(0, spec.find(':'));
  return kind == "normals" || kind == "random" || kind == "meancurv" || kind == "patch" ||
         kind == "labels";
}

void write_options(JsonWriter& j, const CutFlowOptions& o, const std::string& init, bool multi) {
  j.key("options").begin_object();
  j.field("init", init).field("regions_mode", multi ? "multi" : "two");
  j.field("energy", to_string(o.energy)).field("length_weight", o.length_weight);
  j.field("tau", o.time_step).field("max_iterations", o.max_iterations);
  j.field("step_control", to_string(o.step_control));
  if (o.step_control == StepControl::LineSearch) {
    j.key("line_search").begin_object();
    j.field("max_move", o.line_search.max_move).field("armijo", o.line_search.armijo);
    j.field("max_retries", o.line_search.max_retries);
    j.end_object();
  }
  j.field("max_move", o.max_move).field("stop_window", o.stop_window);
  j.field("stop_tolerance", o.stop_tolerance).field("sliver_aspect", o.sliver_aspect);
  j.field("velocity_smoothing", o.velocity_smoothing >= 0 ? o.velocity_smoothing
                                : multi && o.length_weight <= 0.1 ? 2.0 : 0.0);
  j.field("nonmonotone_window", o.line_search.nonmonotone_window);
  j.field("redistance", o.redistance).field("redistance_band", o.redistance_band);
  j.field("min_edge_fraction", o.cut.min_edge_fraction);
  j.field("normalization", "unit area");
  // The caller closes "options" after adding the output options.
}

void write_stages(JsonWriter& j, const std::map<std::string, double>& stages) {
  j.key("stages").begin_object();
  for (const auto& [name, sec] : stages) j.field(name, sec);
  j.end_object();
}

// One entry of "iterations" (fields shared by both flows first, so scripts can rely on them).
std::string record_json(const IterationRecord& r) {
  JsonWriter j;
  j.begin_object();
  j.field("iter", r.iter).field("E_dirichlet", r.E_dirichlet).field("E_hencky", r.E_hencky);
  j.field("E_distortion", r.E_distortion);
  j.field("cut_length", r.cut_length).field("cut_length_over_sqrt_area", r.cut_length_normalized);
  j.field("E_total", r.E_total).field("regions", r.regions).field("cut_vertices", r.crossings);
  j.field("cut_loops", r.cut_loops).field("cut_open_chains", r.cut_open_chains);
  j.field("tau", r.tau).field("rejected_steps", r.rejected_steps);
  j.field("line_search_exhausted", r.line_search_exhausted).field("seconds", r.seconds);
  write_stages(j, r.stages);
  j.end_object();
  return j.str();
}

std::string record_json(const MultiRegionRecord& r) {
  JsonWriter j;
  j.begin_object();
  j.field("iter", r.iter).field("E_dirichlet", r.E_dirichlet).field("E_hencky", r.E_hencky);
  j.field("E_distortion", r.E_distortion);
  j.field("cut_length", r.cut_length).field("cut_length_over_sqrt_area", r.cut_length_normalized);
  j.field("E_total", r.E_total).field("regions", r.regions).field("cut_vertices", r.crossings);
  j.field("patches", r.patches).field("triple_points", r.triple_points);
  j.field("topology_events", r.topology_events);
  j.field("total_topology_events", r.total_topology_events);
  j.key("region_patches").begin_array();
  for (int p : r.region_patches) j.value(p);
  j.end_array();
  j.field("islands_removed", r.islands_removed);
  j.field("tau", r.tau).field("rejected_steps", r.rejected_steps).field("seconds", r.seconds);
  write_stages(j, r.stages);
  j.end_object();
  return j.str();
}

void write_flatten_metrics(JsonWriter& j, const FlattenResult& f, double sqrt_area) {
  const DistortionMetrics& m = f.metrics;
  j.field("charts", static_cast<long>(f.charts.size())).field("flipped_triangles", m.flipped_triangles);
  j.field("area_distortion_mean_abs_log", m.area_distortion_mean_abs_log);
  j.field("area_distortion_max_abs_log", m.area_distortion_max_abs_log);
  j.field("quasi_conformal_mean", m.quasi_conformal_mean);
  j.field("quasi_conformal_max", m.quasi_conformal_max);
  j.field("symmetric_dirichlet_mean", m.symmetric_dirichlet_mean);
  j.field("seam_length", m.seam_length).field("seam_length_over_sqrt_area", m.seam_length / sqrt_area);
  j.field("extra_cut_length", f.extra_cut_length).field("flatten_fallbacks", f.fallbacks);
  j.field("split_patches", f.split_patches).field("split_length", f.split_length);
  j.field("flatten_seconds", f.seconds);
  j.field("skipped_patches", f.skipped_patches);
  j.key("flatten_notes").begin_array();
  for (const auto& line : f.report) j.value(line);
  j.end_array();
}

// Everything report.json holds; filled as the run goes, so a failure still reports what was done.
struct RunState {
  std::string mesh_path;
  std::string init;
  bool multi = false;
  CutFlowOptions options;
  std::unique_ptr<LoadResult> loaded;
  std::string quality_json;           // assess_mesh_quality of the loaded mesh
  std::vector<std::string> warnings;  // quality (and preprocessing) warnings
  std::string remeshed_json;          // what --remesh / --refine-curvature did, if given
  std::vector<std::string> records;  // serialized iteration records
  std::unique_ptr<FlattenResult> flat;
  double sqrt_area = 1;
  std::string stop_reason = "none";
  bool quiet = false;
  // Every option that shapes the outputs, for report.json's "options".
  bool flatten = true;
  PatternSvgOptions svg;
  bool svg_scale_given = false;
  double remesh_target = 0, curvature_bound = 0;
  std::unique_ptr<PatternSummary> pattern;     // what the pattern writer laid out
  std::vector<std::string> output_warnings;    // degraded outputs: status "warning"
  std::vector<std::string> output_notes;       // e.g. seam labels left out: listed, status unchanged
};

// The first object of report.json: what a person looks at first.
void write_summary(JsonWriter& j, const RunState& st, const std::string& status, double total_seconds) {
  j.key("summary").begin_object();
  j.field("status", status);
  j.key("warnings").begin_array();
  for (const auto& w : st.warnings) j.value(w);
  for (const auto& w : st.output_warnings) j.value(w);
  for (const auto& w : st.output_notes) j.value(w);
  j.end_array();
  if (st.flat) {
    const DistortionMetrics& m = st.flat->metrics;
    j.field("charts", static_cast<long>(st.flat->charts.size()));
    j.field("flatten_fallbacks", st.flat->fallbacks).field("flipped_triangles", m.flipped_triangles);
    j.field("area_distortion_mean_abs_log", m.area_distortion_mean_abs_log);
    j.field("quasi_conformal_mean", m.quasi_conformal_mean);
    j.field("seam_length", m.seam_length).field("seam_length_over_sqrt_area", m.seam_length / st.sqrt_area);
  } else {
    j.key("charts").null();
  }
  j.field("stop_reason", st.stop_reason);
  j.field("seconds", total_seconds);
  if (st.svg.unit.empty()) j.key("units").null();
  else j.field("units", st.svg.unit);
  if (st.pattern) {
    j.key("pattern").begin_object();
    j.field("scale", st.pattern->scale_text).field("mm_per_unit", st.pattern->mm_per_unit);
    j.field("sheets", st.pattern->pages).field("seams", st.pattern->seams);
    j.field("labels_placed", st.pattern->labels_placed).field("labels_skipped", st.pattern->labels_skipped);
    j.key("files").begin_array();
    for (const auto& f : st.pattern->files) j.value(f);
    j.end_array();
    j.end_object();
  }
  j.end_object();
}

// The output options, appended to "options" (still open).
void write_output_options(JsonWriter& j, const RunState& st) {
  j.field("threads", solver_threads());
  if (st.remesh_target > 0) j.field("remesh", st.remesh_target);
  else j.key("remesh").null();
  if (st.curvature_bound > 0) j.field("refine_curvature", st.curvature_bound);
  else j.key("refine_curvature").null();
  j.field("no_flatten", !st.flatten);
  if (st.svg_scale_given) j.field("svg_scale", st.svg.mm_per_unit);
  else j.key("svg_scale").null();
  if (st.svg.unit.empty()) j.key("units").null();
  else j.field("units", st.svg.unit);
  j.field("sheet", st.svg.sheet.name);
  j.key("sheet_mm").begin_array().value(st.svg.sheet.width).value(st.svg.sheet.height).end_array();
  j.field("seam_allowance", st.svg.seam_allowance_units);
}

std::string report_json(const RunState& st, const std::string& status, const std::string& error,
                        double total_seconds) {
  JsonWriter j;
  j.begin_object();
  write_summary(j, st, status, total_seconds);
  j.field("status", status);
  if (!error.empty()) j.field("error", error);
  j.field("schema", kReportSchema).field("cutflow_version", CUTFLOW_VERSION);
  j.key("input").begin_object();
  j.field("path", st.mesh_path);
  if (st.loaded) {
    const MeshReport& mesh = st.loaded->report;
    j.field("vertices", mesh.vertices).field("faces", mesh.faces);
    j.key("repairs").begin_object();
    for (const auto& [name, count] : mesh.repairs) j.field(name, count);
    j.end_object();
    j.key("mesh").raw(mesh.to_json());
  }
  if (!st.quality_json.empty()) {
    j.key("quality").raw(st.quality_json);
    j.key("warnings").begin_array();
    for (const auto& w : st.warnings) j.value(w);
    j.end_array();
  }
  if (!st.remeshed_json.empty()) j.key("remeshed").raw(st.remeshed_json);
  j.end_object();
  write_options(j, st.options, st.init, st.multi);
  write_output_options(j, st);
  j.end_object();
  j.key("final");
  if (st.records.empty()) {
    j.null();
  } else {
    // The last record, extended with the flattening's metrics.
    std::string text = st.records.back();
    if (st.flat) {
      JsonWriter extra;
      extra.begin_object();
      write_flatten_metrics(extra, *st.flat, st.sqrt_area);
      extra.end_object();
      text = text.substr(0, text.size() - 1) + "," + extra.str().substr(1);
    }
    j.raw(text);
  }
  j.field("stop_reason", st.stop_reason);
  j.field("total_seconds", total_seconds);
  if (st.flat) j.key("per_chart").raw(per_chart_json(*st.flat));
  j.key("iterations").begin_array();
  for (const auto& r : st.records) j.raw(r);
  j.end_array();
  j.end_object();
  // Top-level members and the members of summary, input and options one a line; deeper values,
  // and `final` (an iteration record, like each entry of `iterations`), compact on one line.
  return pretty_json(j.str(), 2, 2, {"final"}) + "\n";
}

// Preprocessing of the triangulation before the flow (paper Sec. 6.1); 0 = off.
struct PreprocessOptions {
  double remesh_target = 0;     // --remesh: target edge length in mean edge lengths
  double curvature_bound = 0;   // --refine-curvature: bound on |K_f|
  bool any() const { return remesh_target > 0 || curvature_bound > 0; }
};

// Runs the requested preprocessing; the flow and every output then use the returned surface.
TriangleMesh preprocess(const Mesh& mesh, const PreprocessOptions& pre, RunState& st, bool quiet) {
  TriangleMesh tm = to_triangle_mesh(mesh);
  if (!pre.any()) return tm;
  JsonWriter j;
  j.begin_object();
  j.field("vertices_before", static_cast<long>(tm.num_vertices()));
  j.field("faces_before", static_cast<long>(tm.num_faces()));
  if (pre.remesh_target > 0) {
    RemeshOptions ro;
    ro.target_factor = pre.remesh_target;
    const RemeshResult r = remesh_isotropic(mesh, ro);
    tm = to_triangle_mesh(r.mesh);
    j.key("isotropic").begin_object();
    j.field("target_factor", pre.remesh_target).field("target_edge_length", r.target_edge_length);
    j.field("iterations", ro.iterations).field("protect_boundary", ro.protect_boundary);
    j.field("vertices", r.vertices_after).field("faces", r.faces_after);
    j.field("mean_edge_before", r.mean_edge_before).field("mean_edge_after", r.mean_edge_after);
    j.end_object();
    if (!quiet)
      std::cerr << "cutflow: remeshed to " << r.vertices_after << " vertices, " << r.faces_after
                << " faces (target edge " << r.target_edge_length << ")\n";
  }
  if (pre.curvature_bound > 0) {
    CurvatureRefineOptions co;
    co.bound = pre.curvature_bound;
    CurvatureRefineResult r = refine_curvature(tm, co);
    tm = std::move(r.mesh);
    j.key("refine_curvature").begin_object();
    j.field("bound", co.bound).field("faces_before", r.faces_before).field("faces", r.faces_after);
    j.field("max_abs_K_before", r.max_abs_curvature_before);
    j.field("max_abs_K_after", r.max_abs_curvature_after);
    j.field("rounds", r.rounds).field("splits", r.splits).field("converged", r.converged);
    j.field("cap_hit", r.cap_hit);
    j.end_object();
    if (r.cap_hit) {
      char buf[200];
      std::snprintf(buf, sizeof buf,
                    "--refine-curvature: face cap reached at %ld faces; max |K_f| = %.3g is "
                    "still above the bound %g", r.faces_after, r.max_abs_curvature_after, co.bound);
      st.warnings.push_back(buf);
      if (!quiet) std::cerr << "cutflow: warning: " << buf << "\n";
    }
  }
  const MeshQualityReport q = assess_mesh_quality(tm);
  j.field("vertices", static_cast<long>(tm.num_vertices()));
  j.field("faces", static_cast<long>(tm.num_faces()));
  j.key("quality").raw(q.to_json());
  j.end_object();
  st.remeshed_json = j.str();
  return tm;
}

struct OutputOptions {
  bool flatten = true;
  PatternSvgOptions svg;
  bool svg_scale_given = false;
};

OutputOptions parse_output_options(const CliArgs& args, const std::string& command) {
  OutputOptions out;
  out.flatten = !args.has("--no-flatten");
  out.svg.sheet = parse_sheet_size(args.get("--sheet", "A4"));
  if (args.has("--units")) {
    out.svg.unit_mm = parse_length_unit(args.get("--units", ""));
    out.svg.unit = args.get("--units", "");
    for (char& c : out.svg.unit) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  }
  // --svg-scale, else true size for a declared unit, else (0) fitted to one sheet.
  out.svg.mm_per_unit = args.get_double("--svg-scale", out.svg.unit_mm);
  if (args.has("--svg-scale") && !(out.svg.mm_per_unit > 0 && std::isfinite(out.svg.mm_per_unit)))
    throw ArgumentError(command + ": --svg-scale must be > 0");
  const double allowance = args.get_double("--seam-allowance", 0.0);
  if (!(allowance >= 0 && std::isfinite(allowance)))
    throw ArgumentError(command + ": --seam-allowance must be >= 0");
  out.svg.seam_allowance_units = allowance;
  out.svg_scale_given = args.has("--svg-scale");
  return out;
}

// Flattens a cut in input units (so UVs, the SVG and the metrics are at true scale) and writes
// cut_mesh.obj with UVs and pattern.svg; without flattening, cut_mesh.obj is grouped by region.
void write_mesh_outputs(const std::filesystem::path& outdir, CutMesh cut,
                        const TriangleMesh& positions, const Eigen::VectorXd& flow_u,
                        const OutputOptions& out, RunState& st) {
  cut.tm = positions;
  if (!out.flatten) {
    write_cut_mesh_obj((outdir / "cut_mesh.obj").string(), cut, positions);
    return;
  }
  st.flat = std::make_unique<FlattenResult>(flatten_cut(cut, FlattenOptions{}, flow_u));
  // A chart off its prediction (a fallback, a flip, an overlap) makes the run a warning.
  if (const std::string w = flatten_warning(*st.flat); !w.empty()) {
    st.output_warnings.push_back(w);
    if (!st.quiet) std::cerr << "cutflow: warning: " << w << "\n";
  }
  write_pattern_obj((outdir / "cut_mesh.obj").string(), *st.flat, positions);
  st.pattern = std::make_unique<PatternSummary>(write_pattern_files(outdir.string(), *st.flat, out.svg));
  write_preview_png((outdir / "preview.png").string(), *st.flat);
  st.pattern->files.push_back("preview.png");
  for (const std::string& w : st.pattern->warnings) {
    st.output_notes.push_back(w);
    if (!st.quiet) std::cerr << "cutflow: warning: " << w << "\n";
  }
}

// A progress line on a terminal: iteration, energy, cut length, elapsed time.
void print_progress(int iter, int max_iter, double E, double cut_length, double seconds) {
  const int width = 30;
  const int filled = max_iter > 0 ? width * iter / max_iter : width;
  std::fprintf(stderr, "\r[%-*s] iter %d/%d  E=%.5g  cut=%.4g  %.1fs ", width,
               std::string(filled, '#').c_str(), iter, max_iter, E, cut_length, seconds);
}

// While alive, SIGINT and SIGTERM ask the flow to stop (flow_interrupt_requested); a second
// signal then takes its default action.
class InterruptGuard {
 public:
  InterruptGuard() {
    flow_interrupt_requested = false;
    struct sigaction sa {};
    sa.sa_handler = [](int) { flow_interrupt_requested.store(true); };
    sigemptyset(&sa.sa_mask);
    sa.sa_flags = SA_RESETHAND;
    sigaction(SIGINT, &sa, &old_int_);
    sigaction(SIGTERM, &sa, &old_term_);
  }
  ~InterruptGuard() {
    sigaction(SIGINT, &old_int_, nullptr);
    sigaction(SIGTERM, &old_term_, nullptr);
  }
  InterruptGuard(const InterruptGuard&) = delete;
  InterruptGuard& operator=(const InterruptGuard&) = delete;

 private:
  struct sigaction old_int_ {}, old_term_ {};
};

int run_cut_flow(const std::string& mesh_path, const std::filesystem::path& outdir,
                 const std::string& init_arg, const CutFlowOptions& options,
                 const OutputOptions& out, const PreprocessOptions& pre, bool quiet) {
  const bool progress = !quiet && isatty(STDERR_FILENO);
  std::error_code ec;
  std::filesystem::create_directories(outdir, ec);
  if (ec) throw OutputError(outdir.string() + ": cannot create output directory: " + ec.message());
  const std::string report_path = (outdir / "report.json").string();
  if (!std::ofstream(report_path + ".tmp"))  // fail now, not after the flow
    throw OutputError(outdir.string() + ": output directory is not writable");
  std::remove((report_path + ".tmp").c_str());
  bool writing = false;  // an IoError from here on is an output error
  const auto t_start = std::chrono::steady_clock::now();
  auto elapsed = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  };

  RunState st;
  st.mesh_path = mesh_path;
  st.init = init_arg;
  st.multi = is_multi_region_init(init_arg);
  st.options = options;
  st.quiet = quiet;
  st.flatten = out.flatten;
  st.svg = out.svg;
  st.svg_scale_given = out.svg_scale_given;
  st.remesh_target = pre.remesh_target;
  st.curvature_bound = pre.curvature_bound;
  try {
    if (pre.any() && init_arg.rfind("labels:", 0) == 0)
      throw ArgumentError("flow: --remesh/--refine-curvature cannot be combined with labels:");
    st.loaded = std::make_unique<LoadResult>(load_mesh(mesh_path));
    {
      const TriangleMesh input = to_triangle_mesh(st.loaded->mesh);
      if (!quiet)
        std::cerr << "cutflow: " << mesh_path << ": " << input.num_vertices() << " vertices, "
                  << input.num_faces() << " faces\n";
      MeshQualityReport quality = assess_mesh_quality(input);
      st.quality_json = quality.to_json();
      st.warnings = quality.warnings;
      if (!quiet)
        for (const auto& w : st.warnings) std::cerr << "cutflow: warning: " << w << "\n";
    }
    // Everything from here on (flow, fields, cut, pattern) is on the preprocessed surface.
    const TriangleMesh tm = preprocess(st.loaded->mesh, pre, st, quiet);
    auto on_record = [&](const auto& r) {
      st.records.push_back(record_json(r));
      if (progress) print_progress(r.iter, options.max_iterations, r.E_total, r.cut_length, elapsed());
    };

    if (st.multi) {
      MultiRegionFlow flow(tm, initial_multi_level_set(tm, st.init), options);
      st.sqrt_area = flow.scale();
      st.stop_reason = to_string(flow.run(on_record));
      if (progress) std::fprintf(stderr, "\n");
      writing = true;
      const TriangleMesh positions = flow.cut_mesh_input_units();
      write_cut_segments_obj((outdir / "cut.obj").string(), flow.cut().num_parent_vertices,
                             flow.cut().segments, positions);
      Eigen::VectorXd region(tm.num_vertices());
      const std::vector<int> labels = flow.vertex_regions();
      for (int i = 0; i < tm.num_vertices(); ++i) region[i] = labels[i];
      write_fields_ply((outdir / "fields.ply").string(), tm,
                       {{"region", region}, {"u", flow.yamabe().u.head(tm.num_vertices())}});
      write_mesh_outputs(outdir, as_cut_mesh(flow.cut()), positions, flow.yamabe().u, out, st);
    } else {
      st.init = effective_init_spec(tm, st.init);
      CutFlow flow(tm, initial_level_set(tm, st.init), options);
      st.sqrt_area = flow.scale();
      st.stop_reason = to_string(flow.run(on_record));
      if (progress) std::fprintf(stderr, "\n");
      writing = true;
      const TriangleMesh positions = flow.cut_mesh_input_units();
      write_cut_polylines_obj((outdir / "cut.obj").string(), flow.cut(), positions);
      write_fields_ply((outdir / "fields.ply").string(), tm,
                       {{"phi", flow.phi()}, {"u", flow.parent_u()}});
      write_mesh_outputs(outdir, flow.cut(), positions, flow.yamabe().u, out, st);
    }
    const bool interrupted = flow_interrupt_requested.load();
    write_file_atomically(report_path, report_json(st, interrupted ? "interrupted" : st.output_warnings.empty() ? "ok" : "warning", "", elapsed()));
    if (!quiet && options.max_iterations == 0)
      std::cerr << "cutflow: wrote " << outdir.string() << " (no flow step taken)\n";
    else if (!quiet)
      std::cerr << "cutflow: " << st.stop_reason << " after " << st.records.size() - 1
                << " iterations; wrote " << outdir.string() << "\n";
    return interrupted ? static_cast<int>(ExitCode::Interrupted) : 0;
  } catch (const std::exception& e) {
    if (progress) std::fprintf(stderr, "\n");
    st.stop_reason = "error";
    try {
      write_file_atomically(report_path, report_json(st, "error", e.what(), elapsed()));
    } catch (const std::exception&) {
      // The original error matters more than a failure to record it.
    }
    if (writing && dynamic_cast<const IoError*>(&e) && !dynamic_cast<const OutputError*>(&e))
      throw OutputError(e.what());
    throw;
  }
}

}  // namespace

namespace {

struct FlowSettings {
  CutFlowOptions options;
  PreprocessOptions pre;
  OutputOptions out;
  int threads = 1;
};

// Every flow option's value, checked before anything is loaded or created.
FlowSettings parse_flow_settings(const CliArgs& args) {
  FlowSettings settings;
  CutFlowOptions& options = settings.options;
  options.energy = parse_distortion_energy(args.get("--energy", "dirichlet"));
  options.length_weight = args.get_double("--length", default_length_weight(options.energy));
  options.time_step = args.get_double("--tau", options.time_step);
  options.max_iterations = args.get_int("--iters", options.max_iterations);
  options.max_move = args.get_double("--max-move", options.max_move);
  options.step_control = parse_step_control(args.get("--step", "line-search"));
  if (options.step_control == StepControl::Fixed && is_multi_region_init(args.get("--init", "")))
    throw ArgumentError("flow: --step fixed applies to the two-region flow only (the N-region "
                        "flow takes adaptive or line-search)");
  options.stop_tolerance = args.get_double("--stop-tol", options.stop_tolerance);
  check_init_kind(args.get("--init", ""));
  options.velocity_smoothing = args.get_double("--smooth-velocity", options.velocity_smoothing);
  if (args.has("--smooth-velocity") && !(options.velocity_smoothing >= 0))
    throw ArgumentError("flow: --smooth-velocity must be >= 0");
  options.redistance_band = args.get_double("--band", options.redistance_band);
  if (!(options.redistance_band >= 0)) throw ArgumentError("flow: --band must be >= 0");
  settings.threads = args.get_int("--threads", 1);
  if (settings.threads < 1) throw ArgumentError("flow: --threads must be >= 1");
  if (options.length_weight < 0) throw ArgumentError("flow: --length must be >= 0");
  if (!(options.time_step > 0)) throw ArgumentError("flow: --tau must be > 0");
  if (options.max_iterations < 0) throw ArgumentError("flow: --iters must be >= 0");
  if (!(options.max_move > 0)) throw ArgumentError("flow: --max-move must be > 0");
  if (!(options.stop_tolerance >= 0)) throw ArgumentError("flow: --stop-tol must be >= 0");
  PreprocessOptions& pre = settings.pre;
  pre.remesh_target = args.get_double("--remesh", 0.0);
  pre.curvature_bound = args.get_double("--refine-curvature", 0.0);
  if (args.has("--remesh") && !(pre.remesh_target > 0 && std::isfinite(pre.remesh_target)))
    throw ArgumentError("flow: --remesh must be > 0 (1 = the mean edge length)");
  if (args.has("--refine-curvature") && !(pre.curvature_bound > 0))
    throw ArgumentError("flow: --refine-curvature must be > 0");
  settings.out = parse_output_options(args, "flow");
  return settings;
}

}  // namespace

const std::vector<CliOption>& flow_option_spec() { return kFlowOptions; }

void validate_flow_options(const CliArgs& args) { parse_flow_settings(args); }

int run_flow(const std::vector<std::string>& argv) {
  const CliArgs args = parse_cli_args(argv, kFlowOptions);
  if (args.has("--help")) {
    std::cout << format_help(kFlowUsage, kFlowDescription, kFlowOptions);
    return 0;
  }
  if (args.positional.size() != 1) throw ArgumentError("flow: expected one MESH argument (see --help)");
  if (!args.has("--output")) throw ArgumentError("flow: missing -o OUTDIR");
  const FlowSettings settings = parse_flow_settings(args);
  set_solver_threads(settings.threads);
  const InterruptGuard interrupt_guard;  // SIGINT/SIGTERM: stop, write the best state, exit 130
  return run_cut_flow(args.positional[0], args.get("--output", ""), args.get("--init", ""),
                      settings.options, settings.out, settings.pre, args.has("--quiet"));
}

int run_flatten(const std::vector<std::string>& argv) {
  const CliArgs args = parse_cli_args(argv, kFlattenOptions);
  if (args.has("--help")) {
    std::cout << format_help(kFlattenUsage, kFlattenDescription, kFlattenOptions);
    return 0;
  }
  if (args.positional.size() != 1)
    throw ArgumentError("flatten: expected one MESH argument (see --help)");
  if (!args.has("--output")) throw ArgumentError("flatten: missing -o OUTDIR");
  if (!args.has("--labels")) throw ArgumentError("flatten: missing --labels FILE");
  // The given cut is the initial state of a multi-region flow run for zero iterations.
  CutFlowOptions options;
  options.max_iterations = 0;
  return run_cut_flow(args.positional[0], args.get("--output", ""),
                      "labels:" + args.get("--labels", ""), options,
                      parse_output_options(args, "flatten"), PreprocessOptions{}, args.has("--quiet"));
}

}  // namespace cutflow::cli
