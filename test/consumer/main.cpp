// A project outside cutflow's tree: cuts, flattens and writes a real mesh through the installed
// package's one-call API (find_package(cutflow), <cutflow/cutflow.h>).
#include <cutflow/cutflow.h>
#include <cstdio>

int main(int argc, char** argv) {
  if (argc != 3) return std::fprintf(stderr, "usage: consumer MESH OUTDIR\n"), 2;
  cutflow::Options opt;
  opt.max_iterations = 3;
  cutflow::Result r = cutflow::cut_file(argv[1], opt);
  cutflow::write_outputs(r, argv[2]);
  const cutflow::Mesh cut = cutflow::to_surface_mesh(r);  // CGAL, with v:phi, f:chart, h:uv, ...
  std::printf("%s: %zu charts, %zu faces, report %zu bytes\n", r.status.c_str(),
              r.flattening->charts.size(), cut.number_of_faces(), cutflow::report_json(r).size());
  return r.status == "ok" || r.status == "warning" ? 0 : 1;
}
