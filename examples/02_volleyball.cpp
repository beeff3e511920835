// Example 02: the volleyball of Fig. 13. A sphere starts from the classic 18-panel volleyball
// pattern (three parallel strips on each face of an inscribed cube) and flows, with several
// regions meeting at triple points, to a design with lower distortion and shorter seams.
// usage: 02_volleyball [OUTDIR]   (writes OUTDIR/initial and OUTDIR/final: cut.obj, pattern.svg)

#include "example_args.h"

#include "cutflow/cut/extract_multi_cut_mesh.h"
#include "cutflow/flatten/flatten_cut.h"
#include "cutflow/flatten/write_pattern.h"
#include "cutflow/flow/multi_region_flow.h"
#include "cutflow/flow/write_outputs.h"

#include <cmath>
#include <cstdio>
#include <filesystem>

using namespace cutflow;

TriangleMesh icosphere(int levels);  // examples/icosphere.cpp

// Panel of a point on the sphere: the cube face it projects to (axis a), split into three strips
// across the next axis. Opposite faces share a region id (regions need not be connected).
static int volleyball_panel(const Eigen::Vector3d& p) {
  int a = 0;
  p.cwiseAbs().maxCoeff(&a);
  const int b = (a + 1) % 3;
  const double s = p[b] / std::abs(p[a]);  // in [−1, 1] on the face
  const int strip = std::min(2, static_cast<int>((s + 1) / 2 * 3));
  return 3 * a + strip;
}

static void write_state(const std::filesystem::path& dir, const MultiRegionFlow& flow) {
  std::filesystem::create_directories(dir);
  const TriangleMesh positions = flow.cut_mesh_input_units();
  write_cut_segments_obj((dir / "cut.obj").string(), flow.cut().num_parent_vertices,
                         flow.cut().segments, positions);
  CutMesh cut = as_cut_mesh(flow.cut());
  cut.tm = positions;
  const FlattenResult flat = flatten_cut(cut);
  PatternSvgOptions svg;
  svg.mm_per_unit = 100;  // a ball of radius 10 cm
  write_pattern_svg((dir / "pattern.svg").string(), flat, svg);
  std::printf("  %zu panels, area distortion %.4f, quasi-conformal %.4f, flipped %d\n",
              flat.charts.size(), flat.metrics.area_distortion_mean_abs_log,
              flat.metrics.quasi_conformal_mean, flat.metrics.flipped_triangles);
}

int main(int argc, char** argv) {
  check_example_args(argc, argv, 1, "02_volleyball [OUTDIR]   (default volleyball_out)");
  const std::filesystem::path out = argc > 1 ? argv[1] : "volleyball_out";
  const TriangleMesh sphere = icosphere(5);
  std::vector<int> labels(sphere.num_vertices());
  for (int i = 0; i < sphere.num_vertices(); ++i) labels[i] = volleyball_panel(sphere.V.row(i));

  CutFlowOptions options;
  options.length_weight = 0.05;  // seams are long on a volleyball (ℓ/√A ≈ 10): a light penalty
  options.max_iterations = 60;
  MultiRegionFlow flow(sphere, level_set_from_labels(sphere, labels, 9), options);
  const auto& first = flow.evaluate();
  std::printf("initial: E_D %.4f, seam length %.3f, %d patches\n", first.E_dirichlet,
              first.cut_length, first.patches);
  write_state(out / "initial", flow);
  const double E0 = first.E_total, L0 = first.cut_length, D0 = first.E_dirichlet;
  flow.run();
  const auto& last = flow.history().back();
  std::printf("final after %d iterations: E_D %.4f, seam length %.3f, %d patches\n", last.iter,
              last.E_dirichlet, last.cut_length, last.patches);
  write_state(out / "final", flow);
  // Self-check: the design improves (lower total energy).
  if (!(last.E_total < E0)) {
    std::fprintf(stderr, "error: E_total did not decrease (%g -> %g)\n", E0, last.E_total);
    return 1;
  }
  std::printf("distortion %s (%.4f -> %.4f), seams %s (%.3f -> %.3f)\n",
              last.E_dirichlet < D0 ? "lower" : "higher", D0, last.E_dirichlet,
              last.cut_length < L0 ? "shorter" : "longer", L0, last.cut_length);
  return 0;
}
