// Loads a mesh, runs a few steps of the default two-region flow, and prints what it found, through
// the installed headers and library only.
#include <cutflow/flow/cut_flow.h>
#include <cutflow/flow/initialize.h>
#include <cutflow/mesh/load_mesh.h>
#include <cutflow/mesh/mesh_conversion.h>

#include <cstdio>
#include <exception>

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: consumer MESH\n");
    return 2;
  }
  try {
    const cutflow::TriangleMesh tm = cutflow::to_triangle_mesh(cutflow::load_mesh(argv[1]).mesh);
    cutflow::CutFlowOptions options;
    options.max_iterations = 3;
    cutflow::CutFlow flow(tm, cutflow::initial_level_set(tm, ""), options);
    int records = 0;
    double first = 0, last = 0;
    flow.run([&](const cutflow::IterationRecord& r) {
      (records++ == 0 ? first : last) = r.E_total;
    });
    std::printf("faces %d records %d E_total %.6g -> %.6g\n", tm.num_faces(), records, first, last);
    return records >= 2 && last <= first ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "consumer: %s\n", e.what());
    return 1;
  }
}
