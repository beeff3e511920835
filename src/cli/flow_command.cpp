// `cutflow flow` and `cutflow flatten`: the flags parsed into cutflow::Options, then cut_file and
// write_outputs (include/cutflow/cutflow.h). On failure report.json is still written, with the
// error, and the exception reaches main() for its exit code.

#include "cli_args.h"

#include "cutflow/core/errors.h"
#include "cutflow/core/parse_number.h"
#include "cutflow/cutflow.h"
#include "cutflow/flow/interrupt.h"

#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iostream>

namespace cutflow::cli {

namespace {

// The output, pattern and progress flags, the same for `flow` and `flatten`, listed last.
std::vector<CliOption> with_output_options(std::vector<CliOption> options) {
  static const std::vector<CliOption> kOutputOptions = {
      {"--units", "U",
       "the input's length unit, mm | cm | m | in: the pattern prints at true size "
       "(without it, scaled to fit one sheet)"},
      {"--sheet", "SIZE",
       "paper for the pattern: A4 (default) | A3 | A2 | A1 | A0 | letter | WxHmm; "
       "pattern-1.svg ... when the panels need several sheets"},
      {"--svg-scale", "S", "millimetres on paper per input unit (overrides --units and the fit)"},
      {"--seam-allowance", "D", "draw a seam-allowance outline at distance D (input units)"},
      {"--uv", "KIND",
       "cut_mesh.obj's texture coordinates: layout (default: the true-scale pattern "
       "layout) | atlas (charts packed into [0,1]^2 for texturing)"},
      {"--atlas-resolution", "R", "--uv atlas: texels per side of the square atlas (default 1024)"},
      {"--map", "KIND",
       "each chart's map: conformal (default: true scale, seams keep their 3D "
       "lengths) | isometric (least symmetric Dirichlet, flip- and overlap-free; "
       "seam lengths differ, see final.seam_mismatch_max)"},
      {"--glue", "SD",
       "--map isometric: glue charts back together along their seams (whole or part, "
       "zipping slits from their tips) while the pattern's symmetric Dirichlet stays <= SD "
       "(OptCuts' bound is 4.1): shorter, open seams; default off"},
      {"--padding", "P", "--uv atlas: texels kept free between charts (default 4)"},
      {"--quiet", "", "no progress output"},
      {"--help", "", "show this help"},
  };
  options.insert(options.end(), kOutputOptions.begin(), kOutputOptions.end());
  return options;
}

const std::vector<CliOption> kFlowOptions = with_output_options({
    {"--output", "OUTDIR", "output directory (also -o); created if missing"},
    {"--init", "SPEC",
     "initial cut: normals:K (default normals:8: K regions by normal "
     "clustering) | random:K[,SEED] | meancurv:K | patch:X,Y,Z,R | labels:FILE | "
     "plane:NX,NY,NZ,D | plane-per-component (two regions: a plane through the "
     "centroid, normal to the longest axis, one per connected component)"},
    {"--remesh", "MODE",
     "auto (default: adaptive remeshing only when over 1% of the faces are "
     "slivers, aspect ratio > 20; a clean mesh is left as it is) | none (the input's "
     "own triangulation) | adaptive[:TOL] (edge length from the curvature, "
     "chord error TOL x the bbox diagonal, default 1e-3; sharp edges and the "
     "boundary kept) | a number T (uniform, T x the mean edge length); the "
     "outputs go back on the input (--output-on)"},
    {"--remesh-size", "MIN:MAX",
     "adaptive: the edge-length range, fractions of the bbox diagonal "
     "(default 0.002:0.03)"},
    {"--feature-angle", "DEG",
     "adaptive: edges whose dihedral angle exceeds DEG degrees are kept "
     "(default 60)"},
    {"--refine-curvature", "BOUND",
     "then split edges until each face's integrated curvature "
     "|K_f| < BOUND (face count capped)"},
    {"--output-on", "SURFACE",
     "after --remesh/--refine-curvature: input (default: the final level "
     "set carried back to the loaded mesh, cut and flattened there; "
     "writes face_parent.txt) | remeshed (the flow's surface)"},
    {"--energy", "NAME", "distortion energy: hencky (default), dirichlet, rescaled"},
    {"--length", "W",
     "a fixed length weight alpha_L on cut length / sqrt(area), and no distortion "
     "target (without a target the default is 0.05 for hencky, 1 otherwise)"},
    {"--max-distortion", "D",
     "the shortest seams whose flattening keeps the mean |log area "
     "ratio| <= D (default 0.1: searches alpha_L; off with --length, "
     "--length-schedule, --one-sided or --iters 0; not with --length)"},
    {"--tau", "T", "largest time step, unit-area units (default 0.0625; halved as needed)"},
    {"--iters", "N", "maximum number of iterations (default 100; 0 writes the initial cut)"},
    {"--max-move", "H", "largest explicit move of the cut, in mean edge lengths (default 0.5)"},
    {"--step", "MODE",
     "step control: line-search (default: backtracking on E_total; two "
     "regions: tau doubled after an accepted step, moves <= 2 edges), adaptive "
     "(tau halved until the cut moves <= --max-move), fixed (--tau every step, "
     "no move limit; two regions only)"},
    {"--density", "KIND",
     "the Yamabe source (space-filling curves): curvature (default: K) | "
     "uniform (a constant: evenly spaced cuts) | FILE (one weight >= 0 per "
     "vertex, one a line: cuts denser where heavier); total 4*pi"},
    {"--length-schedule", "FROM:TO",
     "two regions: lower the length weight geometrically from "
     "FROM to TO over the first half of --iters (not with --length)"},
    {"--min-edge-move", "F",
     "two regions: a step moves the cut by at most F x the smallest edge "
     "(default 0.5 with --density uniform/FILE or --length-schedule, "
     "else off)"},
    {"--nucleate", "N",
     "N-region inits: new cuts where they pay, at most N trials (on = 8, off = 0; default "
     "off): once the flow stagnates, a small disk region at a patch's largest |u|, kept when "
     "E_total falls"},
    {"--penalty", "FILE",
     "seam control: one penalty >= 0 per input vertex, a number a line in "
     "the mesh file's vertex order, or PLY.ply:NAME (the vertex property "
     "NAME of a PLY, e.g. the input's): where the cut runs its weight is "
     "W + eta with --length W, alpha_L + 0.003 eta under the "
     "distortion target (Hencky; seams avoid high values; carried onto a "
     "remeshed surface)"},
    {"--penalty-form", "F",
     "how the penalty enters the length step: divergence (default: "
     "seams also pushed down its gradient) | diagonal (the paper's Eq. 29 "
     "with alpha_L + eta on the diagonal)"},
    {"--hide-from", "X,Y,Z",
     "seam control: hide the seams from a camera at X,Y,Z (input units; "
     "repeat for more) or views:K (K cameras around the object): a "
     "visibility penalty, added to --penalty",
     true},
    {"--hide-weight", "W",
     "the --hide-from penalty's scale: W x visibility x cos(view angle) "
     "(default 10)"},
    {"--one-sided", "",
     "with --init patch:X,Y,Z,R: a bandage-like patch; distortion measured "
     "inside it only, outputs hold only the patch (one panel), kept a disk"},
    {"--target-area", "A", "--one-sided: grow or shrink the patch towards area A (input units^2)"},
    {"--area-weight", "W", "--one-sided: weight W of the area term W (A/A_t - 1)^2 (default 30)"},
    {"--symmetry", "SPEC",
     "symmetric seams: plane:NX,NY,NZ,D (mirror n.x = D) | auto (detect "
     "the mirror plane; exit 3 if none fits) | rotation:AX,AY,AZ,K (K-fold "
     "about an axis through the centroid)"},
    {"--symmetry-tolerance", "T",
     "--symmetry auto: largest mirror residual accepted, in mean "
     "edge lengths (default 1)"},
    {"--band", "B",
     "redistance only within B mean edge lengths of the cut (default 8; 0 = "
     "everywhere); fields.ply's phi is clamped to +-band beyond"},
    {"--threads", "T",
     "BLAS threads in the factorizations (default 1: the Yamabe blocks run on "
     "all cores instead, byte-identical results on every machine)"},
    {"--smooth-velocity", "S",
     "smooth the cut's velocity along the cut over S mean edge lengths "
     "(default: 2 with N regions and --length <= 0.1, else 0 = the paper's raw velocity)"},
    {"--stop-tol", "R",
     "converged when the lowest E_total fell by < R per iteration over the last "
     "60 (two regions: 30), with at most 1 in 4 of them backtracking (default 1e-5)"},
    {"--no-flatten", "", "skip flattening (no UVs, pattern.svg or distortion metrics)"},
});

const char* kFlowUsage = "cutflow flow MESH -o OUTDIR [options]";
const char* kFlowDescription =
    "Runs the conformal cut flow (Sharp & Crane 2018), then cuts every patch to a disk and\n"
    "flattens it at true scale. `plane:` starts from a two-region cut; the other initializations\n"
    "start from N regions meeting at triple points. By default (no options) it starts from 8\n"
    "regions clustered by normals, uses the Hencky energy and searches the length weight for the\n"
    "shortest seams whose flattening keeps the mean |log area ratio| <= 0.1 (--max-distortion);\n"
    "--length W runs one flow at the fixed weight W instead. Writes OUTDIR/report.json,\n"
    "cut.obj (the cut as polylines or segments), cut_mesh.obj (the split mesh, one group per\n"
    "patch, a vt per corner unless --no-flatten), pattern.svg (true-scale panels with seam\n"
    "labels), preview.png, report.html (open it in a browser: 3D view, pattern, plots, summary;\n"
    "offline) and fields.ply (per-vertex phi or region, and u). Weights are dimensionless: the\n"
    "surface is scaled to unit area internally; lengths in the report are in input units.\n"
    "A poor triangulation (over 1% slivers, as CAD exports have) is remeshed adaptively first\n"
    "(--remesh auto, the default; --remesh none keeps the input's own; report.json\n"
    "input.remesh_decision says whether and why). When remeshed, or with --refine-curvature,\n"
    "the flow runs on the preprocessed surface (report.json input.remeshed gives the counts\n"
    "before and after); by default (--output-on input) its final level set is carried back to\n"
    "the loaded mesh and every output is there: cut_mesh.obj starts with the input's vertices in\n"
    "their order, and face_parent.txt gives each of its faces' input face. --output-on remeshed\n"
    "keeps the outputs on the preprocessed surface. report.json output_on says which.";

const std::vector<CliOption> kFlattenOptions = with_output_options({
    {"--output", "OUTDIR", "output directory (also -o); created if missing"},
    {"--labels", "FILE", "region id per vertex or per face, one integer a line"},
});

const char* kFlattenUsage = "cutflow flatten MESH --labels FILE -o OUTDIR [options]";
const char* kFlattenDescription =
    "Flattens a given cut without running the flow: the regions of FILE are cut to disks and\n"
    "flattened at true scale, with the same outputs and metrics as `cutflow flow` (no predicted\n"
    "distortion: no Yamabe solve). A single label flattens the whole mesh, cut to disks.";

// The CLI's flags mapped to Options fields (README: "CLI flag → Options field"), validated by
// the library; its messages name the field and the flag, prefixed here with the command.
void parse_pattern_options(const CliArgs& args, Options& o) {
  o.flatten = !args.has("--no-flatten");
  o.pattern.sheet = args.get("--sheet", o.pattern.sheet);
  o.pattern.units = args.get("--units", "");
  if (args.has("--svg-scale")) o.pattern.svg_scale = args.get_double("--svg-scale", 0);
  o.pattern.seam_allowance = args.get_double("--seam-allowance", 0.0);
  o.uv = args.get("--uv", o.uv);
  o.map = args.get("--map", o.map);
  if (args.has("--glue")) o.glue = args.get_double("--glue", 0);
  if (args.has("--atlas-resolution")) o.atlas_resolution = args.get_int("--atlas-resolution", 0);
  if (args.has("--padding")) o.atlas_padding = args.get_int("--padding", 0);
}

Options parse_flow_options(const CliArgs& args) {
  Options o;
  o.init = args.get("--init", o.init);
  o.energy = args.get("--energy", o.energy);
  if (args.has("--length")) o.length_weight = args.get_double("--length", 0);
  if (args.has("--max-distortion")) o.max_distortion = args.get_double("--max-distortion", 0);
  o.time_step = args.get_double("--tau", o.time_step);
  o.max_iterations = args.get_int("--iters", o.max_iterations);
  o.max_move = args.get_double("--max-move", o.max_move);
  o.step_control = args.get("--step", o.step_control);
  o.stop_tolerance = args.get_double("--stop-tol", o.stop_tolerance);
  if (args.has("--smooth-velocity")) o.velocity_smoothing = args.get_double("--smooth-velocity", 0);
  o.redistance_band = args.get_double("--band", o.redistance_band);
  o.penalty = args.get("--penalty", "");
  o.penalty_form = args.get("--penalty-form", o.penalty_form);
  o.hide_from = args.get_all("--hide-from");
  o.hide_weight = args.get_double("--hide-weight", o.hide_weight);
  o.symmetry = args.get("--symmetry", "");
  o.symmetry_tolerance = args.get_double("--symmetry-tolerance", o.symmetry_tolerance);
  o.density = args.get("--density", o.density);
  o.length_schedule = args.get("--length-schedule", "");
  if (args.has("--min-edge-move")) o.min_edge_move = args.get_double("--min-edge-move", 0);
  if (args.has("--nucleate")) {
    const std::string v = args.get("--nucleate", "");
    o.nucleation = v == "on" ? 8 : v == "off" ? 0 : args.get_int("--nucleate", 0);
  }
  o.one_sided = args.has("--one-sided");
  if (args.has("--target-area")) o.target_area = args.get_double("--target-area", 0);
  if (args.has("--area-weight")) o.area_weight = args.get_double("--area-weight", 0);
  o.threads = args.get_int("--threads", o.threads);
  o.preprocessing.remesh = args.get("--remesh", o.preprocessing.remesh);
  if (args.has("--remesh-size")) {  // MIN:MAX; anything else becomes NaN for validate()
    const std::string s = args.get("--remesh-size", "");
    const size_t colon = s.find(':');
    auto number = [](const std::string& t) { return parse_double(t).value_or(std::nan("")); };
    o.preprocessing.remesh_size = std::array<double, 2>{
        colon == std::string::npos ? std::nan("") : number(s.substr(0, colon)),
        colon == std::string::npos ? std::nan("") : number(s.substr(colon + 1))};
  }
  o.preprocessing.feature_angle = args.get_double("--feature-angle", o.preprocessing.feature_angle);
  if (args.has("--refine-curvature"))
    o.preprocessing.refine_curvature = args.get_double("--refine-curvature", 0);
  o.output_on = args.get("--output-on", o.output_on);
  parse_pattern_options(args, o);
  return o;
}

void validate_for(const std::string& command, const Options& o) {
  try {
    validate(o);
  } catch (const ArgumentError& e) {
    throw ArgumentError(command + ": " + e.what());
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
  struct sigaction old_int_ {
  }, old_term_{};
};

// cut_file + write_outputs; on failure report.json is still written, with the error.
int run_pipeline(const std::string& mesh_path, const std::string& outdir, Options options,
                 bool quiet) {
  const bool progress = !quiet && isatty(STDERR_FILENO);
  prepare_output_dir(outdir);            // fail now, not after the flow
  const InterruptGuard interrupt_guard;  // SIGINT/SIGTERM: stop, write the best state, exit 130
  const auto t_start = std::chrono::steady_clock::now();
  options.verbose = !quiet;
  bool line_open = false;
  auto end_line = [&] {
    if (line_open) std::fprintf(stderr, "\n");
    line_open = false;
  };
  Result r;
  try {
    cut_file(r, mesh_path, options, [&](const Iteration& it) {
      const double t =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
      if (progress) print_progress(it.iter, options.max_iterations, it.E_total, it.cut_length, t);
      line_open = progress;
      return !flow_interrupt_requested.load();
    });
    end_line();
    if (flow_interrupt_requested.load()) r.status = "interrupted";
    write_outputs(r, outdir);
  } catch (const std::exception& e) {
    end_line();
    r.status = "error";
    r.stop_reason = "error";
    r.error = e.what();
    try {
      write_report(r, outdir);
    } catch (const std::exception&) {
      // The original error matters more than a failure to record it.
    }
    throw;
  }
  if (!quiet && options.max_iterations == 0)
    std::cerr << "cutflow: wrote " << outdir << " (no flow step taken)\n";
  else if (!quiet)
    std::cerr << "cutflow: " << r.stop_reason << " after " << r.iterations.size() - 1
              << " iterations; wrote " << outdir << "\n";
  return r.status == "interrupted" ? static_cast<int>(ExitCode::Interrupted) : 0;
}

}  // namespace

const std::vector<CliOption>& flow_option_spec() { return kFlowOptions; }

void validate_flow_options(const CliArgs& args) { validate_for("flow", parse_flow_options(args)); }

int run_flow(const std::vector<std::string>& argv) {
  const CliArgs args = parse_cli_args(argv, kFlowOptions);
  if (args.has("--help")) {
    std::cout << format_help(kFlowUsage, kFlowDescription, kFlowOptions);
    return 0;
  }
  if (args.positional.size() != 1)
    throw ArgumentError("flow: expected one MESH argument (see --help)");
  if (!args.has("--output")) throw ArgumentError("flow: missing -o OUTDIR");
  const Options options = parse_flow_options(args);
  validate_for("flow", options);
  return run_pipeline(args.positional[0], args.get("--output", ""), options, args.has("--quiet"));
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
  // The given regions, cut and flattened without a flow (one label: the whole mesh).
  Options options;
  options.init = "labels:" + args.get("--labels", "");
  options.max_iterations = 0;
  options.flow = false;
  parse_pattern_options(args, options);
  validate_for("flatten", options);
  return run_pipeline(args.positional[0], args.get("--output", ""), options, args.has("--quiet"));
}

}  // namespace cutflow::cli
