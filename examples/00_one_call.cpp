// The one-call API: cut, flatten and write a mesh. usage: 00_one_call MESH OUTDIR
#include <cutflow/cutflow.h>
#include <cstdio>

int main(int argc, char** argv) {
  if (argc != 3) return std::fprintf(stderr, "usage: 00_one_call MESH OUTDIR\n"), 2;
  cutflow::Options opt;
  opt.init = "normals:8";
  opt.energy = "hencky";
  opt.max_iterations = 50;
  cutflow::Result r = cutflow::cut_file(argv[1], opt);
  cutflow::write_outputs(r, argv[2]);
  std::printf("%s: %zu charts, stop %s\n", r.status.c_str(), r.flattening->charts.size(),
              r.stop_reason.c_str());
  return r.status == "ok" || r.status == "warning" ? 0 : 1;
}
