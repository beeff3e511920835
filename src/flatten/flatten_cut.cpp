#include "cutflow/flatten/flatten_cut.h"

#include "cutflow/core/errors.h"
#include "cutflow/flatten/lift_degenerate_faces.h"
#include "cutflow/flatten/split_patches.h"
#include "cutflow/geometry/operators.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <map>
#include <sstream>
#include <unordered_map>
#include <unordered_set>

namespace cutflow {

namespace {

std::uint64_t edge_key(int a, int b) {
  return (static_cast<std::uint64_t>(std::min(a, b)) << 32) |
         static_cast<std::uint32_t>(std::max(a, b));
}

// #F·3×2 corner UVs of a mesh from per-vertex UVs.
Eigen::MatrixXd corners_of(const TriangleMesh& tm, const Eigen::MatrixX2d& uv) {
  Eigen::MatrixXd c(3 * tm.num_faces(), 2);
  for (int f = 0; f < tm.num_faces(); ++f)
    for (int k = 0; k < 3; ++k) c.row(3 * f + k) = uv.row(tm.F(f, k));
  return c;
}

// Whether a map's boundary loop is a simple polygon (polygon_is_simple).
bool boundary_is_simple(const Eigen::MatrixX2d& uv, const std::vector<int>& boundary) {
  Eigen::MatrixX2d polygon(static_cast<Eigen::Index>(boundary.size()), 2);
  for (size_t i = 0; i < boundary.size(); ++i)
    polygon.row(static_cast<Eigen::Index>(i)) = uv.row(boundary[i]);
  return polygon_is_simple(polygon);
}

// The largest relative difference between a boundary edge's flat and 3D lengths (a seam's two
// sides are sewn together, so they must keep their length).
double boundary_length_error_of(const Chart& c) {
  const size_t nb = c.boundary.size();
  double worst = 0;
  for (size_t i = 0; i < nb; ++i) {
    const int u = c.boundary[i], w = c.boundary[(i + 1) % nb];
    const double l = (c.disk.V.row(u) - c.disk.V.row(w)).norm();
    if (l > 0) worst = std::max(worst, std::abs((c.uv.row(w) - c.uv.row(u)).norm() - l) / l);
  }
  return worst;
}

// log(area enclosed by the flat boundary loop (shoelace) / the chart's 3D area); 0 when either
// is not positive.
double boundary_log_area_of(const Chart& c) {
  const size_t nb = c.boundary.size();
  double enclosed = 0;
  for (size_t i = 0; i < nb; ++i) {
    const Eigen::RowVector2d a = c.uv.row(c.boundary[i]), b = c.uv.row(c.boundary[(i + 1) % nb]);
    enclosed += 0.5 * (a.x() * b.y() - a.y() * b.x());
  }
  return enclosed > 0 && c.metrics.area_3d > 0 ? std::log(enclosed / c.metrics.area_3d) : 0.0;
}

}  // namespace

bool prefer_alternative_map(const Chart& chart, const Eigen::MatrixX2d& uv,
                            DistortionMetrics* metrics) {
  if (uv.rows() != chart.disk.num_vertices() || !uv.allFinite()) return false;
  const DistortionMetrics m = distortion_metrics(chart.disk, corners_of(chart.disk, uv));
  if (metrics) *metrics = m;
  if (m.flipped_triangles > 0) return false;
  if (!boundary_is_simple(uv, chart.boundary)) return false;
  // Its seams must still match their partners about as well as the own map's: the boundary's
  // flat edge lengths off their 3D lengths by at most 2% on average (Σ|l_uv − l_3D| / Σ l_3D),
  // or no more than the own map's. Not per edge: a carried map moves the boundary vertices by
  // up to the closest-point error, which on the short edges next to cut vertices is a large
  // fraction of their length (truck.obj: a 40-face chart at 0.30 own, 0.053 carried).
  if (!chart.isometric) {
    auto off = [&](const Eigen::MatrixX2d& map) {
      double err = 0, len = 0;
      const size_t nb = chart.boundary.size();
      for (size_t i = 0; i < nb; ++i) {
        const int u = chart.boundary[i], w = chart.boundary[(i + 1) % nb];
        const double l = (chart.disk.V.row(u) - chart.disk.V.row(w)).norm();
        err += std::abs((map.row(u) - map.row(w)).norm() - l);
        len += l;
      }
      return len > 0 ? err / len : 0.0;
    };
    if (off(uv) > std::max(0.02, off(chart.uv))) return false;
  }
  const bool own_injective = chart.flipped_triangles == 0 && chart.boundary_simple;
  return !own_injective ||
         m.area_distortion_mean_abs_log < chart.metrics.area_distortion_mean_abs_log;
}

std::string Chart::method_name() const {
  if (carried) return "carried";
  if (!glued_from.empty()) return "isometric_glued";
  if (isometric) {
    switch (method) {
      case FlattenMethod::Tutte:
        return "isometric_from_tutte";
      case FlattenMethod::TutteCircle:
        return "isometric_from_tutte_circle";
      default:
        return "isometric";
    }
  }
  switch (method) {
    case FlattenMethod::Tutte:
      return "tutte";
    case FlattenMethod::TutteCircle:
      return "tutte_circle";
    default:
      return split_depth > 0 ? "split" : "conformal";
  }
}

bool Chart::as_predicted() const {
  if (flipped_triangles > 0 || !boundary_simple) return false;
  if (!glued_from.empty()) return true;  // held to the glue bound, not to a prediction
  // A fallback map is never as the flow predicted, even when its numbers happen to be close:
  // it threw the true-scale boundary away, so it is always named in the warning.
  if (method == FlattenMethod::Tutte || method == FlattenMethod::TutteCircle) return false;
  // Its seams would not match their partners (an isometric map trades them by design; a carried
  // one was held to 2% on average by prefer_alternative_map()).
  if (!isometric && !carried && boundary_length_error > 0.02) return false;
  const double expected = expected_mean_abs_log_area();
  return !(expected == expected) ||  // NaN: no prediction
         metrics.area_distortion_mean_abs_log <= 1.1 * expected + 0.005;
}

double Chart::expected_mean_abs_log_area() const {
  const double p = predicted_mean_abs_log_area;
  if (!(p == p)) return p;  // NaN: no prediction
  const double d = discrete_mean_abs_log_area;
  const double with_discrete = d == d ? std::max(p, d) : p;
  if (max_angle_change > 0.05) return with_discrete;
  return std::max(with_discrete, std::abs(boundary_log_area));
}

std::string flatten_warning(const FlattenResult& result) {
  std::ostringstream os;
  int bad = 0;
  for (size_t c = 0; c < result.charts.size(); ++c) {
    const Chart& ch = result.charts[c];
    if (ch.as_predicted()) continue;
    os << (bad++ ? "; " : "") << "chart " << c << " (" << ch.method_name() << ", "
       << ch.disk.num_faces() << " faces";
    if (ch.flipped_triangles > 0) os << ", " << ch.flipped_triangles << " flipped";
    if (!ch.boundary_simple) os << ", boundary overlaps";
    char buf[96];
    if (!ch.isometric && ch.boundary_length_error > 0.02) {
      std::snprintf(buf, sizeof buf, ", a seam edge %.0f%% off its 3D length",
                    100 * ch.boundary_length_error);
      os << buf;
    }
    std::snprintf(buf, sizeof buf, ", mean |log area| %.3g vs expected %.3g)",
                  ch.metrics.area_distortion_mean_abs_log, ch.expected_mean_abs_log_area());
    os << buf;
  }
  std::string out;
  if (bad > 0)
    out = std::to_string(bad) + " of " + std::to_string(result.charts.size()) +
          " charts not flattened as the flow predicted: " + os.str();
  if (result.unsafe_uv_faces_left > 0)
    out += (out.empty() ? "" : "; ") + std::to_string(result.unsafe_uv_faces_left) +
           " near-degenerate faces keep a UV area that a reader's rounding can make <= 0";
  return out;
}

std::string skipped_patches_warning(const FlattenResult& result) {
  if (result.skipped_patches == 0) return "";
  std::string named;
  int listed = 0;
  constexpr int kListed = 5;  // a 400k-face scan may skip many; the report lists them all
  for (const std::string& line : result.report)
    if (line.find(") skipped: ") != std::string::npos && listed++ < kListed)
      named += (named.empty() ? "" : "; ") + line;
  if (listed > kListed) named += "; ...";
  return std::to_string(result.skipped_patches) +
         " patches not flattened (their faces have no UVs in cut_mesh.obj): " + named;
}

FlattenResult flatten_cut(const CutMesh& cut, const FlattenOptions& options,
                          const Eigen::VectorXd& flow_u) {
  CUTFLOW_CHECK(flow_u.size() == 0 || flow_u.size() == cut.tm.num_vertices(),
                "flatten_cut: flow_u has " + std::to_string(flow_u.size()) + " entries for " +
                    std::to_string(cut.tm.num_vertices()) + " cut-mesh vertices");
  const auto t0 = std::chrono::steady_clock::now();
  FlattenResult res;
  std::unordered_set<std::uint64_t>
      extra_edges;  // cut_to_disk() and split edges (cut-mesh vertices)
  const int nf = cut.tm.num_faces();
  res.face_chart.assign(nf, -1);
  res.corner_uv = Eigen::MatrixXd::Zero(3 * nf, 2);
  res.cut_length = cut_length(cut);

  // Stage 1: patches (reads the cut's faces and sides; writes one mesh per patch).
  const std::vector<Patch> patches = split_patches(cut);
  for (size_t p = 0; p < patches.size(); ++p) {
    const Patch& patch = patches[p];
    if (patch.tm.num_faces() < options.min_patch_faces) {
      ++res.skipped_patches;
      res.report.push_back("patch " + std::to_string(p) + " (side " + std::to_string(patch.side) +
                           ", " + std::to_string(patch.tm.num_faces()) +
                           " faces) skipped: too small");
      continue;
    }
    // A patch that cannot be cut to a disk or flattened (a degenerate sliver component) is
    // skipped and reported, so one bad patch never costs the user the rest of the pattern.
    try {
      Chart chart;  // the whole patch's disk; its parts become the charts
      chart.side = patch.side;
      // Stage 2: disk topology (reads the patch; writes the disk and its vertex map).
      const auto t_disk = std::chrono::steady_clock::now();
      chart.topology = cut_to_disk(patch.tm, options.disk);
      const auto t_chart = std::chrono::steady_clock::now();
      res.disk_seconds += std::chrono::duration<double>(t_chart - t_disk).count();
      chart.disk = std::move(chart.topology.disk);
      chart.topology.disk = TriangleMesh{};  // the chart keeps the one copy
      if (!chart.topology.was_disk) {
        std::ostringstream os;
        os << "patch " << p << " (side " << patch.side
           << ", χ = " << chart.topology.euler_characteristic_before << ", "
           << chart.topology.boundary_loops_before << " boundary loops, genus "
           << chart.topology.genus_before << ") cut to a disk along "
           << chart.topology.cut_edges.size() << " edges, length "
           << chart.topology.extra_cut_length;
        res.report.push_back(os.str());
      }
      // Stage 3: flattening (reads the disk; writes one chart per part: UVs, boundary loop,
      // flips, method). A disk whose conformal map overlaps itself is split into parts.
      SplitFlattenResult parts;
      if (options.split_charts) {
        SplitFlattenOptions so;
        so.flatten = options.flatten;
        so.max_depth = options.max_split_depth;
        parts = flatten_disk_split(chart.disk, so);
      } else {
        FlatPiece whole;
        whole.flat = flatten_disk(chart.disk, options.flatten);
        whole.disk = chart.disk;
        whole.vertex_to_input.resize(chart.disk.num_vertices());
        for (int i = 0; i < chart.disk.num_vertices(); ++i) whole.vertex_to_input[i] = i;
        whole.face_to_input.resize(chart.disk.num_faces());
        for (int f = 0; f < chart.disk.num_faces(); ++f) whole.face_to_input[f] = f;
        for (const std::string& w : whole.flat.warnings) parts.notes.push_back(w);
        parts.pieces.push_back(std::move(whole));
      }
      res.chart_seconds +=
          std::chrono::duration<double>(std::chrono::steady_clock::now() - t_chart).count();
      const int first = static_cast<int>(res.charts.size());
      for (const std::string& w : parts.notes)
        res.report.push_back(
            "patch " + std::to_string(p) + " (chart " + std::to_string(first) +
            (parts.pieces.size() > 1 ? "–" + std::to_string(first + parts.pieces.size() - 1) : "") +
            "): " + w);
      // Extra cut edges of this patch, as cut-mesh vertex pairs.
      for (const auto& e : chart.topology.cut_edges)
        extra_edges.insert(edge_key(patch.vertex_to_cut[e[0]], patch.vertex_to_cut[e[1]]));
      for (const auto& e : parts.split_edges) {
        const int a = patch.vertex_to_cut[chart.topology.vertex_to_patch[e[0]]];
        const int b = patch.vertex_to_cut[chart.topology.vertex_to_patch[e[1]]];
        extra_edges.insert(edge_key(a, b));
      }
      if (parts.pieces.size() > 1) ++res.split_patches;
      res.split_length += parts.split_length;
      // Stage 3c splits a chart at most this deep for its carried map.
      constexpr int kMaxCarrySplits = 3;
      res.extra_cut_length += chart.topology.extra_cut_length + parts.split_length;
      // Pieces are taken in turn; a piece split because of its carried map (stage 3c) puts its
      // parts at the end. carry_splits: such splits above each piece.
      std::vector<int> carry_splits(parts.pieces.size(), 0);
      bool split_patch = parts.pieces.size() > 1;
      for (size_t k = 0; k < parts.pieces.size(); ++k) {
        FlatPiece piece = std::move(parts.pieces[k]);
        const size_t report_lines = res.report.size();
        Chart c;
        c.side = patch.side;
        c.patch = static_cast<int>(p);
        c.topology = chart.topology;
        c.disk = std::move(piece.disk);
        c.vertex_to_cut.resize(piece.vertex_to_input.size());
        for (size_t i = 0; i < c.vertex_to_cut.size(); ++i)
          c.vertex_to_cut[i] =
              patch.vertex_to_cut[chart.topology.vertex_to_patch[piece.vertex_to_input[i]]];
        c.face_to_cut.resize(piece.face_to_input.size());
        for (size_t f = 0; f < c.face_to_cut.size(); ++f)
          c.face_to_cut[f] =
              patch.face_to_cut[piece.face_to_input[f]];  // cut_to_disk keeps face indices
        FlattenDiskResult& flat = piece.flat;
        c.uv = std::move(flat.uv);
        c.boundary = std::move(flat.boundary);
        c.method = flat.method;
        c.split_depth = piece.depth;
        c.boundary_simple = flat.boundary_simple;
        c.flipped_triangles = flat.flipped_triangles;
        c.closure_error = flat.closure_error;
        c.harmonic_flipped_triangles = flat.harmonic_flipped_triangles;
        c.harmonic_boundary_simple = flat.harmonic_boundary_simple;
        res.harmonic_flipped_triangles += flat.harmonic_flipped_triangles;
        res.self_overlapping_boundaries += !flat.harmonic_boundary_simple;
        if (flat.method != FlattenMethod::Harmonic) ++res.fallbacks;
        c.metrics = distortion_metrics(c.disk, corners_of(c.disk, c.uv));
        c.max_angle_change = flat.max_angle_change;
        c.discrete_conformal = flat.discrete_conformal;
        c.discrete_mean_abs_log_area = flat.discrete_mean_abs_log_area;
        c.discrete_conformal_flips = flat.discrete_conformal_flips;
        c.untangled_triangles = flat.untangled_triangles;
        c.untangled_vertices = flat.untangled_vertices;
        if (!flat.discrete_conformal_note.empty())
          res.report.push_back("chart " + std::to_string(res.charts.size()) + ": " +
                               flat.discrete_conformal_note +
                               "; the harmonic map of the conformal boundary instead");
        const size_t nb = c.boundary.size();
        c.boundary_log_area = boundary_log_area_of(c);
        c.boundary_length_error = boundary_length_error_of(c);
        for (size_t i = 0; i < nb; ++i) {
          const int u = c.boundary[i], w = c.boundary[(i + 1) % nb];
          const double l = (c.disk.V.row(u) - c.disk.V.row(w)).norm();
          c.boundary_length += l;
          if (extra_edges.count(edge_key(c.vertex_to_cut[u], c.vertex_to_cut[w])))
            c.extra_cut_length += 0.5 * l;
        }
        c.conformal_metrics = c.metrics;
        if (options.map == FlattenMap::Isometric) {
          // Stage 3b: the isometric map from the injective one (reads the chart's disk, UVs and
          // boundary loop; writes its UVs, metrics and flags).
          const auto t_iso = std::chrono::steady_clock::now();
          IsometricMapResult iso = isometric_map(c.disk, c.uv, c.boundary, options.isometric);
          const double dt =
              std::chrono::duration<double>(std::chrono::steady_clock::now() - t_iso).count();
          res.isometric_seconds += dt;
          res.chart_seconds += dt;
          if (iso.started) {
            c.isometric = true;
            c.uv = std::move(iso.uv);
            c.isometric_iterations = iso.iterations;
            c.isometric_note = iso.note;
            c.metrics = distortion_metrics(c.disk, corners_of(c.disk, c.uv));
            c.flipped_triangles = c.metrics.flipped_triangles;
            c.boundary_simple = boundary_is_simple(c.uv, c.boundary);
            c.boundary_length_error = boundary_length_error_of(c);
          }
          if (!iso.note.empty())
            res.report.push_back("chart " + std::to_string(res.charts.size()) +
                                 " isometric map: " + iso.note);
        }
        if (options.alternative_map) {
          // Stage 3c: the alternative map, kept when injective and less distorted.
          const Eigen::MatrixX2d alt = options.alternative_map(c);
          DistortionMetrics m;
          if (alt.rows() > 0) ++res.alternative_maps_tried;
          if (alt.rows() > 0 && prefer_alternative_map(c, alt, &m)) {
            ++res.alternative_maps_taken;
            if (c.method != FlattenMethod::Harmonic) --res.fallbacks;  // no longer the fallback
            c.method = FlattenMethod::Harmonic;
            c.carried = true;
            c.uv = alt;
            c.metrics = m;
            c.flipped_triangles = 0;
            c.boundary_simple = true;
            c.boundary_log_area = boundary_log_area_of(c);
            c.boundary_length_error = boundary_length_error_of(c);
          } else if (alt.rows() == c.disk.num_vertices() && alt.allFinite() &&
                     carry_splits[k] < kMaxCarrySplits &&
                     c.metrics.area_distortion_mean_abs_log >
                         2 * m.area_distortion_mean_abs_log + 0.05) {
            // Refused, though far less distorted than the own map: the carried map fails only
            // where the input chart runs past the flow surface's chart (a thin tongue along
            // sliver faces). Split the chart where the carried map flips or overlaps; each part
            // is flattened and offered its carried map again. spider.obj, --remesh auto: a chart
            // at 0.636 on its own map, 0.054 carried but with flips at the tongues.
            FlattenDiskResult failed;
            failed.uv = alt;
            failed.boundary = c.boundary;
            failed.boundary_simple = boundary_is_simple(alt, c.boundary);
            failed.flipped_triangles = m.flipped_triangles;
            SplitFlattenOptions so;
            so.flatten = options.flatten;
            so.max_depth = options.max_split_depth;
            SplitFlattenResult more;
            if (failed.flipped_triangles > 0 || !failed.boundary_simple)
              more = flatten_disk_split_along(c.disk, split_path(c.disk, failed), so);
            if (!more.pieces.empty()) {
              res.report.resize(report_lines);  // this chart is replaced by its parts
              for (const auto& e : more.split_edges)
                extra_edges.insert(edge_key(c.vertex_to_cut[e[0]], c.vertex_to_cut[e[1]]));
              res.split_length += more.split_length;
              res.extra_cut_length += more.split_length;
              res.harmonic_flipped_triangles -= flat.harmonic_flipped_triangles;
              res.self_overlapping_boundaries -= !flat.harmonic_boundary_simple;
              if (flat.method != FlattenMethod::Harmonic) --res.fallbacks;
              --res.alternative_maps_tried;  // tried again on the parts
              if (!split_patch) ++res.split_patches;
              split_patch = true;
              char buf[200];
              std::snprintf(buf, sizeof buf,
                            "patch %zu: a %d-face chart (mean |log area| %.3g; carried %.3g with "
                            "%d flips) split where its carried map fails, along %zu edges, "
                            "length %.4g, into %zu parts",
                            p, c.disk.num_faces(), c.metrics.area_distortion_mean_abs_log,
                            m.area_distortion_mean_abs_log, m.flipped_triangles,
                            more.split_edges.size(), more.split_length, more.pieces.size());
              res.report.push_back(buf);
              for (const std::string& w : more.notes)
                res.report.push_back("patch " + std::to_string(p) + ": " + w);
              for (FlatPiece& q : more.pieces) {
                for (int& v : q.vertex_to_input) v = piece.vertex_to_input[v];
                for (int& f : q.face_to_input) f = piece.face_to_input[f];
                q.depth += piece.depth;
                parts.pieces.push_back(std::move(q));
                carry_splits.push_back(carry_splits[k] + 1);
              }
              continue;
            }
          }
        }
        if (flow_u.size() == cut.tm.num_vertices()) {
          const Eigen::VectorXd A = face_areas(c.disk);
          double num = 0, den = 0;
          for (int f = 0; f < c.disk.num_faces(); ++f) {
            double m = 0;
            for (int k = 0; k < 3; ++k)
              m += std::abs(2 * flow_u[c.vertex_to_cut[c.disk.F(f, k)]]) / 3;
            num += A[f] * m;
            den += A[f];
          }
          c.predicted_mean_abs_log_area = den > 0 ? num / den : 0.0;
        }
        res.charts.push_back(std::move(c));
      }
    } catch (const Error& e) {
      ++res.skipped_patches;
      res.report.push_back("patch " + std::to_string(p) + " (side " + std::to_string(patch.side) +
                           ", " + std::to_string(patch.tm.num_faces()) +
                           " faces) skipped: " + e.what());
    }
  }

  // Stage 3d: glue charts back together along their seams under a bound on the pattern's
  // symmetric Dirichlet energy (reads and replaces the charts).
  if (options.glue && options.map == FlattenMap::Isometric && res.charts.size() > 1) {
    const auto t_glue = std::chrono::steady_clock::now();
    const size_t before = res.charts.size();
    res.glue = glue_charts(res.charts, options.glue_options, [&](int a, int b) {
      return extra_edges.count(edge_key(a, b)) > 0;
    });
    res.glue_seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t_glue).count();
    res.chart_seconds += res.glue_seconds;
    char buf[224];
    std::snprintf(buf, sizeof buf,
                  "glue: %zu charts into %zu (%d glues, %d zips, %d unions flattened): seams %.4g "
                  "shorter, pattern symmetric Dirichlet %.4f -> %.4f (bound %.4g)",
                  before, res.charts.size(), res.glue.glues, res.glue.zips, res.glue.trials,
                  res.glue.glued_length, res.glue.symmetric_dirichlet_before,
                  res.glue.symmetric_dirichlet_after, options.glue_options.max_symmetric_dirichlet);
    res.report.push_back(buf);
    for (const GlueStep& st : res.glue.steps) {
      std::ostringstream os;
      os << (st.charts_b.empty() ? "zip: chart" : "glue: charts");
      for (size_t i = 0; i < st.charts_a.size(); ++i) os << (i ? "+" : " ") << st.charts_a[i];
      if (!st.charts_b.empty()) {
        os << " with";
        for (size_t i = 0; i < st.charts_b.size(); ++i) os << (i ? "+" : " ") << st.charts_b[i];
      }
      std::snprintf(buf, sizeof buf,
                    " along %d edges, length %.4g; pattern symmetric Dirichlet %.4f, mean |log "
                    "area| %.4f",
                    st.edges, st.length, st.symmetric_dirichlet, st.mean_abs_log_area);
      os << buf << " (chart ids before gluing)";
      res.report.push_back(os.str());
    }
  }

  // Seams: a seam is the shared boundary of two charts (or of one chart with itself, along an
  // extra cut); its sides are their flat boundary edges over the same cut-mesh edges. Reads
  // chart UVs. Per seam |L₁ − L₂| / L₃D, L the summed lengths of its edges.
  {
    struct Side {
      int chart;
      double flat, length;  // flat and 3D length of the first side's edge
    };
    std::unordered_map<std::uint64_t, Side> first;
    std::map<std::pair<int, int>, std::array<double, 3>> seams;  // (chart, chart) → L₁, L₂, L₃D
    for (size_t ci = 0; ci < res.charts.size(); ++ci) {
      const Chart& c = res.charts[ci];
      const size_t nb = c.boundary.size();
      for (size_t i = 0; i < nb; ++i) {
        const int u = c.boundary[i], w = c.boundary[(i + 1) % nb];
        const double l2 = (c.uv.row(u) - c.uv.row(w)).norm();
        const double l3 = (c.disk.V.row(u) - c.disk.V.row(w)).norm();
        const auto [it, fresh] = first.emplace(edge_key(c.vertex_to_cut[u], c.vertex_to_cut[w]),
                                               Side{static_cast<int>(ci), l2, l3});
        if (fresh || it->second.chart < 0) continue;
        const int a = it->second.chart,
                  b = static_cast<int>(ci);  // a ≤ b: charts are visited in order
        std::array<double, 3>& s3 = seams[{a, b}];
        s3[0] += it->second.flat;
        s3[1] += l2;
        s3[2] += it->second.length;
        it->second.chart = -1;  // both sides seen
      }
    }
    double weighted = 0, weights = 0;
    for (const auto& [pair, s3] : seams) {
      if (!(s3[2] > 0)) continue;
      const double m = std::abs(s3[0] - s3[1]) / s3[2];
      res.seam_mismatch_max = std::max(res.seam_mismatch_max, m);
      weighted += s3[2] * m;
      weights += s3[2];
    }
    res.seam_mismatch_mean = weights > 0 ? weighted / weights : 0.0;
  }

  // Stage 4: layout (reads chart UVs; writes laid-out chart UVs, rigid motions only).
  std::vector<Eigen::MatrixX2d> points;
  for (const Chart& c : res.charts) points.push_back(c.uv);
  const LayoutResult layout = layout_charts(points, options.layout);
  res.sheet_size = layout.sheet_size;
  std::vector<int> used_faces;
  for (size_t c = 0; c < res.charts.size(); ++c) {
    Chart& chart = res.charts[c];
    chart.uv = apply_layout(layout, static_cast<int>(c), chart.uv);
    // In the coordinates written out: the layout's rotation and offset round them too.
    const LiftResult lift = lift_degenerate_faces(chart.disk, chart.boundary, chart.uv);
    res.unsafe_uv_faces += lift.unsafe_before;
    res.unsafe_uv_faces_left += lift.left;
    for (int f = 0; f < chart.disk.num_faces(); ++f) {
      const int cf = chart.face_to_cut[f];
      res.face_chart[cf] = static_cast<int>(c);
      used_faces.push_back(cf);
      for (int k = 0; k < 3; ++k) res.corner_uv.row(3 * cf + k) = chart.uv.row(chart.disk.F(f, k));
    }
  }

  // Stage 5: metrics over every flattened face (reads cut-mesh positions and corner UVs).
  TriangleMesh flat_faces;
  flat_faces.V = cut.tm.V;
  flat_faces.F.resize(static_cast<Eigen::Index>(used_faces.size()), 3);
  Eigen::MatrixXd uv(3 * used_faces.size(), 2);
  for (size_t i = 0; i < used_faces.size(); ++i) {
    flat_faces.F.row(static_cast<Eigen::Index>(i)) = cut.tm.F.row(used_faces[i]);
    for (int k = 0; k < 3; ++k)
      uv.row(static_cast<Eigen::Index>(3 * i + k)) = res.corner_uv.row(3 * used_faces[i] + k);
  }
  res.metrics = distortion_metrics(flat_faces, uv);
  res.metrics.seam_length = res.cut_length + res.extra_cut_length - res.glue.glued_length;
  if (res.split_patches > 0)
    res.report.push_back(
        std::to_string(res.split_patches) + " patches split into several charts (split paths " +
        std::to_string(res.split_length) + " long) where their conformal map overlapped itself");
  if (res.fallbacks > 0)
    res.report.push_back(
        std::to_string(res.fallbacks) + " of " + std::to_string(res.charts.size()) +
        " charts replaced by a Tutte fallback (harmonic maps flipped " +
        std::to_string(res.harmonic_flipped_triangles) + " triangles; " +
        std::to_string(res.self_overlapping_boundaries) + " self-intersecting boundaries)");
  if (res.unsafe_uv_faces > 0)
    res.report.push_back(std::to_string(res.unsafe_uv_faces) +
                         " near-degenerate faces given a UV area rounding cannot flip (" +
                         std::to_string(res.unsafe_uv_faces_left) + " could not be)");
  if (res.metrics.flipped_triangles > 0)
    res.report.push_back(std::to_string(res.metrics.flipped_triangles) +
                         " flipped triangles in the pattern");
  if (!res.corner_uv.allFinite()) throw SolverError("flatten_cut: non-finite UV");
  res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return res;
}

}  // namespace cutflow
