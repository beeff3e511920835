#include "cutflow/flatten/discrete_conformal.h"

#include "conformal_newton.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <unordered_map>

namespace cutflow {

namespace {

std::uint64_t edge_key(int a, int b) {
  return (static_cast<std::uint64_t>(std::min(a, b)) << 32) |
         static_cast<std::uint32_t>(std::max(a, b));
}

// The mesh's triangles at one u: lengths ℓ̃ = ℓ e^{(u_i+u_j)/2}, their angles and cotangents.
struct State {
  conformal::Faces m;
  Eigen::VectorXd defect;
};

}  // namespace

DiscreteConformalResult discrete_conformal_map(const TriangleMesh& tm,
                                               const std::vector<char>& fixed,
                                               const Eigen::VectorXd& u0,
                                               const DiscreteConformalOptions& options) {
  DiscreteConformalResult r;
  const int n = tm.num_vertices(), nf = tm.num_faces();
  r.u = u0;
  std::vector<std::array<double, 3>> l0(nf);
  State s;
  s.m.fv.resize(nf);
  for (int f = 0; f < nf; ++f)
    for (int k = 0; k < 3; ++k) {
      s.m.fv[f][k] = tm.F(f, k);
      l0[f][k] = (tm.V.row(tm.F(f, (k + 1) % 3)) - tm.V.row(tm.F(f, (k + 2) % 3))).norm();
    }
  const std::vector<std::array<double, 3>> correction = conformal::angle_corrections(tm);
  const auto evaluate = [&](const Eigen::VectorXd& u, State& st) {
    st.m.length.resize(nf);
    for (int f = 0; f < nf; ++f)
      for (int k = 0; k < 3; ++k)
        st.m.length[f][k] =
            l0[f][k] * std::exp(0.5 * (u[tm.F(f, (k + 1) % 3)] + u[tm.F(f, (k + 2) % 3)]));
    if (!conformal::measure(st.m, correction, {})) return false;
    st.defect = conformal::angle_defect(st.m, fixed);
    return true;
  };
  if (!evaluate(r.u, s)) {
    // The linear u can be too steep for a sliver; u = 0 inside (the 3D metric there) is a valid
    // start whenever the fixed values are, and the line search then keeps every triangle valid.
    for (int i = 0; i < n; ++i)
      if (!fixed[i]) r.u[i] = 0;
    if (!evaluate(r.u, s)) {
      r.note = "the start violates a triangle inequality";
      return r;
    }
  }
  conformal::NewtonSettings settings;
  settings.max_iterations = options.max_iterations;
  settings.tolerance = options.tolerance;
  if (!conformal::take_outcome(
          conformal::newton(fixed, r.u, s, evaluate, settings, "discrete conformal map"), r))
    return r;
  // Faces across each edge (breadth-first layout).
  std::vector<std::array<int, 3>> across(nf, {-1, -1, -1});
  {
    std::unordered_map<std::uint64_t, std::pair<int, int>> first;  // edge → (face, corner)
    first.reserve(3 * static_cast<size_t>(nf));
    for (int f = 0; f < nf; ++f)
      for (int k = 0; k < 3; ++k) {
        const auto [it, fresh] =
            first.emplace(edge_key(tm.F(f, (k + 1) % 3), tm.F(f, (k + 2) % 3)), std::pair{f, k});
        if (fresh) continue;
        across[f][k] = it->second.first;
        across[it->second.first][it->second.second] = f;
      }
  }
  if (!conformal::lay_out(s.m, across, n, r.uv) || !r.uv.allFinite()) {
    r.note = "layout did not reach every face";
    return r;
  }
  r.face_log_area.resize(nf);
  for (int f = 0; f < nf; ++f) {
    // Heron in the product form 16A² = (a+b+c)(−a+b+c)(a−b+c)(a+b−c), old over new lengths.
    const auto area2 = [](const std::array<double, 3>& l) {
      const double a = l[0], b = l[1], c = l[2];
      return (a + b + c) * (-a + b + c) * (a - b + c) * (a + b - c);
    };
    r.face_log_area[f] = 0.5 * std::log(area2(s.m.length[f]) / area2(l0[f]));
  }
  r.converged = true;
  return r;
}

}  // namespace cutflow
