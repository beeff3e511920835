// Example 01: the tennis ball of Fig. 1. A sphere is cut along a slightly perturbed equator and
// flowed at three length weights; weaker length penalties give longer seams and lower distortion.
// usage: 01_tennis_ball [OUTDIR]   (writes OUTDIR/tennis_alpha_<w>/cut.obj and cut_mesh.obj)

#include "cutflow/flow/cut_flow.h"
#include "cutflow/flow/write_outputs.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <utility>

using namespace cutflow;

// A unit icosphere (subdivided icosahedron projected to the sphere).
static TriangleMesh icosphere(int levels) {
  const double t = (1 + std::sqrt(5.0)) / 2;
  std::vector<Eigen::Vector3d> V = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0},
                                    {0, -1, t}, {0, 1, t}, {0, -1, -t}, {0, 1, -t},
                                    {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  std::vector<Eigen::Vector3i> F = {{0, 11, 5}, {0, 5, 1}, {0, 1, 7}, {0, 7, 10}, {0, 10, 11},
                                    {1, 5, 9}, {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                                    {3, 9, 4}, {3, 4, 2}, {3, 2, 6}, {3, 6, 8}, {3, 8, 9},
                                    {4, 9, 5}, {2, 4, 11}, {6, 2, 10}, {8, 6, 7}, {9, 8, 1}};
  for (auto& v : V) v.normalize();
  for (int l = 0; l < levels; ++l) {
    std::map<std::pair<int, int>, int> mid;
    auto midpoint = [&](int a, int b) {
      auto key = std::minmax(a, b);
      auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      V.push_back((V[a] + V[b]).normalized());
      return mid[key] = static_cast<int>(V.size()) - 1;
    };
    std::vector<Eigen::Vector3i> next;
    for (const auto& f : F) {
      const int a = midpoint(f[0], f[1]), b = midpoint(f[1], f[2]), c = midpoint(f[2], f[0]);
      next.insert(next.end(), {{f[0], a, c}, {f[1], b, a}, {f[2], c, b}, {a, b, c}});
    }
    F = next;
  }
  TriangleMesh tm;
  tm.V.resize(V.size(), 3);
  tm.F.resize(F.size(), 3);
  for (size_t i = 0; i < V.size(); ++i) tm.V.row(i) = V[i];
  for (size_t i = 0; i < F.size(); ++i) tm.F.row(i) = F[i];
  return tm;
}

int main(int argc, char** argv) {
  const std::filesystem::path out = argc > 1 ? argv[1] : "tennis_ball_out";
  const TriangleMesh sphere = icosphere(5);
  // The equator, tilted by a small saddle so the symmetric critical point is left.
  const Eigen::VectorXd phi = sphere.V.col(2).array() -
                              0.05 * (sphere.V.col(0).array().square() - sphere.V.col(1).array().square());
  for (double alpha : {2.0, 0.5, 0.2}) {
    CutFlowOptions options;
    options.length_weight = alpha;
    options.max_iterations = 150;
    CutFlow flow(sphere, phi, options);
    const StopReason stop = flow.run();
    const auto& first = flow.history().front();
    const auto& last = flow.history().back();
    std::printf("alpha %.2f: %s after %d iterations, E_D %.4f -> %.4f, cut length %.3f -> %.3f\n",
                alpha, to_string(stop).c_str(), last.iter, first.E_dirichlet, last.E_dirichlet,
                first.cut_length, last.cut_length);
    // Self-check: the flow must lower the total energy.
    if (!(last.E_total < first.E_total)) {
      std::fprintf(stderr, "error: E_total did not decrease\n");
      return 1;
    }
    char name[64];
    std::snprintf(name, sizeof name, "tennis_alpha_%.2f", alpha);
    std::filesystem::create_directories(out / name);
    const TriangleMesh positions = flow.cut_mesh_input_units();
    write_cut_polylines_obj((out / name / "cut.obj").string(), flow.cut(), positions);
    write_cut_mesh_obj((out / name / "cut_mesh.obj").string(), flow.cut(), positions);
  }
  return 0;
}
