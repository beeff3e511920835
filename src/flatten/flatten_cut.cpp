#include "cutflow/flatten/flatten_cut.h"

#include "cutflow/core/errors.h"
#include "cutflow/flatten/split_patches.h"

#include <sstream>

namespace cutflow {

namespace {

// #F·3×2 corner UVs of a mesh from per-vertex UVs.
Eigen::MatrixXd corners_of(const TriangleMesh& tm, const Eigen::MatrixX2d& uv) {
  Eigen::MatrixXd c(3 * tm.num_faces(), 2);
  for (int f = 0; f < tm.num_faces(); ++f)
    for (int k = 0; k < 3; ++k) c.row(3 * f + k) = uv.row(tm.F(f, k));
  return c;
}

}  // namespace

FlattenResult flatten_cut(const CutMesh& cut, const FlattenOptions& options) {
  FlattenResult res;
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
                           ", " + std::to_string(patch.tm.num_faces()) + " faces) skipped: too small");
      continue;
    }
    // A patch that cannot be cut to a disk or flattened (a degenerate sliver component) is
    // skipped and reported, so one bad patch never costs the user the rest of the pattern.
    try {
      Chart chart;
      chart.side = patch.side;
      // Stage 2: disk topology (reads the patch; writes the disk and its vertex map).
      chart.topology = cut_to_disk(patch.tm, options.disk);
      chart.disk = std::move(chart.topology.disk);
      chart.topology.disk = TriangleMesh{};  // the chart keeps the one copy
      if (!chart.topology.was_disk) {
        std::ostringstream os;
        os << "patch " << p << " (side " << patch.side << ", χ = " << chart.topology.euler_characteristic_before
           << ", " << chart.topology.boundary_loops_before << " boundary loops, genus "
           << chart.topology.genus_before << ") cut to a disk along " << chart.topology.cut_edges.size()
           << " edges, length " << chart.topology.extra_cut_length;
        res.report.push_back(os.str());
      }
      chart.vertex_to_cut.resize(chart.topology.vertex_to_patch.size());
      for (size_t i = 0; i < chart.vertex_to_cut.size(); ++i)
        chart.vertex_to_cut[i] = patch.vertex_to_cut[chart.topology.vertex_to_patch[i]];
      chart.face_to_cut = patch.face_to_cut;  // cut_to_disk keeps face indices
      // Stage 3: flattening (reads the disk; writes UVs, boundary loop, flips, fallback).
      FlattenDiskResult flat = flatten_disk(chart.disk, options.flatten);
      chart.uv = std::move(flat.uv);
      chart.boundary = std::move(flat.boundary);
      chart.method = flat.method;
      chart.flipped_triangles = flat.flipped_triangles;
      chart.closure_error = flat.closure_error;
      chart.harmonic_flipped_triangles = flat.harmonic_flipped_triangles;
      chart.harmonic_boundary_simple = flat.harmonic_boundary_simple;
      res.harmonic_flipped_triangles += flat.harmonic_flipped_triangles;
      res.self_overlapping_boundaries += !flat.harmonic_boundary_simple;
      if (flat.method != FlattenMethod::Harmonic) ++res.fallbacks;
      for (const std::string& w : flat.warnings)
        res.report.push_back("chart " + std::to_string(res.charts.size()) + ": " + w);
      chart.metrics = distortion_metrics(chart.disk, corners_of(chart.disk, chart.uv));
      res.extra_cut_length += chart.topology.extra_cut_length;
      res.charts.push_back(std::move(chart));
    } catch (const Error& e) {
      ++res.skipped_patches;
      res.report.push_back("patch " + std::to_string(p) + " (side " + std::to_string(patch.side) +
                           ", " + std::to_string(patch.tm.num_faces()) + " faces) skipped: " + e.what());
    }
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
    for (int k = 0; k < 3; ++k) uv.row(static_cast<Eigen::Index>(3 * i + k)) = res.corner_uv.row(3 * used_faces[i] + k);
  }
  res.metrics = distortion_metrics(flat_faces, uv);
  res.metrics.seam_length = res.cut_length + res.extra_cut_length;
  if (res.fallbacks > 0)
    res.report.push_back(std::to_string(res.fallbacks) + " of " + std::to_string(res.charts.size()) +
                         " charts replaced by a Tutte fallback (harmonic maps flipped " +
                         std::to_string(res.harmonic_flipped_triangles) + " triangles; " +
                         std::to_string(res.self_overlapping_boundaries) + " self-intersecting boundaries)");
  if (res.metrics.flipped_triangles > 0)
    res.report.push_back(std::to_string(res.metrics.flipped_triangles) + " flipped triangles in the pattern");
  if (!res.corner_uv.allFinite()) throw SolverError("flatten_cut: non-finite UV");
  return res;
}

}  // namespace cutflow
