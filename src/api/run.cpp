// The pipeline behind cutflow::cut and cut_file: validate the options, load with repairs and
// preprocess (preprocess.cpp), run the two-region or N-region flow, re-splice the cut into input
// units, flatten.
// The Result is filled as the run goes, so after a failure it still holds what was done.

#include "cutflow/cutflow.h"
#include "carry_uv.h"
#include "output_on_input.h"
#include "preprocess.h"
#include "tiny_charts.h"

#include "cutflow/core/errors.h"
#include "cutflow/core/json_writer.h"
#include "cutflow/core/parse_number.h"
#include "cutflow/core/vertex_values_file.h"
#include "cutflow/cut/extract_multi_cut_mesh.h"
#include "cutflow/flatten/write_pattern.h"
#include "cutflow/flow/distortion_target.h"
#include "cutflow/flow/initialize.h"
#include "cutflow/flow/multi_region_flow.h"
#include "cutflow/flow/one_sided_patch.h"
#include "cutflow/flow/penalized_start.h"
#include "cutflow/flow/symmetry.h"
#include "cutflow/flow/vertex_penalty.h"
#include "cutflow/flow/visibility.h"
#include "cutflow/geometry/operators.h"
#include "cutflow/geometry/transfer_fields.h"
#include "cutflow/levelset/init_spec.h"
#include "cutflow/levelset/multi_level_set.h"
#include "cutflow/mesh/mesh_conversion.h"
#include "cutflow/solve/linear_solver.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <limits>
#include <map>
#include <memory>
#include <optional>

namespace cutflow {

using api::check;
using api::hand_over_tiny_charts;
using api::kTinyChartArea;
using api::load_input;
using api::preprocess;
using api::record_input_quality;
using api::say;
using api::uses_density_file;
using api::validate_preprocessing;

namespace {

struct Cancelled {};  // thrown out of the flow when the callback returns false

// Options::length_schedule "FROM:TO" → {FROM, TO}; false if malformed.
bool parse_length_schedule(const std::string& spec, double& from, double& to) {
  const auto colon = spec.find(':');
  if (colon == std::string::npos) return false;
  const auto a = parse_double(spec.substr(0, colon)), b = parse_double(spec.substr(colon + 1));
  if (!a || !b) return false;
  from = *a, to = *b;
  return std::isfinite(from) && std::isfinite(to) && from > 0 && to > 0;
}

CutFlowOptions flow_options(const Options& o) {
  CutFlowOptions f;
  f.energy = parse_distortion_energy(o.energy);
  f.length_weight = o.length_weight.value_or(default_length_weight(f.energy));
  f.time_step = o.time_step;
  f.max_iterations = o.max_iterations;
  f.max_move = o.max_move;
  f.step_control = parse_step_control(o.step_control);
  f.stop_tolerance = o.stop_tolerance;
  f.velocity_smoothing = o.velocity_smoothing.value_or(-1);
  f.redistance_band = o.redistance_band;
  if (o.density == "uniform")
    f.density.kind = DensityOptions::Kind::Uniform;
  else if (uses_density_file(o))
    f.density.kind = DensityOptions::Kind::Painted;  // read later
  double from = 0, to = 0;
  if (!o.length_schedule.empty() && parse_length_schedule(o.length_schedule, from, to)) {
    f.length_weight = to;
    f.length_weight_start = from;
    f.length_schedule_span = o.max_iterations / 2;
  }
  const bool spacing =
      f.density.kind != DensityOptions::Kind::Curvature || f.length_weight_start > 0;
  f.min_edge_move = o.min_edge_move.value_or(spacing ? 0.5 : 0.0);
  const bool n_regions = parse_init_spec(o.init).multi_region() && !o.one_sided;
  f.nucleation.max_tries =
      n_regions && o.symmetry.empty() ? o.nucleation.value_or(kDefaultNucleation) : 0;
  return f;
}

// One entry of "iterations" (fields shared by both flows first, so scripts can rely on them).
template <class Record>
void write_common(JsonWriter& j, const Record& r) {
  j.begin_object();
  j.field("iter", r.iter).field("E_dirichlet", r.E_dirichlet).field("E_hencky", r.E_hencky);
  j.field("E_distortion", r.E_distortion);
  j.field("cut_length", r.cut_length).field("cut_length_over_sqrt_area", r.cut_length_normalized);
  j.field("E_total", r.E_total).field("E_penalty", r.E_penalty);
  j.field("regions", r.regions).field("cut_vertices", r.crossings);
}

void write_stages(JsonWriter& j, const std::map<std::string, double>& stages) {
  j.key("stages").begin_object();
  for (const auto& [name, sec] : stages) j.field(name, sec);
  j.end_object();
  j.end_object();
}

// Two-region runs (plane inits, one-sided) report their loops, α_L and patch instead of the
// N-region topology.
std::string record_json(const MultiRegionRecord& r, bool two_region) {
  JsonWriter j;
  write_common(j, r);
  if (two_region) {
    j.field("cut_loops", r.cut_loops).field("cut_open_chains", r.cut_open_chains);
    j.field("tau", r.tau)
        .field("length_weight", r.length_weight)
        .field("rejected_steps", r.rejected_steps);
    if (r.patch_area > 0)
      j.field("patch_area", r.patch_area)
          .field("E_area", r.E_area)
          .field("patch_is_disk", r.patch_is_disk);
    j.field("line_search_exhausted", r.line_search_exhausted).field("seconds", r.seconds);
    write_stages(j, r.stages);
    return j.str();
  }
  j.field("patches", r.patches).field("triple_points", r.triple_points);
  j.field("topology_events", r.topology_events);
  j.field("total_topology_events", r.total_topology_events);
  j.key("region_patches").begin_array();
  for (int p : r.region_patches) j.value(p);
  j.end_array();
  j.field("islands_removed", r.islands_removed);
  j.field("tau", r.tau).field("rejected_steps", r.rejected_steps).field("seconds", r.seconds);
  j.field("line_search_exhausted", r.line_search_exhausted);
  if (r.patches_absorbed > 0) j.field("patches_absorbed", r.patches_absorbed);
  if (r.nucleated) j.field("nucleated", true);
  write_stages(j, r.stages);
  return j.str();
}

Iteration iteration_of(const MultiRegionRecord& r, bool two_region) {
  return {r.iter,       r.E_total, r.E_distortion,
          r.cut_length, r.regions, r.crossings,
          r.tau,        r.seconds, record_json(r, two_region)};
}

// The record (index in flow.history()) whose state the flow holds: the lowest E_total after
// run(), the last with CutFlowOptions::keep_best false (two-region inits).
int written_record(const MultiRegionFlow& flow) { return flow.iteration_written(); }

// Nucleation (CutFlowOptions::nucleation): how many records are a new disk region, a note.
template <class Records>
void note_nucleations(Result& result, const Records& records) {
  int kept = 0;
  for (const auto& r : records) kept += r.nucleated;
  if (kept == 0) return;
  result.notes.push_back("nucleation: " + std::to_string(kept) +
                         " new cut(s) seeded as disk regions (iterations[].nucleated)");
  say(result.options, result.notes.back());
}

// Runs `flow` to its stop, the callback seeing every record; a false from it stops the flow.
template <class Flow, class Record>
void run_flow(Flow& flow, Result& result, const IterationCallback& on_iteration) {
  result.sqrt_area = flow.scale();
  const int first = static_cast<int>(result.iterations.size());
  struct Written {  // also when the callback stops the flow
    Result& result;
    const Flow& flow;
    int first;
    ~Written() { result.iteration_written = first + written_record(flow); }
  } written{result, flow, first};
  try {
    result.stop_reason = to_string(flow.run([&](const Record& r) {
      result.iterations.push_back(iteration_of(r, !result.multi_region));
      if (on_iteration && !on_iteration(result.iterations.back())) throw Cancelled{};
    }));
  } catch (const Cancelled&) {
    result.stop_reason = to_string(StopReason::Interrupted);
  }
  note_nucleations(result, flow.history());
  // Steps whose line search ran out of halvings keep a trial that raised E_total: say so.
  int exhausted = 0;
  for (const Record& r : flow.history()) exhausted += r.line_search_exhausted;
  if (exhausted > 0)
    result.notes.push_back(std::to_string(exhausted) + " of " +
                           std::to_string(flow.history().size() - 1) +
                           " flow steps kept a trial that raised E_total (line search exhausted; "
                           "iterations[].line_search_exhausted)");
}

FlattenOptions flatten_options(const Options& options) {
  FlattenOptions fo;
  fo.map = options.map == "isometric" ? FlattenMap::Isometric : FlattenMap::Conformal;
  if (options.glue) {
    fo.glue = true;
    fo.glue_options.max_symmetric_dirichlet = *options.glue;
  }
  return fo;
}

// The cut in input units, its polylines, and (with Options::flatten) its flat pattern. With
// `carry_from` (the flow surface's flattening, output_on "input"), each chart may take the UVs
// of its counterpart there instead of its own (carry_uv.h).
void finish(Result& result, CutMesh cut, TriangleMesh positions, const Eigen::VectorXd& flow_u,
            const std::vector<std::vector<int>>& lines,
            const FlattenResult* carry_from = nullptr) {
  for (const auto& line : lines) {
    Eigen::MatrixX3d p(line.size(), 3);
    for (size_t k = 0; k < line.size(); ++k) p.row(k) = positions.V.row(line[k]);
    result.cut_polylines.push_back(std::move(p));
  }
  cut.tm = std::move(positions);
  result.cut = std::move(cut);
  if (!result.options.flatten) return;
  FlattenOptions fo = flatten_options(result.options);
  std::unique_ptr<api::CarriedUv> carried;
  if (carry_from) {
    carried = std::make_unique<api::CarriedUv>(*carry_from);
    fo.alternative_map = [&carried](const Chart& c) { return (*carried)(c); };
  }
  result.flattening = flatten_cut(result.cut, fo, flow_u);
  // A chart off its prediction (a fallback, a flip, an overlap) or a skipped patch (faces left
  // without UVs) makes the run a warning.
  for (const std::string& w :
       {flatten_warning(*result.flattening), skipped_patches_warning(*result.flattening)})
    if (!w.empty()) {
      result.warnings.push_back(w);
      say(result.options, "warning: " + w);
    }
  if (result.options.uv == "atlas") {
    AtlasOptions ao;
    ao.resolution = result.options.atlas_resolution.value_or(ao.resolution);
    ao.padding = result.options.atlas_padding.value_or(ao.padding);
    result.atlas = pack_atlas(*result.flattening, ao);
    char buf[160];
    std::snprintf(buf, sizeof buf,
                  "atlas: %zu charts in %d x %d texels, padding %d, utilization %.1f%%",
                  result.flattening->charts.size(), ao.resolution, ao.resolution, ao.padding,
                  100 * result.atlas->utilization);
    say(result.options, buf);
    if (result.atlas->unsafe_uv_faces_left > 0) {
      const std::string w = "atlas: " + std::to_string(result.atlas->unsafe_uv_faces_left) +
                            " near-degenerate faces keep a UV area that a reader's rounding can "
                            "make <= 0";
      result.warnings.push_back(w);
      say(result.options, "warning: " + w);
    }
  }
}

// finish() on the surface the outputs go on: `input` (Options::output_on "input" after
// preprocessing) gets the final level set `phi` (#V_surface x 1 or x N) carried over and its own
// cut (output_on_input.h); without it, the flow's cut as given.
void finish_on(Result& result, const TriangleMesh* input, const Eigen::MatrixXd& phi, CutMesh cut,
               TriangleMesh positions, const Eigen::VectorXd& flow_u,
               const std::vector<std::vector<int>>& lines) {
  if (!input) {
    finish(result, std::move(cut), std::move(positions), flow_u, lines);
    return;
  }
  api::InputSurfaceCut c = api::cut_on_input(*input, result.surface, phi, result.multi_region,
                                             positions, flow_u, CutFlowOptions{}.cut);
  say(result.options, c.summary);
  // The flow surface's own flattening, whose charts' UVs the input's charts may take.
  std::optional<FlattenResult> on_flow;
  if (result.options.flatten) {
    cut.tm = positions;
    on_flow = flatten_cut(cut, flatten_options(result.options), flow_u);
  }
  result.fields = std::move(c.fields);
  result.surface = std::move(c.surface);
  TriangleMesh on_input = c.cut.tm;
  finish(result, std::move(c.cut), std::move(on_input), c.u, c.lines,
         on_flow ? &*on_flow : nullptr);
  result.output_transfer_json = c.json;
  if (result.flattening) {
    const FlattenResult& f = *result.flattening;
    result.output_transfer_json = api::with_carried_uv(c.json, f.alternative_maps_tried,
                                                       f.alternative_maps_taken, f.charts.size(),
                                                       on_flow->seconds);
    char buf[200];
    std::snprintf(buf, sizeof buf,
                  "output on the input: %d of %zu charts took the flow surface's UVs carried "
                  "over (injective and less distorted than their own flattening)",
                  f.alternative_maps_taken, f.charts.size());
    say(result.options, buf);
  }
}

// Options::one_sided: only the patch (side 0) is kept, flattened and written; it must be one
// disk (the line search keeps it one; otherwise a warning says what it became).
void finish_one_sided(Result& result, const MultiRegionFlow& flow) {
  std::vector<int> old;
  const CutMesh cut = two_region_cut_mesh(flow.cut());
  CutMesh patch = restrict_to_side(cut, 0, &old);
  const TriangleMesh full = flow.cut_mesh_input_units();
  TriangleMesh positions = patch.tm;
  Eigen::VectorXd u(static_cast<Eigen::Index>(old.size()));
  for (size_t i = 0; i < old.size(); ++i) {
    positions.V.row(static_cast<Eigen::Index>(i)) = full.V.row(old[i]);
    u[static_cast<Eigen::Index>(i)] = flow.yamabe().u[old[i]];
  }
  result.cut_parent_vertex.assign(old.begin(), old.begin() + patch.num_parent_vertices);
  const PatchTopology topo = side_topology(cut, 0);
  const double area = face_areas(positions).sum();
  const Options& o = result.options;
  JsonWriter j;
  j.begin_object().field("area", area);
  if (o.target_area)
    j.field("target_area", *o.target_area);
  else
    j.key("target_area").null();
  j.field("area_weight", o.area_weight.value_or(0)).field("faces", topo.faces);
  j.field("components", topo.components).field("euler_characteristic", topo.euler_characteristic);
  j.field("is_disk", topo.is_disk());
  const auto& h = flow.history();
  if (!h.empty()) j.field("initial_area", h.front().patch_area).field("E_area", h.back().E_area);
  j.end_object();
  result.patch_json = j.str();
  char buf[200];
  std::snprintf(buf, sizeof buf, "one-sided patch: area %.6g%s, %d faces", area,
                o.target_area ? (" (target " + std::to_string(*o.target_area) + ")").c_str() : "",
                topo.faces);
  say(o, buf);
  if (!topo.is_disk()) {
    std::snprintf(buf, sizeof buf,
                  "one-sided patch is not a disk: %d component(s), Euler characteristic %d",
                  topo.components, topo.euler_characteristic);
    result.warnings.push_back(buf);
    say(o, std::string("warning: ") + buf);
  }
  const std::vector<std::vector<int>> lines = cut_polylines(patch);
  finish(result, std::move(patch), std::move(positions), u, lines);
}

// A two-region run's outputs: fields phi (region 0 is φ < 0) and u, the two-region cut mesh.
void finish_two_region(Result& result, const TriangleMesh& tm, const TriangleMesh* on_input,
                       const MultiRegionFlow& flow) {
  const Eigen::VectorXd phi = flow.phi().col(0);
  result.fields = {{"phi", phi}, {"u", flow.parent_u()}};
  result.surface = tm;
  const CutMesh cut = two_region_cut_mesh(flow.cut());
  finish_on(result, on_input, phi, cut, flow.cut_mesh_input_units(), flow.yamabe().u,
            cut_polylines(cut));
}

// Options::flow false: the initial regions cut and flattened as they are, with no flow step and no
// Yamabe solve (so no predicted distortion). With one region every patch is cut to a disk as is.
void flatten_as_given(Result& result, const TriangleMesh& tm, const TriangleMesh* input) {
  Options& options = result.options;
  result.surface = tm;
  result.sqrt_area = std::sqrt(face_areas(tm).sum());
  if (result.multi_region) {
    const Eigen::MatrixXd phi = initial_multi_level_set(tm, options.init);
    const MultiCutMesh cut = extract_multi_cut_mesh(tm, phi);
    const std::vector<int> labels = region_labels(phi);
    result.fields = {
        {"region",
         Eigen::Map<const Eigen::VectorXi>(labels.data(), tm.num_vertices()).cast<double>()}};
    finish_on(result, input, phi, as_cut_mesh(cut), cut.tm, Eigen::VectorXd(), cut_polylines(cut));
  } else {
    options.init = effective_init_spec(tm, options.init);
    const Eigen::VectorXd phi = initial_level_set(tm, options.init);
    const CutMesh cut = extract_cut_mesh(tm, phi);
    result.fields = {{"phi", phi}};
    finish_on(result, input, phi, cut, cut.tm, Eigen::VectorXd(), cut_polylines(cut));
  }
}

// Options::max_distortion: the α search, then the flattening's check. When the flattened
// distortion exceeds D the search runs once more from the chosen state with the prediction's
// bound lowered by the flattening's loss (retarget()); if D is still missed, the closest result
// is kept with a warning.
template <class Flow, class Record, class Phi>
void run_to_target(Result& result, const TriangleMesh& tm, const Phi& phi0,
                   const CutFlowOptions& flow_opt, const IterationCallback& on_iteration,
                   const std::function<void(Flow&)>& finish_flow) {
  Options& options = result.options;
  const double D = *options.max_distortion;
  DistortionTargetOptions target;
  target.max_distortion = D;
  // A painted penalty (--penalty) is held at full weight: it says where seams must not go.
  // The visibility penalty alone (--hide-from) is relaxed when it keeps D out of reach.
  if (!options.penalty.empty()) target.relaxation_stages = 0;
  JsonWriter path;
  path.begin_object().field("max_distortion", D).key("searches").begin_array();
  std::unique_ptr<Flow> flow;
  DistortionTargetResult found;
  std::vector<int> stage_written;  // per stage of this search: its state's index in iterations
  size_t stage_start = 0;
  std::vector<Record> nucleated;  // the records that are nucleations (for the note)
  auto on_record = [&](const Record& r) {
    if (r.nucleated) nucleated.push_back(r);
    result.iterations.push_back(iteration_of(r, !result.multi_region));
    if (on_iteration && !on_iteration(result.iterations.back())) throw Cancelled{};
  };
  auto written = [&] {
    if (found.chosen >= 0 && found.chosen < static_cast<int>(stage_written.size()))
      result.iteration_written = stage_written[found.chosen];
  };
  auto on_stage = [&](const AlphaStage& s) {
    stage_written.push_back(static_cast<int>(stage_start) + s.iteration_written);
    stage_start = result.iterations.size();
    char buf[200];
    std::snprintf(buf, sizeof buf,
                  "alpha %.4g: predicted mean |log area| %.4f, seam/sqrt(area) %.3f%s", s.alpha,
                  s.predicted_distortion, s.cut_length_normalized,
                  s.meets ? "" : " (above the target)");
    say(options, buf);
  };
  int interrupted_written = -1;  // a stopped stage: the state its flow holds
  bool searched = false;         // the last search returned (its path can be recorded)
  auto search = [&](const Phi& start) {
    stage_written.clear();
    stage_start = result.iterations.size();
    searched = false;
    try {
      found = cut_to_distortion_target(tm, start, flow_opt, target, flow, on_record, on_stage);
      searched = true;
      result.stop_reason = to_string(found.last_stop);
    } catch (const Cancelled&) {
      result.stop_reason = to_string(StopReason::Interrupted);
      if (flow) interrupted_written = static_cast<int>(stage_start) + written_record(*flow);
      return false;
    }
    return found.last_stop != StopReason::Interrupted;
  };
  auto record_search = [&] {
    path.begin_object().field("predicted_target",
                              target.predicted_target > 0 ? target.predicted_target : D);
    path.key("stages").begin_array();
    for (const AlphaStage& s : found.path) {
      path.begin_object().field("alpha", s.alpha).field("iterations", s.iterations);
      path.field("stop_reason", s.stop_reason)
          .field("predicted_distortion", s.predicted_distortion);
      if (!std::isnan(s.flattened_distortion))
        path.field("flattened_distortion", s.flattened_distortion);
      if (!std::isnan(s.flattened_seam))
        path.field("flattened_seam_over_sqrt_area", s.flattened_seam);
      path.field("cut_length_over_sqrt_area", s.cut_length_normalized);
      path.field("E_total", s.E_total).field("meets", s.meets);
      if (flow_opt.length_penalty.size() > 0) path.field("penalty_factor", s.penalty_factor);
      path.end_object();
    }
    path.end_array().field("chosen", found.chosen).field("final_alpha", found.final_alpha);
    path.end_object();
  };
  bool go_on = search(phi0);
  result.sqrt_area = flow->scale();
  // From here on, warnings are the flattening's: a state flattened again drops its old ones.
  const size_t flattening_warnings = result.warnings.size();
  auto flatten_again = [&](Flow& f) {
    result.flattening.reset();
    result.cut_polylines.clear();
    result.warnings.resize(flattening_warnings);
    finish_flow(f);
  };
  finish_flow(*flow);
  if (go_on)
    written();
  else
    result.iteration_written = interrupted_written;
  double flattened = result.flattening ? result.flattening->metrics.area_distortion_mean_abs_log
                                       : std::numeric_limits<double>::quiet_NaN();
  double predicted = found.path.empty() ? 0.0 : found.path[found.chosen].predicted_distortion;
  if (go_on && result.flattening) {
    found.path[found.chosen].flattened_distortion = flattened;
    found.path[found.chosen].flattened_seam =
        result.flattening->metrics.seam_length / result.sqrt_area;
  }
  if (searched) record_search();
  // After the retargeted search: the shortest-seamed stage whose flattening meets D, not the one
  // the lowered predicted bound picked (shortest_flattened_within()). A stage tried is rebuilt
  // and flattened into `result`, then `result` is put back unless it is the best so far.
  auto keep_shortest_flattened = [&](double& chosen_flattened) {
    found.path[found.chosen].flattened_distortion = chosen_flattened;
    found.path[found.chosen].flattened_seam =
        result.flattening->metrics.seam_length / result.sqrt_area;
    // The stages tried whose flattening met D: their flows and flattened results.
    std::map<int, std::pair<std::unique_ptr<Flow>, Result>> met;
    const bool quiet = !options.verbose;
    const int k = shortest_flattened_within(found.path, found.chosen, D, [&](int stage) {
      std::unique_ptr<Flow> trial;
      restore_stage(tm, flow_opt, found, stage, trial);
      Result saved = result;
      options.verbose = false;  // the tries' flattenings say nothing
      flatten_again(*trial);
      options.verbose = !quiet;
      StageFlattening f{std::numeric_limits<double>::quiet_NaN(),
                        std::numeric_limits<double>::quiet_NaN()};
      if (result.flattening)
        f = {result.flattening->metrics.area_distortion_mean_abs_log,
             result.flattening->metrics.seam_length / result.sqrt_area};
      char buf[200];
      std::snprintf(buf, sizeof buf,
                    "alpha %.4g: seam/sqrt(area) %.3f flattens to %.4f, seam/sqrt(area) %.3f%s",
                    found.path[stage].alpha, found.path[stage].cut_length_normalized,
                    f.distortion, f.seam, f.distortion <= D ? "" : " (above max_distortion)");
      say(options, buf);
      if (f.distortion <= D)
        met.emplace(stage, std::make_pair(std::move(trial), std::move(result)));
      result = std::move(saved);
      return f;
    });
    if (k == found.chosen) return;
    found.chosen = k;
    found.final_alpha = found.path[k].alpha;
    found.reached = found.path[k].meets;
    if (const auto m = met.find(k); m != met.end()) {
      flow = std::move(m->second.first);
      result = std::move(m->second.second);
    } else {  // none met D: the least distorted, flattened once more
      restore_stage(tm, flow_opt, found, k, flow);
      flatten_again(*flow);
    }
    written();
    chosen_flattened = result.flattening->metrics.area_distortion_mean_abs_log;
    char buf[200];
    std::snprintf(buf, sizeof buf,
                  "kept alpha %.4g by its flattening: mean |log area| %.4f, seam/sqrt(area) %.3f",
                  found.final_alpha, chosen_flattened, found.path[k].flattened_seam);
    say(options, buf);
  };
  if (go_on && result.flattening && flattened > D) {
    say(options, "flattened mean |log area| " + std::to_string(flattened) + " > " +
                     std::to_string(D) + ": searching again with a lower predicted bound");
    target.predicted_target =
        retarget(target.predicted_target > 0 ? target.predicted_target : D, predicted, flattened);
    target.alpha_start = found.final_alpha;
    target.penalty_factor = found.path[found.chosen].penalty_factor;
    const Phi start = flow->phi();
    const Options kept = options;
    if (search(start)) {
      flatten_again(*flow);
      written();
      flattened = result.flattening->metrics.area_distortion_mean_abs_log;
      keep_shortest_flattened(flattened);
    }
    if (searched) record_search();
    options = kept;
  }
  note_nucleations(result, nucleated);
  if (!found.path.empty() && found.path[found.chosen].penalty_factor < 1) {
    char buf[240];
    std::snprintf(buf, sizeof buf,
                  "penalty: relaxed to %.3g of its weight, since no stage met max_distortion %g "
                  "with the full penalty (it holds back seams the distortion needs)",
                  found.path[found.chosen].penalty_factor, D);
    result.notes.push_back(buf);
    say(options, buf);
  }
  // Charts under 0.5% of the area go to their neighbours unless D is then missed (tiny_charts.h).
  std::string tiny;
  if (go_on && result.multi_region && result.flattening && !(flattened > D) &&
      flow->num_regions() > 2)
    tiny = hand_over_tiny_charts(result, *flow, D, kTinyChartArea, flatten_again, on_record,
                                 flattened);
  options.length_weight = found.final_alpha;
  path.end_array().field("final_alpha", found.final_alpha);
  path.field("flattened_mean_abs_log_area", flattened);
  const bool reached = !(flattened > D);
  path.field("reached", reached);
  if (!tiny.empty()) path.key("tiny_charts").raw(tiny);
  path.end_object();
  result.distortion_target_json = path.str();
  if (!reached) {
    char buf[320];
    std::snprintf(buf, sizeof buf,
                  "max_distortion %g not reached: the closest result has mean |log area| %.4f "
                  "(length weight %.4g)%s",
                  D, flattened, found.final_alpha,
                  options.penalty.empty()
                      ? ""
                      : "; the penalty (--penalty) is held at full weight and keeps the seams "
                        "out of the area where the distortion needs them");
    result.warnings.push_back(buf);
    say(options, std::string("warning: ") + buf);
  }
}

// Options::penalty: one η per input vertex (the file's, or `input_V`'s, order), carried through
// the loader's repairs onto the loaded `mesh` and, after preprocessing, onto `tm` by closest
// point and barycentric interpolation (transfer_fields.h). Exit 3 naming the line.
Eigen::VectorXd seam_penalty(const Result& result, const Eigen::MatrixXd* input_V, const Mesh& mesh,
                             const TriangleMesh& tm) {
  const Options& options = result.options;
  if (options.penalty.empty()) return {};
  const bool preprocessed = !result.preprocessing_json.empty();
  const TriangleMesh loaded = preprocessed ? to_triangle_mesh(mesh) : TriangleMesh();
  const TriangleMesh& on = preprocessed ? loaded : tm;
  Eigen::VectorXd eta = input_V ? load_vertex_penalty(options.penalty, *input_V, on)
                                : load_vertex_penalty(options.penalty, result.input_path, on);
  if (preprocessed) {
    FieldTransferStats stats;
    eta = transfer_vertex_fields(loaded, eta, tm.V, &stats).col(0);
    say(options, "penalty: carried from the " + std::to_string(loaded.num_vertices()) +
                     " loaded vertices to the " + std::to_string(tm.num_vertices()) +
                     " of the preprocessed surface (closest point, barycentric)");
  }
  char buf[200];
  std::snprintf(buf, sizeof buf, "penalty %s: eta in [%.4g, %.4g], > 0 at %ld of %d vertices",
                options.penalty.c_str(), eta.minCoeff(), eta.maxCoeff(),
                static_cast<long>((eta.array() > 0).count()), tm.num_vertices());
  say(options, buf);
  return eta;
}

// final.symmetry: the plane or axis, its mirror residual and the final cut's (symmetry.h).
void record_symmetry(Result& result, const TriangleMesh& tm, const SymmetryTransform& t) {
  const double cut = cut_residual(result.cut_polylines, t, mean_edge_length(tm));
  JsonWriter j;
  j.begin_object();
  auto vec = [&](const char* key, const Eigen::Vector3d& v) {
    j.key(key).begin_array().value(v.x()).value(v.y()).value(v.z()).end_array();
  };
  if (t.reflection) {
    vec("normal", t.normal);
    j.field("offset", t.offset);
  } else {
    vec("axis", t.axis);
    vec("point", t.point);
    j.field("k", t.k);
  }
  j.field("residual", t.residual).field("cut_residual", cut).end_object();
  result.symmetry_json = j.str();
  char buf[160];
  std::snprintf(buf, sizeof buf,
                "symmetry: the cut's mirror residual is %.3g mean edge lengths "
                "(95th percentile)",
                cut);
  say(result.options, buf);
}

// Options::hide_from: the visibility penalty on the flow's surface `tm`, added to `eta` (the
// painted one, or empty). A camera inside the mesh is a warning; no visible vertex exit 3.
void add_visibility_penalty(Result& result, const TriangleMesh& tm, Eigen::VectorXd& eta) {
  const Options& options = result.options;
  if (options.hide_from.empty()) return;
  const std::vector<Eigen::Vector3d> cams = camera_positions(options.hide_from, tm);
  const VisibilityPenalty vis = visibility_penalty(tm, cams, options.hide_weight);
  for (const auto& w : vis.warnings) {
    result.warnings.push_back("hide_from: " + w);
    say(options, "warning: hide_from: " + w);
  }
  if (eta.size() == 0) eta = Eigen::VectorXd::Zero(tm.num_vertices());
  eta += vis.eta;
  long seen = 0;
  for (int v : vis.visible_vertices) seen = std::max<long>(seen, v);
  say(options, "hide_from: " + std::to_string(cams.size()) + " camera(s), up to " +
                   std::to_string(seen) + " of " + std::to_string(tm.num_vertices()) +
                   " vertices visible from one");
}

// Options::penalty under the distortion target: the init's region boundaries that lie mostly
// where the painted penalty is high are merged away (penalized_start.h), a note says so. The
// flow only moves the cuts it has and a penalty only shortens them: from normals:8, spot with
// η = 50 on x > 0 kept 47% of the free run's share of cut length there; from the merged start
// 11% (issue 19).
Eigen::MatrixXd painted_start(Result& result, const TriangleMesh& tm, const Eigen::MatrixXd& phi,
                              const Eigen::VectorXd& eta) {
  const PenalizedStart start = merge_penalized_boundaries(tm, phi, eta);
  if (start.merged > 0) {
    result.notes.push_back("penalty: " + std::to_string(start.merged) +
                           " region boundaries of the init in the penalized area were merged "
                           "away, the flow starts from " +
                           std::to_string(start.phi.cols()) + " regions");
    say(result.options, result.notes.back());
  }
  return start.phi;
}

// With a length penalty (--penalty, --hide-from) the seams are first placed without it, then the
// penalized flow continues from there (both flows' records go to iterations[], a note says so).
// From the initial cut the penalty blocks the seams' growth: hidden from a camera (W 10, α_L 1,
// Dirichlet), decimated_knight stalled at E_total 55 from its plane, while the same penalized
// flow started from the unpenalized cut reaches 31 (issue 19).
template <class Flow, class Record, class Phi>
Phi placed_without_penalty(Result& result, const TriangleMesh& tm, const Phi& phi0,
                           const CutFlowOptions& flow_opt, const IterationCallback& on_iteration) {
  if (flow_opt.length_penalty.size() == 0) return phi0;
  CutFlowOptions plain = flow_opt;
  plain.length_penalty.resize(0);
  Flow flow(tm, phi0, plain);
  run_flow<Flow, Record>(flow, result, on_iteration);
  result.notes.push_back(
      "penalty: the seams were placed without the penalty first (iterations[0.." +
      std::to_string(result.iterations.size() - 1) + "], " + result.stop_reason +
      "), then the penalized flow continued from there");
  say(result.options, result.notes.back());
  return flow.phi();
}

void run_loaded(Result& result, const Mesh& mesh, const IterationCallback& on_iteration,
                const Eigen::MatrixXd* input_V = nullptr) {
  Options& options = result.options;
  record_input_quality(mesh, result);
  const TriangleMesh tm = preprocess(mesh, result);
  if (options.init == kDefaultInit && tm.num_vertices() < 8) {  // too few vertices for 8 regions
    options.init = "normals:" + std::to_string(std::max(2, tm.num_vertices()));
    result.notes.push_back(std::string("the default init ") + kDefaultInit + " became " +
                           options.init + ": the mesh has " + std::to_string(tm.num_vertices()) +
                           " vertices");
    say(options, result.notes.back());
  }
  // Options::output_on: after preprocessing, the outputs go back on the loaded mesh by default.
  std::optional<TriangleMesh> input_mesh;
  if (!result.preprocessing_json.empty()) {
    result.output_on = options.output_on;
    if (options.output_on == "input" && options.one_sided) {
      const std::string w =
          "output_on input does not apply to --one-sided yet: the outputs are on the "
          "remeshed surface (--output-on remeshed)";
      result.warnings.push_back(w);
      say(options, "warning: " + w);
      result.output_on = "remeshed";
    }
    if (result.output_on == "input") input_mesh = to_triangle_mesh(mesh);
  }
  const TriangleMesh* on_input = input_mesh ? &*input_mesh : nullptr;
  CutFlowOptions flow_opt = flow_options(options);
  flow_opt.length_penalty = seam_penalty(result, input_V, mesh, tm);
  flow_opt.penalty_form =
      options.penalty_form == "diagonal" ? PenaltyForm::Diagonal : PenaltyForm::Divergence;
  add_visibility_penalty(result, tm, flow_opt.length_penalty);
  // Options::symmetry: the transform, and φ symmetrized from the start (symmetry.h).
  std::optional<SymmetryTransform> symmetry;
  std::shared_ptr<LevelSetSymmetrizer> symmetrizer;
  if (!options.symmetry.empty()) {
    symmetry = symmetry_transform(options.symmetry, tm, options.symmetry_tolerance);
    say(options, "symmetry: " + symmetry->spec() + ", mirror residual " +
                     std::to_string(symmetry->residual) + " mean edge lengths");
    symmetrizer = std::make_shared<LevelSetSymmetrizer>(tm, *symmetry);
    flow_opt.symmetry = symmetrizer;
  }
  auto symmetric_start = [&](auto phi) {
    if (symmetrizer) {
      symmetrizer->choose_permutations(phi);
      symmetrizer->apply(phi);
    }
    return phi;
  };
  if (flow_opt.density.kind == DensityOptions::Kind::Painted)  // exit 3 naming the line
    flow_opt.density.vertex_weights =
        read_vertex_values(options.density, tm.num_vertices(), "density file");
  if (flow_opt.min_edge_move > 0 && !result.multi_region)
    options.min_edge_move = flow_opt.min_edge_move;
  if (flow_opt.velocity_smoothing < 0)
    flow_opt.velocity_smoothing = result.multi_region && flow_opt.length_weight <= 0.1 ? 2.0 : 0.0;
  options.length_weight = flow_opt.length_weight;
  options.velocity_smoothing = flow_opt.velocity_smoothing;
  options.nucleation = flow_opt.nucleation.max_tries;  // report.json: the effective value
  set_solver_threads(options.threads);
  const int n = tm.num_vertices();
  if (options.max_distortion) {  // the α search instead of one flow (validate(): no --length)
    options.length_weight.reset();
    if (result.multi_region) {
      Eigen::MatrixXd phi0 = initial_multi_level_set(tm, options.init);
      if (!options.penalty.empty())
        phi0 = painted_start(result, tm, phi0, flow_opt.length_penalty);
      run_to_target<MultiRegionFlow, MultiRegionRecord, Eigen::MatrixXd>(
          result, tm, symmetric_start(phi0), flow_opt,
          on_iteration, [&](MultiRegionFlow& flow) {
            Eigen::VectorXd region(n);
            const std::vector<int> labels = flow.vertex_regions();
            for (int i = 0; i < n; ++i) region[i] = labels[i];
            result.fields = {{"region", region}, {"u", flow.yamabe().u.head(n)}};
            result.surface = tm;
            finish_on(result, on_input, flow.phi(), as_cut_mesh(flow.cut()),
                      flow.cut_mesh_input_units(), flow.yamabe().u, cut_polylines(flow.cut()));
          });
    } else {
      options.init = effective_init_spec(tm, options.init);
      run_to_target<MultiRegionFlow, MultiRegionRecord, Eigen::MatrixXd>(
          result, tm, symmetric_start(two_region_level_sets(initial_level_set(tm, options.init))),
          two_region_descent(flow_opt), on_iteration,
          [&](MultiRegionFlow& flow) { finish_two_region(result, tm, on_input, flow); });
    }
    if (symmetry) record_symmetry(result, tm, *symmetry);
    if (result.stop_reason == "interrupted")
      result.status = "interrupted";
    else
      result.status = result.warnings.empty() ? "ok" : "warning";
    return;
  }
  if (!options.flow) {
    flatten_as_given(result, tm, on_input);
  } else if (result.multi_region) {
    MultiRegionFlow flow(tm,
                         placed_without_penalty<MultiRegionFlow, MultiRegionRecord>(
                             result, tm, symmetric_start(initial_multi_level_set(tm, options.init)),
                             flow_opt, on_iteration),
                         flow_opt);
    run_flow<MultiRegionFlow, MultiRegionRecord>(flow, result, on_iteration);
    Eigen::VectorXd region(n);
    const std::vector<int> labels = flow.vertex_regions();
    for (int i = 0; i < n; ++i) region[i] = labels[i];
    result.fields = {{"region", region}, {"u", flow.yamabe().u.head(n)}};
    result.surface = tm;
    finish_on(result, on_input, flow.phi(), as_cut_mesh(flow.cut()), flow.cut_mesh_input_units(),
              flow.yamabe().u, cut_polylines(flow.cut()));
  } else if (options.one_sided) {
    // The patch's level set: negative inside the geodesic disk of patch:X,Y,Z,R (region 0).
    const Eigen::VectorXd phi0 = initial_multi_level_set(tm, options.init).col(0);
    flow_opt.one_sided.enabled = true;
    flow_opt.one_sided.area_weight = options.area_weight.value_or(flow_opt.one_sided.area_weight);
    if (options.target_area)
      flow_opt.one_sided.target_area = *options.target_area / face_areas(tm).sum();
    options.area_weight = flow_opt.one_sided.area_weight;
    MultiRegionFlow flow(tm, two_region_level_sets(phi0), two_region_descent(flow_opt));
    run_flow<MultiRegionFlow, MultiRegionRecord>(flow, result, on_iteration);
    result.fields = {{"phi", flow.phi().col(0)}, {"u", flow.parent_u()}};
    result.surface = tm;
    finish_one_sided(result, flow);
  } else {
    options.init = effective_init_spec(tm, options.init);
    const CutFlowOptions two = two_region_descent(flow_opt);
    const Eigen::MatrixXd phi0 =
        symmetric_start(two_region_level_sets(initial_level_set(tm, options.init)));
    MultiRegionFlow flow(tm,
                         placed_without_penalty<MultiRegionFlow, MultiRegionRecord>(
                             result, tm, phi0, two, on_iteration),
                         two);
    run_flow<MultiRegionFlow, MultiRegionRecord>(flow, result, on_iteration);
    finish_two_region(result, tm, on_input, flow);
  }
  if (symmetry) record_symmetry(result, tm, *symmetry);
  if (result.stop_reason == "interrupted")
    result.status = "interrupted";
  else
    result.status = result.warnings.empty() ? "ok" : "warning";
}

// Runs `body` with `result` started; on an exception, records it (status "error") and rethrows.
template <class Body>
void run_recorded(Result& result, const Options& options, Body body) {
  const auto t0 = std::chrono::steady_clock::now();
  auto elapsed = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  result.options = options;
  try {
    validate(options);
    result.options.max_distortion = effective_max_distortion(options);  // the default target
    result.multi_region = parse_init_spec(options.init).multi_region() && !options.one_sided;
    body();
    result.seconds = elapsed();
  } catch (const std::exception& e) {
    result.status = "error";
    result.stop_reason = "error";
    result.error = e.what();
    result.seconds = elapsed();
    throw;
  }
}

}  // namespace

std::optional<double> effective_max_distortion(const Options& o) {
  if (o.max_distortion) return o.max_distortion;
  if (o.length_weight || !o.length_schedule.empty() || o.one_sided || !o.flow ||
      o.max_iterations == 0)
    return std::nullopt;
  return kDefaultMaxDistortion;
}

void validate(const Options& o) {
  parse_distortion_energy(o.energy);
  parse_step_control(o.step_control);
  const bool n_regions = parse_init_spec(o.init).multi_region() && !o.one_sided;
  check(!o.velocity_smoothing || *o.velocity_smoothing >= 0, "velocity_smoothing",
        "--smooth-velocity", "must be >= 0");
  check(o.redistance_band >= 0, "redistance_band", "--band", "must be >= 0");
  check(o.threads >= 1, "threads", "--threads", "must be >= 1");
  check(!o.length_weight || *o.length_weight >= 0, "length_weight", "--length", "must be >= 0");
  check(!o.max_distortion || (*o.max_distortion > 0 && std::isfinite(*o.max_distortion)),
        "max_distortion", "--max-distortion", "must be > 0");
  check(!(o.max_distortion && o.length_weight), "max_distortion", "--max-distortion",
        "cannot be combined with a length weight (--length): it chooses the weight");
  check(!(o.max_distortion && !o.flow), "max_distortion", "--max-distortion",
        "needs the flow (not with flatten: the cut is given)");
  check(o.time_step > 0 && std::isfinite(o.time_step), "time_step", "--tau", "must be > 0");
  check(!o.density.empty(), "density", "--density", "must be curvature, uniform or a file");
  check(o.penalty_form == "divergence" || o.penalty_form == "diagonal", "penalty_form",
        "--penalty-form", "must be divergence or diagonal");
  check_camera_specs(o.hide_from);
  check_symmetry_spec(o.symmetry);
  check(o.symmetry_tolerance > 0 && std::isfinite(o.symmetry_tolerance), "symmetry_tolerance",
        "--symmetry-tolerance", "must be > 0 (mean edge lengths)");
  check(o.hide_weight >= 0 && std::isfinite(o.hide_weight), "hide_weight", "--hide-weight",
        "must be >= 0");
  double from = 0, to = 0;
  check(o.length_schedule.empty() || parse_length_schedule(o.length_schedule, from, to),
        "length_schedule", "--length-schedule", "must be FROM:TO with two numbers > 0");
  check(o.length_schedule.empty() || !(o.length_weight || o.max_distortion), "length_schedule",
        "--length-schedule",
        "cannot be combined with --length or --max-distortion (TO is the "
        "final length weight)");
  check(o.length_schedule.empty() || !n_regions, "length_schedule", "--length-schedule",
        "applies to the two-region flow (a plane: init or --one-sided) only");
  check(!o.min_edge_move || (*o.min_edge_move > 0 && std::isfinite(*o.min_edge_move)),
        "min_edge_move", "--min-edge-move", "must be > 0");
  check(!o.min_edge_move || !n_regions, "min_edge_move", "--min-edge-move",
        "applies to the two-region flow (a plane: init or --one-sided) only");
  check(!o.nucleation || *o.nucleation >= 0, "nucleation", "--nucleate", "must be >= 0 (trials)");
  check(o.nucleation.value_or(0) == 0 || (n_regions && o.symmetry.empty()), "nucleation",
        "--nucleate",
        "applies to N-region inits (normals:, random:, meancurv:, patch:, labels:) without "
        "--one-sided or --symmetry");
  check(!o.one_sided || o.init.rfind("patch:", 0) == 0, "one_sided", "--one-sided",
        "needs a patch init (--init patch:X,Y,Z,R)");
  check(!o.one_sided || (o.flow && !o.max_distortion), "one_sided", "--one-sided",
        "cannot be combined with --max-distortion (or without a flow)");
  check(!o.target_area || (*o.target_area > 0 && std::isfinite(*o.target_area)), "target_area",
        "--target-area", "must be > 0");
  check(!o.target_area || o.one_sided, "target_area", "--target-area",
        "applies to --one-sided only");
  check(!o.area_weight || (*o.area_weight >= 0 && std::isfinite(*o.area_weight)), "area_weight",
        "--area-weight", "must be >= 0");
  check(!o.area_weight || o.one_sided, "area_weight", "--area-weight",
        "applies to --one-sided only");
  check(o.max_iterations >= 0, "max_iterations", "--iters", "must be >= 0");
  check(o.max_move > 0 && std::isfinite(o.max_move), "max_move", "--max-move", "must be > 0");
  check(o.stop_tolerance >= 0, "stop_tolerance", "--stop-tol", "must be >= 0");
  validate_preprocessing(o);
  check(o.output_on == "input" || o.output_on == "remeshed", "output_on", "--output-on",
        "must be input or remeshed");
  parse_sheet_size(o.pattern.sheet);
  if (!o.pattern.units.empty()) parse_length_unit(o.pattern.units);
  const auto& scale = o.pattern.svg_scale;
  check(!scale || (*scale > 0 && std::isfinite(*scale)), "pattern.svg_scale", "--svg-scale",
        "must be > 0");
  check(o.pattern.seam_allowance >= 0 && std::isfinite(o.pattern.seam_allowance),
        "pattern.seam_allowance", "--seam-allowance", "must be >= 0");
  check(o.uv == "layout" || o.uv == "atlas", "uv", "--uv", "must be layout or atlas");
  check(o.map == "conformal" || o.map == "isometric", "map", "--map",
        "must be conformal or isometric");
  check(!o.glue || (*o.glue > 4 && std::isfinite(*o.glue)), "glue", "--glue",
        "must be a symmetric Dirichlet bound > 4 (4 is an isometry)");
  check(!o.glue || o.map == "isometric", "glue", "--glue", "applies to --map isometric only");
  check(o.uv == "atlas" || !o.atlas_resolution, "atlas_resolution", "--atlas-resolution",
        "applies to --uv atlas only");
  check(o.uv == "atlas" || !o.atlas_padding, "atlas_padding", "--padding",
        "applies to --uv atlas only");
  check(o.flatten || o.uv != "atlas", "uv", "--uv", "atlas needs flattening (not --no-flatten)");
  const int res = o.atlas_resolution.value_or(AtlasOptions{}.resolution);
  check(res >= 16 && res <= 65536, "atlas_resolution", "--atlas-resolution",
        "must be 16 ... 65536 texels");
  check(o.atlas_padding.value_or(0) >= 0 && o.atlas_padding.value_or(0) <= res / 8, "atlas_padding",
        "--padding", "must be 0 ... atlas_resolution / 8 texels");
}

void cut_file(Result& result, const std::string& path, const Options& options,
              const IterationCallback& on_iteration) {
  result.input_path = path;
  run_recorded(result, options,
               [&] { run_loaded(result, load_input(result, path), on_iteration); });
}

Result cut_file(const std::string& path, const Options& options,
                const IterationCallback& on_iteration) {
  Result result;
  cut_file(result, path, options, on_iteration);
  return result;
}

Result cut(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, const Options& options,
           const IterationCallback& on_iteration) {
  Result result;
  run_recorded(result, options,
               [&] { run_loaded(result, load_input(result, V, F), on_iteration, &V); });
  return result;
}

}  // namespace cutflow
