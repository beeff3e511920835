// Example 09: a cooling channel (paper Sec. 7.4, Fig. 18, thermal element design). On an open
// hemisphere the Yamabe source is a painted density (--density FILE), 10x heavier on one half
// (split by a plane through the axis, so both halves are alike); the space-filling cut, read as
// a heat pipe, runs denser where more heat is to be carried away.
// Prints the cut's length per unit area on each half and checks the target: the heavy
// half has at least twice the light half's. Exit 1 when it is missed.
// usage: 09_cooling_channel [MESH [OUTDIR]]   (default ../shared/meshes/hemisphere.obj, OUTDIR
// cooling_out; writes OUTDIR/density.txt and the run's outputs: report.html, cut.obj, ...)

#include "example_args.h"

#include <cutflow/cutflow.h>
#include <cutflow/flow/density.h>
#include <cutflow/geometry/triangle_mesh.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

int main(int argc, char** argv) {
  const char* usage =
      "09_cooling_channel [MESH [OUTDIR]]   (default ../shared/meshes/hemisphere.obj, "
      "OUTDIR cooling_out)";
  check_example_args(argc, argv, 2, usage);
  const std::string mesh = argc > 1 ? argv[1] : "../shared/meshes/hemisphere.obj";
  const std::filesystem::path out = argc > 2 ? argv[2] : "cooling_out";
  try {
    std::filesystem::create_directories(out);
    // The surface as the flow sees it (loaded and repaired, no flow): the density file holds
    // one weight per vertex of it, in its order.
    cutflow::Options probe;
    probe.max_iterations = 0;
    probe.flatten = false;
    const cutflow::TriangleMesh tm = cutflow::cut_file(mesh, probe).surface;
    // The axis: from the centroid of the rim to the farthest vertex (the pole).
    const std::vector<char> rim = cutflow::boundary_vertex_flags(tm);
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    int count = 0;
    for (int v = 0; v < tm.num_vertices(); ++v)
      if (rim[v]) c += tm.V.row(v).transpose(), ++count;
    if (count == 0) throw std::runtime_error(mesh + ": no boundary (an open surface is needed)");
    c /= count;
    Eigen::Index pole = 0;
    (tm.V.rowwise() - c.transpose()).rowwise().squaredNorm().maxCoeff(&pole);
    const Eigen::Vector3d p = tm.V.row(pole).transpose(), axis = (p - c).normalized();
    const double height = (p - c).norm();
    // A plane through the axis splits the surface into two like halves; weight 10 on n·x > n·c.
    Eigen::Vector3d n = axis.cross(Eigen::Vector3d::UnitX());
    if (n.norm() < 0.1) n = axis.cross(Eigen::Vector3d::UnitY());
    n.normalize();
    const double offset = n.dot(c);
    const std::string weights = (out / "density.txt").string();
    {
      std::ofstream w(weights);
      for (int v = 0; v < tm.num_vertices(); ++v)
        w << (n.dot(tm.V.row(v).transpose()) > offset ? 10 : 1) << "\n";
      if (!w) throw std::runtime_error(weights + ": cannot write");
    }

    cutflow::Options o;
    char init[160];  // a small circle around the pole
    std::snprintf(init, sizeof init, "plane:%.9g,%.9g,%.9g,%.9g", axis.x(), axis.y(), axis.z(),
                  axis.dot(p) - 0.1 * height);
    o.init = init;
    o.density = weights;
    o.length_weight = 0.002;
    o.max_iterations = 300;
    o.flatten = false;
    cutflow::Result r = cutflow::cut_file(mesh, o);
    cutflow::write_outputs(r, out.string());
    const double heavy = cutflow::curve_length_per_area(r.surface, r.cut_polylines, n, offset);
    const double light = cutflow::curve_length_per_area(r.surface, r.cut_polylines, -n, -offset);
    std::printf(
        "cooling channel (--init %s --density %s --length 0.002 --iters 300 --no-flatten): "
        "%zu iterations, cut length %.3f; length per unit area: heavy half %.3f, light "
        "half %.3f, ratio %.2f\n",
        init, weights.c_str(), r.iterations.size() - 1, r.iterations.back().cut_length, heavy,
        light, light > 0 ? heavy / light : 0.0);
    const bool ok = heavy > 0 && heavy >= 2 * light;
    std::printf("heavy half >= 2x the light half's length per unit area: %s\n",
                ok ? "met" : "MISSED");
    return ok ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
}
