// Seam control by a painted penalty (paper Sec. 7.1): the penalty file, its transfer through the
// loader's repairs, the penalized length E_η = ∫_γ η ds and its shape derivative, and the length
// step with the diagonal weight D_ii = α_L + η_i.

#include <doctest/doctest.h>

#include "support/mesh_generators.h"

#include "cutflow/core/errors.h"
#include "cutflow/cut/extract_cut_mesh.h"
#include "cutflow/flow/length_smoothing.h"
#include "cutflow/flow/multi_region_flow.h"
#include "cutflow/flow/vertex_penalty.h"
#include "cutflow/geometry/operators.h"
#include "cutflow/mesh/load_mesh.h"
#include "cutflow/mesh/mesh_conversion.h"

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

using namespace cutflow;
namespace fs = std::filesystem;

namespace {

std::string scratch_file(const std::string& name, const std::string& text) {
  const fs::path dir =
      fs::temp_directory_path() / ("cutflow_penalty_test_" + std::to_string(getpid()));
  fs::create_directories(dir);
  const std::string path = (dir / name).string();
  std::ofstream(path) << text;
  return path;
}

std::string message_of_reading(const std::string& path, long expected) {
  try {
    read_penalty_values(path, static_cast<int>(expected));
  } catch (const InvalidInputError& e) {
    return e.what();
  }
  return "";
}

double penalized_length_of(const TriangleMesh& tm, const Eigen::VectorXd& phi,
                           const Eigen::VectorXd& eta) {
  return penalized_cut_length(tm, extract_cut_mesh(tm, phi), eta);
}

}  // namespace

TEST_CASE(
    "penalty file: numbers per line, comments and blanks skipped - defects name file and line") {
  // One reader for every per-vertex file (core/vertex_values_file.h, shared with --density).
  const std::string good = scratch_file("good.txt", "# painted\n0\n  2.5 \n\n1e1\n+3\n");
  CHECK(read_penalty_values(good, 4) == Eigen::Vector4d(0, 2.5, 10, 3));
  struct Bad {
    const char* text;
    long expected;
    const char* line;  // "line N" expected in the message
    const char* what;
  };
  const Bad bad[] = {
      {"1\n2\n", 3, "line 2", "2 values (the last on line 2) for the mesh's 3 vertices"},
      {"1\n2\n3\n4\n", 3, "line 4", "one value more"},
      {"1\n-0.5\n3\n", 3, "line 2", "negative"},
      {"1\nnan\n3\n", 3, "line 2", "not finite"},
      {"1\n2\ninf\n", 3, "line 3", "not finite"},
      {"1\nabc\n3\n", 3, "line 2", "not one number"},
      {"1 2\n3\n4\n", 3, "line 1", "not one number"},
  };
  int k = 0;
  for (const Bad& b : bad) {
    const std::string path = scratch_file("bad" + std::to_string(k++) + ".txt", b.text);
    const std::string m = message_of_reading(path, b.expected);
    CAPTURE(m);
    CHECK(m.rfind("penalty file " + path + ": ", 0) == 0);  // names the file first
    CHECK(m.find(b.line) != std::string::npos);
    CHECK(m.find(b.what) != std::string::npos);
  }
  CHECK_THROWS_AS(
      read_penalty_values((fs::temp_directory_path() / "cutflow_no_such_penalty.txt").string(), 1),
      IoError);
}

TEST_CASE(
    "penalty from a PLY vertex property: PATH.ply:NAME, carried through the merge, defects named") {
  CHECK(!parse_ply_property_spec("eta.txt"));
  CHECK(!parse_ply_property_spec("a.ply"));
  CHECK(!parse_ply_property_spec("a.ply:"));
  CHECK(!parse_ply_property_spec("dir.ply:x/eta.txt"));
  REQUIRE(parse_ply_property_spec("A.PLY.gz:quality"));
  CHECK(parse_ply_property_spec("d:/m.ply:q")->path == "d:/m.ply");
  // Two triangles with the shared edge stored twice (merged on load), a float property.
  const std::string header =
      "ply\nformat ascii 1.0\nelement vertex 6\nproperty float x\nproperty float y\n"
      "property float z\nproperty float quality\nproperty uchar red\nelement face 2\n"
      "property list uchar int vertex_indices\nend_header\n";
  const std::string faces = "3 0 1 2\n3 3 5 4\n";
  const std::string mesh = scratch_file(
      "painted.ply",
      header + "0 0 0 1 9\n1 0 0 2 9\n0 1 0 3 9\n1 0 0 5 9\n0 1 0 0 9\n1 1 0 4 9\n" + faces);
  const TriangleMesh tm = to_triangle_mesh(load_mesh(mesh).mesh);
  REQUIRE(tm.num_vertices() == 4);
  const Eigen::VectorXd eta = load_vertex_penalty(mesh + ":quality", mesh, tm);
  for (int v = 0; v < tm.num_vertices(); ++v) {
    const Eigen::Vector3d p = tm.V.row(v);
    CAPTURE(p.transpose());
    CHECK(eta[v] == (p == Eigen::Vector3d(0, 0, 0)   ? 1
                     : p == Eigen::Vector3d(1, 0, 0) ? 5
                     : p == Eigen::Vector3d(0, 1, 0) ? 3
                                                     : 4));
  }
  // Another property, or the same from a second PLY with the input's vertex count (in its order).
  CHECK(load_vertex_penalty(mesh + ":red", mesh, tm) == Eigen::VectorXd::Constant(4, 9));
  const std::string other = scratch_file("other.ply", header +
                                                          "0 0 0 7 0\n0 0 0 0 0\n0 0 0 0 0\n"
                                                          "0 0 0 0 0\n0 0 0 0 0\n0 0 0 0 0\n" +
                                                          faces);
  CHECK(load_vertex_penalty(other + ":quality", mesh, tm).maxCoeff() == 7);
  auto message = [&](const std::string& spec, const std::string& file) {
    try {
      load_vertex_penalty(spec, file, tm);
    } catch (const InvalidInputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  std::string m = message(mesh + ":confidence", mesh);
  CAPTURE(m);
  CHECK(m.find(mesh) != std::string::npos);
  CHECK(m.find("no scalar property 'confidence' (it has x, y, z, quality, red)") !=
        std::string::npos);
  m = message(mesh + ":vertex_indices", mesh);
  CHECK(m.find("no scalar property 'vertex_indices'") != std::string::npos);
  const std::string negative = scratch_file(
      "negative.ply",
      header + "0 0 0 1 0\n1 0 0 2 0\n0 1 0 -3 0\n1 0 0 5 0\n0 1 0 0 0\n1 1 0 4 0\n" + faces);
  m = message(negative + ":quality", negative);
  CHECK(m.find("penalty " + negative + ":quality: vertex 2: value -3") != std::string::npos);
  const std::string nan = scratch_file(
      "nan.ply",
      header + "0 0 0 1 0\n1 0 0 nan 0\n0 1 0 3 0\n1 0 0 5 0\n0 1 0 0 0\n1 1 0 4 0\n" + faces);
  CHECK(message(nan + ":quality", nan).find("vertex 1: value is not finite") != std::string::npos);
  const std::string obj = scratch_file("tri.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  CHECK_THROWS_AS(
      load_vertex_penalty(mesh + ":quality", obj, to_triangle_mesh(load_mesh(obj).mesh)),
      InvalidInputError);  // the other file's count (6) is not the OBJ's (3)
  const std::string few =
      scratch_file("few.ply",
                   "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                   "property float z\nproperty float q\nelement face 1\nproperty list uchar int "
                   "vertex_indices\nend_header\n0 0 0 1\n1 0 0 1\n0 1 0 1\n3 0 1 2\n");
  CHECK(
      message(few + ":q", mesh).find("3 vertices in " + few + " for the mesh's 6 input vertices") !=
      std::string::npos);
  CHECK_THROWS_AS(load_vertex_penalty(obj + ".ply:q", mesh, tm), IoError);  // no such PLY
}

TEST_CASE("penalty transfer: merged vertices take the maximum, split vertices copy") {
  // Two triangles whose shared edge is stored twice (vertices 1,2 and 3,4 coincide): merged.
  const std::string merged = scratch_file("merged.obj",
                                          "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\n"
                                          "f 1 2 3\nf 4 6 5\n");
  const LoadResult a = load_mesh(merged);
  REQUIRE(a.mesh.number_of_vertices() == 4);
  const TriangleMesh ta = to_triangle_mesh(a.mesh);
  const std::string pa = scratch_file("merged.txt", "1\n2\n3\n5\n0\n4\n");
  const Eigen::VectorXd eta = load_vertex_penalty(pa, merged, ta);
  for (int v = 0; v < ta.num_vertices(); ++v) {
    const Eigen::Vector3d p = ta.V.row(v);
    CAPTURE(p.transpose());
    const double expected = p == Eigen::Vector3d(0, 0, 0)   ? 1
                            : p == Eigen::Vector3d(1, 0, 0) ? 5  // max(2, 5)
                            : p == Eigen::Vector3d(0, 1, 0) ? 3  // max(3, 0)
                                                            : 4;
    CHECK(eta[v] == expected);
  }
  // A bowtie: its pinched vertex 0 is split into two copies, both with its value.
  const std::string bowtie = std::string(CUTFLOW_TEST_DATA_DIR) + "/bowtie_nonmanifold_vertex.off";
  const TriangleMesh tb = to_triangle_mesh(load_mesh(bowtie).mesh);
  REQUIRE(tb.num_vertices() == 6);
  const Eigen::VectorXd eb =
      load_vertex_penalty(scratch_file("bowtie.txt", "7\n1\n2\n3\n4\n"), bowtie, tb);
  int copies = 0;
  for (int v = 0; v < tb.num_vertices(); ++v)
    if (tb.V.row(v).norm() == 0) {
      ++copies;
      CHECK(eb[v] == 7);
    }
  CHECK(copies == 2);
  // The same through the arrays path, and a count that does not match the input's vertices.
  Eigen::MatrixXd V(6, 3);
  V << 0, 0, 0, 1, 0, 0, 0, 1, 0, 1, 0, 0, 0, 1, 0, 1, 1, 0;
  CHECK(load_vertex_penalty(pa, V, ta) == eta);
  CHECK_THROWS_AS(load_vertex_penalty(scratch_file("short.txt", "1\n2\n"), merged, ta),
                  InvalidInputError);
}

TEST_CASE("penalized length: a constant penalty c gives c times the cut length") {
  const TriangleMesh tm = test::icosphere(3);
  const Eigen::VectorXd phi = tm.V.col(2).array() - 0.2 + 0.1 * tm.V.col(0).array();
  const CutMesh cut = extract_cut_mesh(tm, phi);
  const Eigen::VectorXd c = Eigen::VectorXd::Constant(tm.num_vertices(), 2.5);
  CHECK(penalized_cut_length(tm, cut, c) == doctest::Approx(2.5 * cut_length(cut)).epsilon(1e-12));
  // Linear in η, and a penalty only far from the cut costs nothing.
  const Eigen::VectorXd far = (tm.V.col(2).array() < -0.5).cast<double>();
  CHECK(penalized_cut_length(tm, cut, far) == 0);
}

TEST_CASE("penalized length: shape derivative eta*kappa matches the finite difference") {
  // A circle of latitude z = z0 on the unit sphere, moved by the perturbation φ + δg: the circle
  // goes to z = z0 − δg. With η constant along the meridians (a function of longitude only),
  // ∂η/∂n = 0 on the cut and dE_η/dδ = ∫_γ η κ_g g/|∇φ| ds, κ_g = z/√(1−z²) the geodesic
  // curvature and |∇φ| = √(1−z²) for φ = z.
  const TriangleMesh tm = test::icosphere(5);
  const int n = tm.num_vertices();
  const Eigen::VectorXd phi = tm.V.col(2).array() - 0.3;
  Eigen::VectorXd eta(n), g(n);
  for (int i = 0; i < n; ++i) {
    eta[i] = 2 + std::cos(std::atan2(tm.V(i, 1), tm.V(i, 0)));
    g[i] = 1 + 0.5 * tm.V(i, 0);
  }
  const CutMesh cut = extract_cut_mesh(tm, phi);
  const Eigen::VectorXd ell = cut_vertex_dual_lengths(cut);
  double predicted = 0;
  for (int k = 0; k < cut.num_crossings(); ++k) {
    const auto [a, b] = cut.crossing_edges[k];
    const double t = cut.crossing_t[k];
    const Eigen::Vector3d p = cut.tm.V.row(cut.num_parent_vertices + k);
    const double z = p.z() / p.norm();
    const double eta_k = (1 - t) * eta[a] + t * eta[b], g_k = (1 - t) * g[a] + t * g[b];
    predicted += ell[k] * eta_k * (z / std::sqrt(1 - z * z)) * g_k / std::sqrt(1 - z * z);
  }
  const double delta = 1e-3;
  const double measured = (penalized_length_of(tm, phi + delta * g, eta) -
                           penalized_length_of(tm, phi - delta * g, eta)) /
                          (2 * delta);
  CAPTURE(predicted);
  CAPTURE(measured);
  CHECK(std::abs(measured) > 0.5);
  CHECK(std::abs(predicted - measured) < 0.03 * std::abs(measured));
  // The penalty matters: the unweighted length's derivative is a different number.
  const double plain = (cut_length(extract_cut_mesh(tm, phi + delta * g)) -
                        cut_length(extract_cut_mesh(tm, phi - delta * g))) /
                       (2 * delta);
  CHECK(std::abs(plain - measured) > 0.2 * std::abs(measured));
}

TEST_CASE(
    "penalized length: where eta varies across the cut the derivative is eta*kappa + d(eta)/dn") {
  // η = 1 + z on the unit sphere, cut z = z0 moved to z0 − δg: dE_η/dδ = ∫ g [η z/(1−z²) − 1] ds
  // (the −1 is ∂η/∂z). The paper's ηκ alone, ∫ g η z/(1−z²) ds, misses it; the divergence form of
  // the length step (PenaltyForm::Divergence) moves the cut with both terms.
  const TriangleMesh tm = test::icosphere(5);
  const int n = tm.num_vertices();
  const Eigen::VectorXd phi = tm.V.col(2).array() - 0.3;
  const Eigen::VectorXd eta = (1 + tm.V.col(2).array()).matrix();
  Eigen::VectorXd g(n);
  for (int i = 0; i < n; ++i) g[i] = 1 + 0.5 * tm.V(i, 0);
  const CutMesh cut = extract_cut_mesh(tm, phi);
  const Eigen::VectorXd ell = cut_vertex_dual_lengths(cut);
  double full = 0, eta_kappa = 0;
  for (int k = 0; k < cut.num_crossings(); ++k) {
    const auto [a, b] = cut.crossing_edges[k];
    const double t = cut.crossing_t[k];
    const Eigen::Vector3d p = cut.tm.V.row(cut.num_parent_vertices + k);
    const double z = p.z() / p.norm();
    const double eta_k = (1 - t) * eta[a] + t * eta[b], g_k = (1 - t) * g[a] + t * g[b];
    eta_kappa += ell[k] * g_k * eta_k * z / (1 - z * z);
    full += ell[k] * g_k * (eta_k * z / (1 - z * z) - 1);
  }
  const double delta = 1e-3;
  const double measured = (penalized_length_of(tm, phi + delta * g, eta) -
                           penalized_length_of(tm, phi - delta * g, eta)) /
                          (2 * delta);
  CAPTURE(full);
  CAPTURE(eta_kappa);
  CAPTURE(measured);
  CHECK(std::abs(full - measured) < 0.03 * std::abs(measured));
  CHECK(std::abs(eta_kappa - measured) > 0.5 * std::abs(measured));
}

TEST_CASE(
    "length step: the divergence form moves the cut down the penalty, the diagonal form does not") {
  // Circle z = 0.3 with η = 20(1 + z): shortening moves it up, to the pole; the penalty's
  // gradient pulls it down, and wins: dE/dz = ∫ [20 − (α + 26)·0.3/0.91] ds > 0, and the
  // velocity −(wκ + ∂w/∂n) = −(27·0.31 − 20·0.95) points down.
  // φ the signed distance to the circle (latitude minus its latitude), as the flow keeps it.
  const TriangleMesh tm = test::icosphere(4);
  Eigen::VectorXd phi(tm.num_vertices());
  for (int i = 0; i < tm.num_vertices(); ++i)
    phi[i] = std::asin(tm.V(i, 2) / tm.V.row(i).norm()) - std::asin(0.3);
  const Eigen::VectorXd eta = (20 * (1 + tm.V.col(2).array())).matrix();
  const double alpha = 1, tau = 5e-4;
  auto mean_cut_z = [&](const Eigen::VectorXd& f) {
    const CutMesh c = extract_cut_mesh(tm, f);
    return c.tm.V.col(2).tail(c.num_crossings()).mean();
  };
  auto energy = [&](const Eigen::VectorXd& f) {
    const CutMesh c = extract_cut_mesh(tm, f);
    return alpha * cut_length(c) + penalized_cut_length(tm, c, eta);
  };
  LengthSmootherCache divergence(tm, alpha, eta, PenaltyForm::Divergence);
  LengthSmootherCache diagonal(tm, alpha, eta, PenaltyForm::Diagonal);
  Eigen::VectorXd a = phi, b = phi;
  for (int i = 0; i < 5; ++i) a = divergence.at(tau).apply(a), b = diagonal.at(tau).apply(b);
  const double z0 = mean_cut_z(phi);
  CAPTURE(z0);
  CHECK(mean_cut_z(a) < z0 - 0.01);  // down the gradient of η
  CHECK(mean_cut_z(b) > z0);         // shortened: up
  CHECK(energy(a) < energy(phi));
  CHECK(energy(b) > energy(phi));  // the paper's ηκ step raises E_η + α ℓ here
}

TEST_CASE(
    "length step: the diagonal weight D = alpha + eta solves (W_V + tau D L) phi+ = W_V phi") {
  const TriangleMesh tm = test::icosphere(3);
  const int n = tm.num_vertices();
  Eigen::VectorXd phi(n), eta(n);
  for (int i = 0; i < n; ++i) {
    phi[i] = tm.V(i, 2) + 0.2 * std::sin(4 * std::atan2(tm.V(i, 1), tm.V(i, 0)));
    eta[i] = tm.V(i, 2) > 0 ? 20.0 : 0.0;  // a step: penalized upper half
  }
  const double alpha = 0.5, tau = 1e-3;
  LengthSmootherCache cache(tm, alpha, eta, PenaltyForm::Diagonal);
  const Eigen::VectorXd out = cache.at(tau).apply(phi);
  const SparseMatrix M = vertex_mass_matrix(tm), L = cotan_laplacian(tm);
  const Eigen::VectorXd D = (alpha + eta.array()).matrix();
  const Eigen::VectorXd residual = M * out + tau * D.asDiagonal() * (L * out) - M * phi;
  CHECK(residual.norm() < 1e-10 * (M * phi).norm());
  // A zero penalty is the plain step; a constant one is the plain step with α_L + c.
  LengthSmootherCache zero(tm, alpha, Eigen::VectorXd::Zero(n), PenaltyForm::Diagonal),
      plain(tm, alpha);
  CHECK((zero.at(tau).apply(phi) - plain.at(tau).apply(phi)).norm() < 1e-12 * phi.norm());
  LengthSmootherCache constant(tm, alpha, Eigen::VectorXd::Constant(n, 1.5), PenaltyForm::Diagonal),
      shifted(tm, alpha + 1.5);
  CHECK((constant.at(tau).apply(phi) - shifted.at(tau).apply(phi)).norm() < 1e-10 * phi.norm());
  LengthSmootherCache constant_div(tm, alpha, Eigen::VectorXd::Constant(n, 1.5),
                                   PenaltyForm::Divergence);
  CHECK((constant_div.at(tau).apply(phi) - shifted.at(tau).apply(phi)).norm() < 1e-10 * phi.norm());
  // The divergence form solves (W_V + τ L_w) φ⁺ = W_V φ, L_w with edge weights (w_i + w_j)/2.
  LengthSmootherCache div(tm, alpha, eta, PenaltyForm::Divergence);
  const Eigen::VectorXd od = div.at(tau).apply(phi);
  const SparseMatrix Lw = cotan_laplacian(tm, D);
  CHECK((M * od + tau * (Lw * od) - M * phi).norm() < 1e-10 * (M * phi).norm());
  // The penalized half is smoothed harder: φ changes more there.
  const Eigen::VectorXd change = (out - plain.at(tau).apply(phi)).cwiseAbs();
  double up = 0, down = 0;  // away from the step at z = 0
  for (int i = 0; i < n; ++i) {
    if (tm.V(i, 2) > 0.2) up += change[i];
    if (tm.V(i, 2) < -0.2) down += change[i];
  }
  CHECK(up > 10 * down);
}
