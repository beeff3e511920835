// The pipeline's first stage (preprocess.h): load with repairs, the input's quality, the --remesh
// auto decision, adaptive / uniform remeshing or curvature refinement, and their report parts.

#include "preprocess.h"

#include "cutflow/core/errors.h"
#include "cutflow/core/json_writer.h"
#include "cutflow/mesh/adaptive_remesh.h"
#include "cutflow/mesh/mesh_conversion.h"
#include "cutflow/mesh/mesh_quality.h"
#include "cutflow/mesh/remesh.h"

#include <cstdio>
#include <iostream>

namespace cutflow::api {

void say(const Options& o, const std::string& line) {
  if (o.verbose) std::cerr << "cutflow: " << line << "\n";
}

void check(bool ok, const char* field, const char* flag, const char* rule) {
  if (!ok) throw ArgumentError(std::string(field) + " (" + flag + ") " + rule);
}

bool uses_density_file(const Options& o) {
  return o.density != "curvature" && o.density != "uniform";
}

void validate_preprocessing(const Options& o) {
  const auto& pre = o.preprocessing;
  const RemeshSpec remesh = parse_remesh_spec(pre.remesh);
  check(remesh.error.empty(), "preprocessing.remesh", "--remesh", remesh.error.c_str());
  const auto& size = pre.remesh_size;
  check(!size || ((*size)[0] > 0 && (*size)[0] <= (*size)[1] && (*size)[1] <= 1),
        "preprocessing.remesh_size", "--remesh-size",
        "must be MIN:MAX with 0 < MIN <= MAX <= 1 (fractions of the bounding-box diagonal)");
  const bool adaptive =
      remesh.kind == RemeshSpec::Kind::Auto || remesh.kind == RemeshSpec::Kind::Adaptive;
  check(!size || adaptive, "preprocessing.remesh_size", "--remesh-size",
        "applies to --remesh adaptive or auto only");
  check(pre.feature_angle > 0 && pre.feature_angle <= 180, "preprocessing.feature_angle",
        "--feature-angle",
        "must be > 0 and <= 180 degrees (the dihedral angle above which an edge is kept)");
  check(!pre.refine_curvature || *pre.refine_curvature > 0, "preprocessing.refine_curvature",
        "--refine-curvature", "must be > 0");
  const bool remeshing =
      remesh.kind == RemeshSpec::Kind::Adaptive || remesh.kind == RemeshSpec::Kind::Uniform;
  check(!((remeshing || pre.refine_curvature) && o.init.rfind("labels:", 0) == 0), "preprocessing",
        "--remesh/--refine-curvature", "cannot be combined with labels:");
  check(!(uses_density_file(o) && (remeshing || pre.refine_curvature)), "density", "--density",
        "file (one weight per input vertex) cannot be combined with --remesh/--refine-curvature");
  // Options::penalty is carried onto a preprocessed surface by closest point (run.cpp).
}

Mesh load_input(Result& result, const std::string& path) {
  LoadResult loaded = load_mesh(path);
  result.input = loaded.report;
  return std::move(loaded.mesh);
}

Mesh load_input(Result& result, const Eigen::MatrixXd& V, const Eigen::MatrixXi& F) {
  LoadResult loaded = load_mesh(V, F, "mesh arrays");
  result.input = loaded.report;
  return std::move(loaded.mesh);
}

void record_input_quality(const Mesh& mesh, Result& result) {
  const Options& options = result.options;
  const TriangleMesh input = to_triangle_mesh(mesh);
  say(options, (result.input_path.empty() ? std::string("arrays") : result.input_path) + ": " +
                   std::to_string(input.num_vertices()) + " vertices, " +
                   std::to_string(input.num_faces()) + " faces");
  const MeshQualityReport quality = assess_mesh_quality(input);
  result.quality_json = quality.to_json();
  result.input_warnings = quality.warnings;  // said by preprocess(), once it knows what it did
}

AutoRemeshDecision decide_auto_remesh(const TriangleMesh& tm, const Options& options) {
  AutoRemeshDecision d;
  const MeshQualityReport q = assess_mesh_quality(tm);
  d.slivers = q.slivers;
  d.faces = q.faces;
  d.sliver_fraction = q.faces > 0 ? static_cast<double>(q.slivers) / q.faces : 0;
  d.names_input_vertices = options.init.rfind("labels:", 0) == 0 || uses_density_file(options);
  d.remesh = !d.names_input_vertices && d.sliver_fraction > kAutoSliverFraction;
  char reason[240];
  if (d.names_input_vertices)
    std::snprintf(reason, sizeof reason,
                  "not remeshed: labels: or --density FILE name the input's vertices");
  else
    std::snprintf(reason, sizeof reason,
                  "%s: %ld of %ld faces (%.2f%%) are slivers (aspect ratio > %g), %s 1%%",
                  d.remesh ? "remeshed adaptively" : "not remeshed", q.slivers, q.faces,
                  100 * d.sliver_fraction, q.sliver_aspect, d.remesh ? "above" : "at most");
  d.reason = reason;
  JsonWriter j;
  j.begin_object().field("mode", "auto").field("remeshed", d.remesh).field("slivers", q.slivers);
  j.field("faces", q.faces).field("sliver_fraction", d.sliver_fraction);
  j.field("threshold", kAutoSliverFraction).field("reason", d.reason).end_object();
  d.json = j.str();
  return d;
}

namespace {

// The input's quality warnings (the first `count` of Result::input_warnings) on stderr. Their
// remedy "consider --remesh" is replaced by what was done when the flow runs on a remesh, e.g.
// "; remeshed adaptively (--remesh auto): 5140 faces, max aspect ratio 9.83", or by why --remesh
// auto kept the input.
void say_input_warnings(Result& result, size_t count, const std::string& done) {
  static const std::string kRemedy = "; consider --remesh";
  for (size_t i = 0; i < count && i < result.input_warnings.size(); ++i) {
    std::string& w = result.input_warnings[i];
    const size_t at = w.rfind(kRemedy);
    if (!done.empty() && at != std::string::npos && at + kRemedy.size() == w.size())
      w = w.substr(0, at) + "; " + done;
    say(result.options, "warning: " + w);
  }
}

TriangleMesh preprocess_quietly(const Mesh& mesh, Result& result, std::string* done);

}  // namespace

TriangleMesh preprocess(const Mesh& mesh, Result& result) {
  const size_t quality_warnings = result.input_warnings.size();
  std::string done;
  TriangleMesh tm = preprocess_quietly(mesh, result, &done);
  say_input_warnings(result, quality_warnings, done);
  return tm;
}

namespace {

// preprocess() but for the input's quality warnings; *done says what became of a poor
// triangulation (empty when the flow runs on the input's own, unless --remesh auto chose so).
TriangleMesh preprocess_quietly(const Mesh& mesh, Result& result, std::string* done) {
  const Options::Preprocessing& pre = result.options.preprocessing;
  TriangleMesh tm = to_triangle_mesh(mesh);
  RemeshSpec spec = parse_remesh_spec(pre.remesh);
  const bool automatic = spec.kind == RemeshSpec::Kind::Auto;
  if (automatic) {  // adaptive only on a poor triangulation (issue 21)
    const AutoRemeshDecision d = decide_auto_remesh(tm, result.options);
    result.remesh_decision_json = d.json;
    if (d.remesh) {
      say(result.options, "--remesh auto: " + d.reason);
      result.notes.push_back("--remesh auto: " + d.reason + " (--remesh none keeps the input)");
    } else if (!d.names_input_vertices) {  // "consider --remesh" would be what the run did
      char kept[160];
      std::snprintf(kept, sizeof kept,
                    "--remesh auto keeps it (%.2f%% slivers, at most 1%%); consider --remesh "
                    "adaptive",
                    100 * d.sliver_fraction);
      *done = kept;
    }
    spec.kind = d.remesh ? RemeshSpec::Kind::Adaptive : RemeshSpec::Kind::None;
    spec.value = AdaptiveRemeshOptions{}.tolerance;
  }
  if (spec.kind == RemeshSpec::Kind::None && !pre.refine_curvature) return tm;
  JsonWriter j;
  j.begin_object();
  j.field("vertices_before", static_cast<long>(tm.num_vertices()));
  j.field("faces_before", static_cast<long>(tm.num_faces()));
  if (spec.kind == RemeshSpec::Kind::Adaptive) {
    AdaptiveRemeshOptions ao;
    ao.tolerance = spec.value;
    if (pre.remesh_size) ao.size_min = (*pre.remesh_size)[0], ao.size_max = (*pre.remesh_size)[1];
    ao.feature_angle = pre.feature_angle;
    const AdaptiveRemeshResult r = remesh_adaptive(mesh, ao);
    tm = to_triangle_mesh(r.mesh);
    j.key("adaptive").begin_object();
    j.field("mode", automatic ? "auto" : "adaptive").field("tolerance", ao.tolerance);
    j.field("chord_error", r.chord_error).field("diagonal", r.diagonal);
    j.key("size").begin_array().value(ao.size_min).value(ao.size_max).end_array();
    j.field("size_min", r.size_min).field("size_max", r.size_max);
    j.field("sizing_min", r.sizing_min).field("sizing_max", r.sizing_max);
    j.field("feature_angle", ao.feature_angle);
    j.field("feature_edges_before", r.feature_edges_before);
    j.field("feature_edges_kept", r.feature_edges_after);
    j.field("boundary_edges_before", r.boundary_edges_before);
    j.field("boundary_edges_after", r.boundary_edges_after);
    j.field("faces_before", r.faces_before).field("faces", r.faces_after);
    j.field("vertices", r.vertices_after);
    j.field("slivers_before", r.slivers_before).field("slivers", r.slivers_after);
    j.field("max_aspect_before", r.max_aspect_before).field("max_aspect", r.max_aspect_after);
    j.field("faces_above_aspect_10", r.faces_above_max_aspect).field("size_scale", r.size_scale);
    j.field("face_limit_hit", r.face_limit_hit);
    j.key("cleanup").begin_object().field("collapses", r.cleanup_collapses);
    j.field("flips", r.cleanup_flips).field("splits", r.cleanup_splits).end_object();
    j.field("needle_collapses", r.needle_collapses);
    j.field("tips_trimmed", r.tips_trimmed).field("holes_filled", r.holes_filled);
    j.field("needles_blunted", r.needles_blunted).field("spikes_blunted", r.spikes_blunted);
    j.field("tiny_component_faces_removed", r.tiny_component_faces_removed);
    j.field("seconds", r.seconds);
    j.end_object();
    char buf[300];
    std::snprintf(
        buf, sizeof buf,
        "adaptive remesh: %ld -> %ld faces, slivers %ld -> %ld, max aspect ratio %.3g -> %.3g, "
        "edge sizes %.3g..%.3g, feature edges %ld -> %ld, %.2f s",
        r.faces_before, r.faces_after, r.slivers_before, r.slivers_after, r.max_aspect_before,
        r.max_aspect_after, r.sizing_min, r.sizing_max, r.feature_edges_before,
        r.feature_edges_after, r.seconds);
    say(result.options, buf);
    std::snprintf(buf, sizeof buf,
                  "remeshed adaptively (--remesh %s): %ld faces, max aspect ratio %.3g",
                  automatic ? "auto" : pre.remesh.c_str(), r.faces_after, r.max_aspect_after);
    *done = buf;
    if (r.holes_filled > 0) {
      std::snprintf(buf, sizeof buf,
                    "adaptive remesh: %ld triangular holes with a perimeter under twice the chord "
                    "error were filled (the remeshed surface has %ld fewer boundary loops)",
                    r.holes_filled, r.holes_filled);
      result.notes.push_back(buf);
      say(result.options, buf);
    }
    if (r.face_limit_hit) {
      std::snprintf(buf, sizeof buf,
                    "adaptive remesh: splitting stopped at 4 x the face budget (%ld faces): "
                    "edges longer than the sizing field asks for remain",
                    r.faces_after);
      result.input_warnings.push_back(buf);
      say(result.options, std::string("warning: ") + buf);
    }
    if (r.faces_above_max_aspect > 0) {
      std::snprintf(buf, sizeof buf,
                    "adaptive remesh: %ld faces keep an aspect ratio above %g (max %.3g): "
                    "they lie between feature lines or boundaries closer than the minimum size "
                    "(--remesh-size), or in slits between boundaries closer than the chord error",
                    r.faces_above_max_aspect, ao.max_aspect, r.max_aspect_after);
      result.input_warnings.push_back(buf);
      say(result.options, std::string("warning: ") + buf);
    }
  } else if (spec.kind == RemeshSpec::Kind::Uniform) {
    RemeshOptions ro;
    ro.target_factor = spec.value;
    const RemeshResult r = remesh_isotropic(mesh, ro);
    tm = to_triangle_mesh(r.mesh);
    j.key("isotropic").begin_object();
    j.field("target_factor", spec.value).field("target_edge_length", r.target_edge_length);
    j.field("iterations", ro.iterations).field("protect_boundary", ro.protect_boundary);
    j.field("vertices", r.vertices_after).field("faces", r.faces_after);
    j.field("mean_edge_before", r.mean_edge_before).field("mean_edge_after", r.mean_edge_after);
    j.end_object();
    say(result.options, "remeshed to " + std::to_string(r.vertices_after) + " vertices, " +
                            std::to_string(r.faces_after) + " faces (target edge " +
                            std::to_string(r.target_edge_length) + ")");
    *done = "remeshed uniformly (--remesh " + pre.remesh + "): " +
            std::to_string(r.faces_after) + " faces";
  }
  if (pre.refine_curvature) {
    CurvatureRefineOptions co;
    co.bound = *pre.refine_curvature;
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
                    "still above the bound %g",
                    r.faces_after, r.max_abs_curvature_after, co.bound);
      result.input_warnings.push_back(buf);
      say(result.options, std::string("warning: ") + buf);
    }
  }
  const MeshQualityReport q = assess_mesh_quality(tm);
  j.field("vertices", static_cast<long>(tm.num_vertices()));
  j.field("faces", static_cast<long>(tm.num_faces()));
  j.key("quality").raw(q.to_json());
  j.end_object();
  result.preprocessing_json = j.str();
  return tm;
}

}  // namespace

}  // namespace cutflow::api
