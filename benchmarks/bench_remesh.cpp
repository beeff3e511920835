// bench_remesh: the --remesh auto preprocessing alone (issue 21), without the flow. For each mesh:
// load with the flow's repairs, the auto decision (more than 1% slivers, aspect ratio > 20) and,
// when it remeshes (or with --force), remesh_adaptive at the defaults. One line per mesh: faces
// before / after, max aspect ratio and faces above 10 after, seconds.
//
//   bench_remesh [--force] [--out DIR] MESH...

#include "cutflow/mesh/adaptive_remesh.h"
#include "cutflow/mesh/load_mesh.h"
#include "cutflow/mesh/mesh_conversion.h"
#include "cutflow/mesh/mesh_quality.h"

#include <chrono>
#include <cstdio>
#include <exception>
#include <fstream>
#include <string>
#include <vector>

namespace {

void write_obj(const cutflow::TriangleMesh& tm, const std::string& path) {
  std::ofstream out(path);
  out.precision(17);
  for (Eigen::Index i = 0; i < tm.V.rows(); ++i)
    out << "v " << tm.V(i, 0) << ' ' << tm.V(i, 1) << ' ' << tm.V(i, 2) << '\n';
  for (Eigen::Index f = 0; f < tm.F.rows(); ++f)
    out << "f " << tm.F(f, 0) + 1 << ' ' << tm.F(f, 1) + 1 << ' ' << tm.F(f, 2) + 1 << '\n';
}

}  // namespace

int main(int argc, char** argv) {
  bool force = false;
  std::string out_dir;
  std::vector<std::string> paths;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--force")
      force = true;
    else if (a == "--out" && i + 1 < argc)
      out_dir = argv[++i];
    else
      paths.push_back(a);
  }
  if (paths.empty()) {
    std::fprintf(stderr, "usage: bench_remesh [--force] [--out DIR] MESH...\n");
    return 2;
  }
  std::printf("%-32s %8s %7s %8s %8s %9s %7s %8s %5s\n", "mesh", "faces", "sliver%", "remesh",
              "faces", "max_asp", ">10", "seconds", "limit");
  for (const std::string& path : paths) {
    try {
      const auto t0 = std::chrono::steady_clock::now();
      const cutflow::LoadResult loaded = cutflow::load_mesh(path);
      const double load_s =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      const cutflow::TriangleMesh tm = cutflow::to_triangle_mesh(loaded.mesh);
      const cutflow::MeshQualityReport q = cutflow::assess_mesh_quality(tm);
      const double fraction = q.faces > 0 ? static_cast<double>(q.slivers) / q.faces : 0;
      const bool remesh = force || fraction > 0.01;  // preprocess.cpp's auto rule
      const std::string name = path.substr(path.find_last_of('/') + 1);
      if (!remesh) {
        std::printf("%-32s %8ld %7.2f %8s  (load %.1f s)\n", name.c_str(), q.faces, 100 * fraction,
                    "no", load_s);
        continue;
      }
      const cutflow::AdaptiveRemeshResult r = cutflow::remesh_adaptive(loaded.mesh);
      std::printf("%-32s %8ld %7.2f %8s %8ld %9.3g %7ld %8.2f %5s\n", name.c_str(), q.faces,
                  100 * fraction, "yes", r.faces_after, r.max_aspect_after,
                  r.faces_above_max_aspect, r.seconds, r.face_limit_hit ? "HIT" : "-");
      std::fflush(stdout);
      if (!out_dir.empty())
        write_obj(cutflow::to_triangle_mesh(r.mesh), out_dir + "/" + name + ".remeshed.obj");
    } catch (const std::exception& e) {
      std::printf("%-32s error: %s\n", path.c_str(), e.what());
    }
  }
  return 0;
}
