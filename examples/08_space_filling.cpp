// Example 08: a space-filling curve (paper Sec. 7.4, Fig. 17). With --density uniform the Yamabe
// source K is replaced by a constant (total 4π), so the cut, started from a small circle at a low
// length weight, grows into a curve that spaces itself evenly over the surface instead of
// crowding where |K| is large. The same run with the curvature source is the reference.
// Prints the spacing of both curves (the distance from every vertex to the curve: mean and
// coefficient of variation). Evenly spaced parallel strands give cv = 1/sqrt(3) = 0.577 (the
// distance is uniform on [0, s/2]), so cv near 0.58 is as even as a curve gets. Issue 20's
// target was the uniform curve's cv at most 0.7x the curvature-driven one's: met at 0.696 vs
// 0.999 when it was written, but since the one flow (issue 18) the curvature-driven reference
// itself spaces better (cv 0.712) and the uniform curve reaches 0.594: the ratio (0.83) would
// need a cv near 0.5, more even than parallel strands, so it is printed for information. The
// regression guard (exit 1) is on the uniform curve itself: cv <= 0.7 (the value the issue
// accepted) and below the curvature-driven curve's. Measured on spot: 0.594 vs 0.712 at 400, 600
// and 800 iterations alike.
//
// usage: 08_space_filling [MESH [OUTDIR [ITERS]]]   (default examples/data/spot.obj, OUTDIR
// space_filling_out, ITERS 600; writes OUTDIR/curvature and OUTDIR/uniform: report.html, cut.obj)

#include "example_args.h"

#include <cutflow/cutflow.h>
#include <cutflow/flow/density.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

int main(int argc, char** argv) {
  const char* usage =
      "08_space_filling [MESH [OUTDIR [ITERS]]]   (default examples/data/spot.obj, "
      "OUTDIR space_filling_out, ITERS 600)";
  check_example_args(argc, argv, 3, usage);
  const std::string mesh = argc > 1 ? argv[1] : "examples/data/spot.obj";
  const std::filesystem::path out = argc > 2 ? argv[2] : "space_filling_out";
  const int iters = argc > 3 ? std::atoi(argv[3]) : 600;
  try {
    // The start: a small circle around the tip of the longest bounding-box axis (a plane 5% of
    // the extent inside the farthest vertex).
    cutflow::Options probe;
    probe.max_iterations = 0;
    probe.flatten = false;
    const cutflow::TriangleMesh tm = cutflow::cut_file(mesh, probe).surface;
    const Eigen::RowVector3d lo = tm.V.colwise().minCoeff(), hi = tm.V.colwise().maxCoeff();
    Eigen::Index axis = 0;
    (hi - lo).maxCoeff(&axis);
    char init[96];
    std::snprintf(init, sizeof init, "plane:%d,%d,%d,%.6g", axis == 0, axis == 1, axis == 2,
                  hi[axis] - 0.05 * (hi[axis] - lo[axis]));

    cutflow::Options o;
    o.init = init;
    o.length_weight = 0.002;
    o.min_edge_move = 0.5;  // no step moves the cut more than half the smallest edge
    o.max_iterations = iters;
    o.flatten = false;
    // A uniform triangulation first (edges about the mean edge length): the step bound above is
    // relative to the smallest edge, which on a graded mesh would stall the curve's growth.
    o.preprocessing.remesh = "1";
    o.output_on = "remeshed";  // the spacing is measured per vertex of the uniform triangulation
    double cv[2] = {0, 0};
    int k = 0;
    for (const char* density : {"curvature", "uniform"}) {
      o.density = density;
      cutflow::Result r = cutflow::cut_file(mesh, o);
      cutflow::write_outputs(r, (out / density).string());
      const cutflow::CurveSpacing s = cutflow::curve_spacing(r.surface, r.cut_polylines);
      std::printf(
          "--density %-9s (--remesh 1 --init %s --length 0.002 --min-edge-move 0.5 --iters %d): "
          "%zu iterations, curve length %.3f, distance to the curve: mean %.4f, max %.4f, "
          "cv %.3f\n",
          density, init, iters, r.iterations.size() - 1, s.curve_length, s.mean_distance,
          s.max_distance, s.cv);
      cv[k++] = s.cv;
    }
    const double ratio = cv[0] > 0 ? cv[1] / cv[0] : 1;
    std::printf(
        "issue 20's ratio: uniform cv %.3f vs curvature-driven %.3f, %.2fx (target 0.7x; evenly "
        "spaced strands give 0.577, %.2fx of this reference)\n",
        cv[1], cv[0], ratio, cv[0] > 0 ? 0.577 / cv[0] : 1.0);
    const bool ok = cv[1] <= 0.7 && cv[1] < cv[0];
    std::printf("regression guard: uniform cv <= 0.7 and below the curvature-driven cv: %s\n",
                ok ? "met" : "MISSED");
    return ok ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
}
