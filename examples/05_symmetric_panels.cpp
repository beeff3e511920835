// Example 05: bilaterally symmetric panels for a chair (paper Fig. 2), at the defaults. The mirror
// plane is detected (`symmetry = "auto"`: principal planes refined by ICP on the AABB tree) and φ
// is kept symmetric through "mirror, closest point, interpolate" every step. The same run without
// the constraint is the reference. Prints the plane, the surface's mirror residual and each cut's
// (95th percentile distance of the mirrored cut to the cut, in mean edge lengths) and checks the
// issue's target: within 1 mean edge length with the constraint.
// At the defaults oak_chair (17% slivers) is remeshed first (--remesh auto), so its tessellation
// is no longer mirror-symmetric; the constraint does not need it to be (closest point, not a
// vertex map), and the cuts, carried back, are measured on the chair's own mesh (Result::surface).
// Measured with the remesher of 968556f (a loaded 2-core machine, 144 s): the cut mirror
// residual 5.18 edges without the constraint, 0.41 with it.
// usage: 05_symmetric_panels MESH [OUTDIR]   (e.g. ../shared/meshes/oak_chair.obj; default OUTDIR
// panels_out)

#include "example_args.h"
#include "two_runs.h"

#include <cutflow/cutflow.h>
#include <cutflow/flow/symmetry.h>
#include <cutflow/geometry/operators.h>

#include <cstdio>
#include <filesystem>
#include <string>

int main(int argc, char** argv) {
  const char* usage =
      "05_symmetric_panels MESH [OUTDIR]   (e.g. ../shared/meshes/oak_chair.obj; default OUTDIR "
      "panels_out)";
  check_example_args(argc, argv, 2, usage);
  if (argc < 2) {
    std::fprintf(stderr, "05_symmetric_panels: missing MESH\nusage: %s\n", usage);
    return 2;
  }
  const std::string mesh = argv[1];
  const std::filesystem::path out = argc > 2 ? argv[2] : "panels_out";
  return run_example([&] {
    cutflow::Options opt;  // the defaults: normals:8, Hencky, the distortion target 0.1
    const TwoRuns runs = run_without_and_with(
        mesh, opt, [](cutflow::Options& o, const cutflow::Result&) { o.symmetry = "auto"; }, out,
        "plain", "symmetric");
    const cutflow::Result &plain = runs.reference, &sym = runs.controlled;
    // The plane the run used, and both cuts measured against it.
    const cutflow::SymmetryTransform t = cutflow::detect_reflection_plane(sym.surface);
    const double h = cutflow::mean_edge_length(sym.surface);
    const double r0 = cutflow::cut_residual(plain.cut_polylines, t, h);
    const double r1 = cutflow::cut_residual(sym.cut_polylines, t, h);
    std::printf("mirror plane %s, surface residual %.3f mean edge lengths\n", t.spec().c_str(),
                t.residual);
    std::printf(
        "without symmetry: cut %.4f, cut mirror residual %.2f edges, mean |log area| %.4f\n",
        plain.iterations.back().cut_length, r0, area_distortion(plain));
    std::printf(
        "with symmetry:    cut %.4f, cut mirror residual %.2f edges, mean |log area| %.4f\n",
        sym.iterations.back().cut_length, r1, area_distortion(sym));
    std::printf("report.json final.symmetry: %s\n", sym.symmetry_json.c_str());
    return report_check("target cut mirror residual <= 1 edge", r1 <= 1.0);
  });
}
