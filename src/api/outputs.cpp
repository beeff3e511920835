// What a Result becomes: report.json, the files `cutflow flow` writes, a CGAL Surface_mesh.

#include "cutflow/cutflow.h"

#include "cutflow/core/errors.h"
#include "cutflow/core/json_writer.h"
#include "cutflow/cut/cut_surface_mesh.h"
#include "cutflow/flatten/chart_report.h"
#include "cutflow/flatten/write_pattern_pdf.h"
#include "cutflow/flatten/write_preview.h"
#include "cutflow/flow/flow_options.h"
#include "cutflow/flow/write_outputs.h"
#include "cutflow/report/write_report_html.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#ifndef CUTFLOW_VERSION
#define CUTFLOW_VERSION "unknown"
#endif

namespace cutflow {

namespace {

/// report.json's layout version: raised when a field changes meaning or goes away.
constexpr int kReportSchema = 1;

template <class T>
void optional_field(JsonWriter& j, const char* key, const std::optional<T>& v) {
  if (v)
    j.field(key, *v);
  else
    j.key(key).null();
}

// "options": the effective Options by field name, and the flow's fixed internals.
void write_options(JsonWriter& j, const Result& r) {
  const Options& o = r.options;
  // The line search of the plane/two-region inits differs (two_region_descent()).
  const CutFlowOptions internals =
      r.multi_region ? CutFlowOptions{} : two_region_descent(CutFlowOptions{});
  j.key("options").begin_object();
  j.field("init", o.init).field("regions_mode", r.multi_region ? "multi" : "two");
  j.field("energy", o.energy);
  optional_field(j, "length_weight", o.length_weight);
  optional_field(j, "max_distortion", o.max_distortion);
  j.field("time_step", o.time_step).field("max_iterations", o.max_iterations);
  j.field("step_control", o.step_control);
  if (o.step_control == "line-search" || o.step_control == "line_search") {
    j.key("line_search").begin_object();
    j.field("max_move",
            internals.line_search.max_move > 0 ? internals.line_search.max_move : o.max_move);
    j.field("armijo", internals.line_search.armijo);
    j.field("max_retries", internals.line_search.max_retries);
    j.end_object();
  }
  j.field("max_move", o.max_move).field("stop_window", internals.stop_window);
  j.field("stop_tolerance", o.stop_tolerance).field("sliver_aspect", internals.sliver_aspect);
  optional_field(j, "velocity_smoothing", o.velocity_smoothing);
  j.field("nonmonotone_window", internals.line_search.nonmonotone_window);
  j.field("redistance", internals.redistance).field("redistance_band", o.redistance_band);
  j.field("density", o.density).field("length_schedule", o.length_schedule);
  optional_field(j, "min_edge_move", o.min_edge_move);
  j.field("nucleation", o.nucleation.value_or(0));
  j.field("one_sided", o.one_sided);
  optional_field(j, "target_area", o.target_area);
  optional_field(j, "area_weight", o.area_weight);
  j.field("penalty", o.penalty).field("penalty_form", o.penalty_form);
  j.key("hide_from").begin_array();
  for (const auto& c : o.hide_from) j.value(c);
  j.end_array();
  j.field("hide_weight", o.hide_weight);
  j.field("symmetry", o.symmetry).field("symmetry_tolerance", o.symmetry_tolerance);
  j.field("min_edge_fraction", internals.cut.min_edge_fraction);
  j.field("normalization", "unit area");
  j.field("threads", o.threads);
  j.key("preprocessing").begin_object();
  j.field("remesh", o.preprocessing.remesh);
  if (o.preprocessing.remesh_size)
    j.key("remesh_size")
        .begin_array()
        .value((*o.preprocessing.remesh_size)[0])
        .value((*o.preprocessing.remesh_size)[1])
        .end_array();
  else
    j.key("remesh_size").null();
  j.field("feature_angle", o.preprocessing.feature_angle);
  optional_field(j, "refine_curvature", o.preprocessing.refine_curvature);
  j.end_object();
  j.field("output_on", o.output_on);
  j.field("flow", o.flow).field("flatten", o.flatten);
  const SheetSize sheet = parse_sheet_size(o.pattern.sheet);
  j.key("pattern").begin_object();
  if (o.pattern.units.empty())
    j.key("units").null();
  else
    j.field("units", o.pattern.units);
  j.field("sheet", sheet.name);
  j.key("sheet_mm").begin_array().value(sheet.width).value(sheet.height).end_array();
  optional_field(j, "svg_scale", o.pattern.svg_scale);
  j.field("seam_allowance", o.pattern.seam_allowance);
  j.end_object();
  j.field("uv", o.uv);
  j.field("map", o.map);
  optional_field(j, "glue", o.glue);
  optional_field(j, "atlas_resolution", o.atlas_resolution);
  optional_field(j, "atlas_padding", o.atlas_padding);
  j.end_object();
}

void write_flatten_metrics(JsonWriter& j, const FlattenResult& f, double sqrt_area) {
  const DistortionMetrics& m = f.metrics;
  j.field("charts", static_cast<long>(f.charts.size()))
      .field("flipped_triangles", m.flipped_triangles);
  j.field("area_distortion_mean_abs_log", m.area_distortion_mean_abs_log);
  j.field("area_distortion_max_abs_log", m.area_distortion_max_abs_log);
  j.field("quasi_conformal_mean", m.quasi_conformal_mean);
  j.field("quasi_conformal_max", m.quasi_conformal_max);
  j.field("symmetric_dirichlet_mean", m.symmetric_dirichlet_mean);
  j.field("seam_length", m.seam_length)
      .field("seam_length_over_sqrt_area", m.seam_length / sqrt_area);
  j.field("extra_cut_length", f.extra_cut_length).field("flatten_fallbacks", f.fallbacks);
  j.field("seam_mismatch_max", f.seam_mismatch_max)
      .field("seam_mismatch_mean", f.seam_mismatch_mean);
  j.field("split_patches", f.split_patches).field("split_length", f.split_length);
  j.field("unsafe_uv_faces", f.unsafe_uv_faces)
      .field("unsafe_uv_faces_left", f.unsafe_uv_faces_left);
  if (f.glue.trials > 0)  // --glue: glue_charts() ran
    j.field("glues", f.glue.glues)
        .field("zips", f.glue.zips)
        .field("glued_length", f.glue.glued_length)
        .field("glue_symmetric_dirichlet_before", f.glue.symmetric_dirichlet_before)
        .field("glue_trials", f.glue.trials)
        .field("glue_seconds", f.glue_seconds);
  j.field("flatten_seconds", f.seconds);
  j.field("skipped_patches", f.skipped_patches);
  j.key("flatten_notes").begin_array();
  for (const auto& line : f.report) j.value(line);
  j.end_array();
}

// The first object of report.json: what a person looks at first.
void write_summary(JsonWriter& j, const Result& r) {
  j.key("summary").begin_object();
  j.field("status", r.status);
  j.key("warnings").begin_array();
  for (const auto* list : {&r.input_warnings, &r.warnings, &r.notes})
    for (const auto& w : *list) j.value(w);
  j.end_array();
  if (r.flattening) {
    const DistortionMetrics& m = r.flattening->metrics;
    j.field("charts", static_cast<long>(r.flattening->charts.size()));
    j.field("flatten_fallbacks", r.flattening->fallbacks)
        .field("flipped_triangles", m.flipped_triangles);
    j.field("area_distortion_mean_abs_log", m.area_distortion_mean_abs_log);
    j.field("quasi_conformal_mean", m.quasi_conformal_mean);
    j.field("seam_length", m.seam_length)
        .field("seam_length_over_sqrt_area", m.seam_length / r.sqrt_area);
  } else {
    j.key("charts").null();
  }
  j.field("stop_reason", r.stop_reason);
  j.field("seconds", r.seconds);
  if (r.atlas) {
    j.key("atlas").begin_object();
    j.field("resolution", r.atlas->resolution).field("padding", r.atlas->padding);
    j.field("utilization", r.atlas->utilization).field("texels_per_unit", r.atlas->texels_per_unit);
    j.field("unsafe_uv_faces", r.atlas->unsafe_uv_faces)
        .field("unsafe_uv_faces_left", r.atlas->unsafe_uv_faces_left);
    j.end_object();
  } else {
    j.key("atlas").null();
  }
  if (r.options.pattern.units.empty())
    j.key("units").null();
  else
    j.field("units", r.options.pattern.units);
  if (r.pattern) {
    j.key("pattern").begin_object();
    j.field("scale", r.pattern->scale_text).field("mm_per_unit", r.pattern->mm_per_unit);
    j.field("sheets", r.pattern->pages).field("seams", r.pattern->seams);
    j.field("labels_placed", r.pattern->labels_placed)
        .field("labels_skipped", r.pattern->labels_skipped);
    j.key("files").begin_array();
    for (const auto& f : r.pattern->files) j.value(f);
    j.end_array();
    j.end_object();
  }
  j.end_object();
}

// face_parent.txt: per face of cut_mesh.obj, in its order, the loaded input's face it lies in.
void write_face_parent(const std::string& path, const Result& r) {
  std::vector<int> order;  // cut-mesh faces in cut_mesh.obj's order
  order.reserve(static_cast<size_t>(r.cut.tm.num_faces()));
  if (r.flattening) {  // write_pattern_obj(): the charts' faces, then the unflattened ones
    for (const Chart& ch : r.flattening->charts)
      order.insert(order.end(), ch.face_to_cut.begin(), ch.face_to_cut.end());
    const std::vector<int>& chart = r.flattening->face_chart;
    for (int f = 0; f < r.cut.tm.num_faces(); ++f)
      if (f >= static_cast<int>(chart.size()) || chart[f] < 0) order.push_back(f);
  } else {  // write_cut_mesh_obj(): grouped by region
    const std::vector<int>& side = r.cut.face_side;
    const int regions = side.empty() ? 0 : *std::max_element(side.begin(), side.end()) + 1;
    for (int s = 0; s < regions; ++s)
      for (int f = 0; f < r.cut.tm.num_faces(); ++f)
        if (side[f] == s) order.push_back(f);
  }
  std::string text;
  text.reserve(order.size() * 7);
  for (int f : order) text += std::to_string(r.cut.face_parent[static_cast<size_t>(f)]) + "\n";
  write_file_atomically(path, text);
}

PatternSvgOptions svg_options(const Options::Pattern& p) {
  PatternSvgOptions svg;
  svg.sheet = parse_sheet_size(p.sheet);
  if (!p.units.empty()) {
    svg.unit_mm = parse_length_unit(p.units);
    svg.unit = p.units;
    for (char& c : svg.unit) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  }
  // svg_scale, else true size for a declared unit, else (0) fitted to one sheet.
  svg.mm_per_unit = p.svg_scale.value_or(svg.unit_mm);
  svg.seam_allowance_units = p.seam_allowance;
  return svg;
}

}  // namespace

std::string report_json(const Result& r) {
  JsonWriter j;
  j.begin_object();
  write_summary(j, r);
  j.field("status", r.status);
  if (!r.error.empty()) j.field("error", r.error);
  j.field("schema", kReportSchema).field("cutflow_version", CUTFLOW_VERSION);
  j.key("input").begin_object();
  j.field("path", r.input_path);
  if (r.input) {
    j.field("vertices", r.input->vertices).field("faces", r.input->faces);
    j.key("repairs").begin_object();
    for (const auto& [name, count] : r.input->repairs) j.field(name, count);
    j.end_object();
    j.key("mesh").raw(r.input->to_json());
  }
  if (!r.quality_json.empty()) {
    j.key("quality").raw(r.quality_json);
    j.key("warnings").begin_array();
    for (const auto& w : r.input_warnings) j.value(w);
    j.end_array();
  }
  if (!r.remesh_decision_json.empty()) j.key("remesh_decision").raw(r.remesh_decision_json);
  if (!r.preprocessing_json.empty()) j.key("remeshed").raw(r.preprocessing_json);
  j.end_object();
  write_options(j, r);
  j.field("output_on", r.output_on);  // the surface cut_mesh.obj, fields.ply and the pattern are on
  if (!r.output_transfer_json.empty()) j.key("output_transfer").raw(r.output_transfer_json);
  j.key("final");
  if (r.iterations.empty() && !r.flattening) {
    j.null();
  } else {
    // The record of the state written (the last one unless iteration_written says otherwise;
    // none without a flow) with its index, extended with the flattening's metrics.
    const int n = static_cast<int>(r.iterations.size());
    const int written =
        r.iteration_written >= 0 && r.iteration_written < n ? r.iteration_written : n - 1;
    std::string text = r.iterations.empty() ? "{}" : r.iterations[written].json;
    if (!r.iterations.empty())
      text = text.substr(0, text.size() - 1) + ",\"iteration_written\":" + std::to_string(written) +
             "}";
    if (r.flattening) {
      JsonWriter extra;
      extra.begin_object();
      write_flatten_metrics(extra, *r.flattening, r.sqrt_area);
      extra.end_object();
      text = text.substr(0, text.size() - 1) + (text.size() > 2 ? "," : "") + extra.str().substr(1);
    }
    if (!r.symmetry_json.empty())
      text = text.substr(0, text.size() - 1) + (text.size() > 2 ? "," : "") +
             "\"symmetry\":" + r.symmetry_json + "}";
    j.raw(text);
  }
  j.field("stop_reason", r.stop_reason);
  if (!r.distortion_target_json.empty()) j.key("distortion_target").raw(r.distortion_target_json);
  if (!r.patch_json.empty()) j.key("patch").raw(r.patch_json);
  if (r.options.density != "curvature" || !r.options.length_schedule.empty()) {
    // Space-filling curves: how evenly the cut fills the surface (density.h).
    const CurveSpacing s = curve_spacing(r.surface, r.cut_polylines);
    j.key("curve_spacing").begin_object().field("mean_distance", s.mean_distance);
    j.field("std_distance", s.std_distance).field("cv", s.cv).field("max_distance", s.max_distance);
    j.field("curve_length", s.curve_length).end_object();
  }
  j.field("total_seconds", r.seconds);
  if (r.flattening) j.key("per_chart").raw(per_chart_json(*r.flattening));
  j.key("iterations").begin_array();
  for (const auto& it : r.iterations) j.raw(it.json);
  j.end_array();
  j.end_object();
  // Top-level members and the members of summary, input and options one a line; deeper values,
  // and `final` (an iteration record, like each entry of `iterations`), compact on one line.
  return pretty_json(j.str(), 2, 2, {"final"}) + "\n";
}

void prepare_output_dir(const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw OutputError(dir + ": cannot create output directory: " + ec.message());
  const std::string probe = (std::filesystem::path(dir) / "report.json.tmp").string();
  if (!std::ofstream(probe)) throw OutputError(dir + ": output directory is not writable");
  std::remove(probe.c_str());
}

void write_report(const Result& result, const std::string& dir) {
  write_file_atomically((std::filesystem::path(dir) / "report.json").string(), report_json(result));
}

void write_outputs(Result& r, const std::string& dir) {
  const auto t0 = std::chrono::steady_clock::now();
  prepare_output_dir(dir);
  const std::filesystem::path out(dir);
  const TriangleMesh& positions = r.cut.tm;
  try {
    if (r.multi_region)
      write_cut_segments_obj((out / "cut.obj").string(), r.cut.num_parent_vertices, r.cut.segments,
                             positions);
    else
      write_cut_polylines_obj((out / "cut.obj").string(), r.cut, positions);
    write_fields_ply((out / "fields.ply").string(), r.surface, r.fields);
    // On the loaded input (not on a remeshed surface), each output face's input face.
    if (r.output_on == "input" &&
        r.cut.face_parent.size() == static_cast<size_t>(r.cut.tm.num_faces()))
      write_face_parent((out / "face_parent.txt").string(), r);
    if (!r.flattening) {
      write_cut_mesh_obj((out / "cut_mesh.obj").string(), r.cut, positions);
    } else {
      // cut_mesh.obj's vt: the atlas when asked for, else the true-scale layout.
      write_pattern_obj((out / "cut_mesh.obj").string(),
                        r.atlas ? with_atlas_uv(*r.flattening, *r.atlas) : *r.flattening,
                        positions);
      r.pattern = write_pattern_files(dir, *r.flattening, svg_options(r.options.pattern));
      if (pattern_pdf_available()) {  // pattern.pdf: a page per sheet (pattern-N.svg, or
                                      // pattern.svg)
        std::vector<std::string> pages;
        for (const std::string& f : r.pattern->files)
          if (f.rfind("pattern-", 0) == 0 && f.size() > 4 &&
              f.compare(f.size() - 4, 4, ".svg") == 0)
            pages.push_back((out / f).string());
        if (pages.empty()) pages.push_back((out / "pattern.svg").string());
        write_pattern_pdf((out / "pattern.pdf").string(), pages);
        r.pattern->files.push_back("pattern.pdf");
      }
      write_preview_png((out / "preview.png").string(), *r.flattening);
      r.pattern->files.push_back("preview.png");
      for (const std::string& w : r.pattern->warnings) {
        r.notes.push_back(w);
        if (r.options.verbose) std::fprintf(stderr, "cutflow: warning: %s\n", w.c_str());
      }
    }
    // report.html shows report.json's text, so both come last; the page's own shortfalls first.
    const ReportHtmlOptions html_options;
    const FlattenResult* flat = r.flattening ? &*r.flattening : nullptr;
    for (const std::string& w : report_html_warnings(flat, html_options)) {
      const bool degraded = !report_viewer_built_in();  // no 3D view: a warning; decimated: a note
      (degraded ? r.warnings : r.notes).push_back(w);
      if (degraded && r.status == "ok") r.status = "warning";
      if (r.options.verbose)
        std::fprintf(stderr, "cutflow: %s%s\n", degraded ? "warning: " : "", w.c_str());
    }
    if (r.pattern) r.pattern->files.push_back("report.html");
    r.seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const std::string json = report_json(r);
    ReportHtmlInput page;
    page.title = std::filesystem::path(r.input_path).filename().string();
    if (page.title.empty()) page.title = "mesh";
    page.report_json = json;
    page.flat = flat;
    if (r.pattern) {
      std::ifstream svg(out / "pattern.svg");
      std::stringstream text;
      text << svg.rdbuf();
      page.pattern_svg = text.str();
    }
    write_report_html((out / "report.html").string(), page, html_options);
    write_file_atomically((out / "report.json").string(), json);
  } catch (const OutputError&) {
    throw;
  } catch (const IoError& e) {
    throw OutputError(e.what());
  }
}

Mesh to_surface_mesh(const Result& r) {
  Mesh mesh = cut_surface_mesh(r.cut);
  const int n0 = r.cut.num_parent_vertices;
  // One-sided: the cut holds the patch only, its vertex i is surface vertex cut_parent_vertex[i].
  auto of = [&](int i) { return r.cut_parent_vertex.empty() ? i : r.cut_parent_vertex[i]; };
  auto parent = mesh.add_property_map<VertexIndex, int>("v:parent", -1).first;
  for (int i = 0; i < n0; ++i) parent[VertexIndex(i)] = of(i);
  for (const auto& [name, values] : r.fields) {
    if (name == "phi") {
      auto phi = mesh.add_property_map<VertexIndex, double>("v:phi", 0.0).first;
      for (int i = 0; i < n0; ++i) phi[VertexIndex(i)] = values[of(i)];
    } else if (name == "region") {
      auto region = mesh.add_property_map<VertexIndex, int>("v:region", -1).first;
      for (int i = 0; i < n0; ++i) region[VertexIndex(i)] = static_cast<int>(values[of(i)]);
    }
  }
  auto chart = mesh.add_property_map<FaceIndex, int>("f:chart", -1).first;
  if (!r.flattening) return mesh;
  auto uv =
      mesh.add_property_map<HalfedgeIndex, Eigen::Vector2d>("h:uv", Eigen::Vector2d::Zero()).first;
  for (FaceIndex f : mesh.faces()) {
    const int fi = static_cast<int>(f);
    chart[f] = r.flattening->face_chart[fi];
    for (HalfedgeIndex h : CGAL::halfedges_around_face(mesh.halfedge(f), mesh))
      for (int k = 0; k < 3; ++k)
        if (r.cut.tm.F(fi, k) == static_cast<int>(mesh.target(h)))
          uv[h] = r.flattening->corner_uv.row(3 * fi + k).transpose();
  }
  return mesh;
}

}  // namespace cutflow
