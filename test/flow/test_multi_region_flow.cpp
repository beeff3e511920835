#include <doctest/doctest.h>

#include "support/test_paths.h"

#include "support/mesh_generators.h"

#include "cutflow/core/errors.h"
#include "cutflow/cut/extract_multi_cut_mesh.h"
#include "cutflow/flow/multi_region_flow.h"
#include "cutflow/geometry/operators.h"
#include "cutflow/levelset/multi_level_set.h"
#include "cutflow/mesh/load_mesh.h"
#include "cutflow/mesh/mesh_conversion.h"

#include <Eigen/Geometry>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <set>

using namespace cutflow;

namespace {

int count_negative(const Eigen::MatrixXd& phi, int v) {
  return static_cast<int>((phi.row(v).array() < 0).count());
}

// Checks every structural promise of App. A.2 on one cut mesh.
void check_multi_cut(const TriangleMesh& parent, const Eigen::MatrixXd& phi,
                     const MultiCutMesh& cut) {
  const std::vector<int> label = region_labels(phi);
  // at most one crossing per edge
  std::set<std::pair<int, int>> edges;
  for (const auto& e : cut.crossing_edges)
    CHECK(edges.insert({std::min(e[0], e[1]), std::max(e[0], e[1])}).second);
  // every edge with differing labels is crossed (and only those)
  int differing = 0;
  std::set<std::pair<int, int>> seen;
  for (int f = 0; f < parent.num_faces(); ++f)
    for (int c = 0; c < 3; ++c) {
      const int a = parent.F(f, c), b = parent.F(f, (c + 1) % 3);
      if (label[a] != label[b] && seen.insert({std::min(a, b), std::max(a, b)}).second) ++differing;
    }
  CHECK(differing == cut.num_crossings());
  // one triple point per face with three labels, none elsewhere
  std::set<int> triple_faces(cut.triple_point_face.begin(), cut.triple_point_face.end());
  CHECK(static_cast<int>(triple_faces.size()) == cut.num_triple_points());
  int three_label_faces = 0;
  for (int f = 0; f < parent.num_faces(); ++f) {
    const int l0 = label[parent.F(f, 0)], l1 = label[parent.F(f, 1)], l2 = label[parent.F(f, 2)];
    const bool three = l0 != l1 && l1 != l2 && l0 != l2;
    three_label_faces += three;
    CHECK(three == (triple_faces.count(f) == 1));
  }
  CHECK(three_label_faces == cut.num_triple_points());
  // sub-triangles: positive area, the parent's orientation, areas add up to the parent's
  const Eigen::VectorXd parent_area = face_areas(parent), sub_area = face_areas(cut.tm);
  Eigen::VectorXd sum = Eigen::VectorXd::Zero(parent.num_faces());
  for (int f = 0; f < cut.tm.num_faces(); ++f) {
    const int p = cut.face_parent[f];
    auto corner = [&](const TriangleMesh& m, int face, int k) -> Eigen::Vector3d {
      return m.V.row(m.F(face, k)).transpose();
    };
    const Eigen::Vector3d np = (corner(parent, p, 1) - corner(parent, p, 0))
                                   .cross(corner(parent, p, 2) - corner(parent, p, 0));
    const Eigen::Vector3d ns = (corner(cut.tm, f, 1) - corner(cut.tm, f, 0))
                                   .cross(corner(cut.tm, f, 2) - corner(cut.tm, f, 0));
    CHECK(ns.dot(np) > 0);                       // strict: same orientation, non-degenerate
    CHECK(sub_area[f] > 1e-9 * parent_area[p]);  // δ = 1e-3 bounds sub-areas far above this
    CHECK(cut.face_region[f] >= 0);
    CHECK(cut.face_region[f] < cut.num_regions);
    sum[p] += sub_area[f];
  }
  // round-off of Heron's formula over ≤ 6 sub-triangles is ~1e-15 relative
  CHECK((sum - parent_area).cwiseAbs().maxCoeff() <= 1e-12 * parent_area.maxCoeff());
  // segments separate two different regions, with the `left` region's corner on their left
  for (size_t s = 0; s < cut.segments.size(); ++s) {
    const auto [left, right] = cut.segment_regions[s];
    CHECK(left != right);
    const int f = cut.segment_face[s];
    const Eigen::Vector3d a = parent.V.row(parent.F(f, 0)), b = parent.V.row(parent.F(f, 1)),
                          c = parent.V.row(parent.F(f, 2));
    const Eigen::Vector3d n = (b - a).cross(c - a);
    const Eigen::Vector3d p = cut.tm.V.row(cut.segments[s][0]),
                          q = cut.tm.V.row(cut.segments[s][1]);
    int lefts = 0;
    for (int k = 0; k < 3; ++k)
      if (label[parent.F(f, k)] == left) {
        const Eigen::Vector3d x = parent.V.row(parent.F(f, k));
        CHECK((q - p).cross(x - p).dot(n) > 0);
        ++lefts;
      }
    CHECK(lefts >= 1);
  }
}

TriangleMesh load_shared(const std::string& name) {
  return to_triangle_mesh(load_mesh(cutflow::test::shared_mesh(name)).mesh);
}

}  // namespace

TEST_CASE("multi level set: projection, labels and label-to-distance conversion") {
  const TriangleMesh tm = test::icosphere(3);
  Eigen::MatrixXd phi = test::three_sectors(tm);
  const std::vector<int> before = region_labels(phi);
  project_level_set(phi);
  CHECK(region_labels(phi) == before);
  for (int v = 0; v < tm.num_vertices(); ++v) CHECK(count_negative(phi, v) == 1);

  Eigen::MatrixXd tie(1, 3);
  tie << 0.2, 0.2, 0.5;  // an exact tie still yields one region (the lower index)
  project_level_set(tie);
  CHECK(count_negative(tie, 0) == 1);
  CHECK(region_labels(tie)[0] == 0);

  const Eigen::MatrixXd d = level_set_from_labels(tm, before, 3);
  CHECK(region_labels(d) == before);
  const double h = mean_edge_length(tm);
  // On a boundary edge both ends are seeded with half the edge length; far values are bounded
  // by the sphere's geodesic diameter π (plus slack for the first-order fast-marching error).
  CHECK(d.cwiseAbs().maxCoeff() < M_PI + 2 * h);
  CHECK_THROWS_AS(level_set_from_labels(tm, std::vector<int>(3, 0), 3), InvalidInputError);
}

TEST_CASE("multi cut: two regions reproduce extract_cut_mesh exactly") {
  const TriangleMesh tm = test::icosphere(3);
  const Eigen::VectorXd phi = (tm.V.col(2).array() - 0.2 + 0.3 * tm.V.col(0).array()).matrix();
  Eigen::MatrixXd phi2(tm.num_vertices(), 2);
  phi2 << phi, -phi;
  const CutMesh two = extract_cut_mesh(tm, phi);
  const MultiCutMesh multi = extract_multi_cut_mesh(tm, phi2);
  REQUIRE(multi.num_crossings() == two.num_crossings());
  CHECK(multi.num_triple_points() == 0);
  CHECK(multi.crossing_t == two.crossing_t);  // Eq. 31 with φ₁ = −φ₀ is bitwise φ_a/(φ_a − φ_b)
  CHECK(multi.tm.V == two.tm.V);
  CHECK(multi.tm.F == two.tm.F);
  CHECK(multi.face_parent == two.face_parent);
  CHECK(multi.face_region == two.face_side);
  CHECK(cut_length(multi) == doctest::Approx(cut_length(two)).epsilon(1e-14));  // same segments
  check_multi_cut(tm, phi2, multi);
}

TEST_CASE("multi cut: three regions on a sphere meet at triple points, valid sub-triangles") {
  for (int level : {2, 3, 4}) {
    CAPTURE(level);
    const TriangleMesh tm = test::icosphere(level);
    const Eigen::MatrixXd phi = test::three_sectors(tm);
    const MultiCutMesh cut = extract_multi_cut_mesh(tm, phi);
    CHECK(cut.num_triple_points() >= 2);  // the sectors meet near both poles
    check_multi_cut(tm, phi, cut);
    const auto patches = region_patch_counts(cut);
    CHECK(patches == std::vector<int>{1, 1, 1});
    // A triple point has dual length in all three regions; a crossing in exactly two.
    const Eigen::MatrixXd ell = cut_vertex_region_dual_lengths(cut);
    for (int c = 0; c < cut.num_cut_vertices(); ++c)
      CHECK((ell.row(c).array() > 0).count() == (c < cut.num_crossings() ? 2 : 3));
  }
  // A level set that is not generic: δ clamping keeps crossings strictly inside edges.
  const TriangleMesh tm = test::icosphere(2);
  Eigen::MatrixXd phi = test::three_sectors(tm);
  phi = (phi.array() * 1e6).round() / 1e6;  // many near ties
  check_multi_cut(tm, phi, extract_multi_cut_mesh(tm, phi));
  CHECK_THROWS_AS(extract_multi_cut_mesh(tm, Eigen::MatrixXd::Zero(3, 3)), InvalidInputError);
}

// Two regions from [φ, −φ] reproduce the former two-region flow: test_two_region_descent.cpp.

TEST_CASE("multi flow: three regions on a sphere, one region per vertex after every step") {
  const TriangleMesh tm = test::icosphere(4);
  CutFlowOptions opt;
  opt.max_iterations = 15;
  opt.stop_window = 0;
  MultiRegionFlow flow(tm, test::three_sectors(tm), opt);
  const double total_area = face_areas(tm).sum();
  flow.run([&](const MultiRegionRecord& r) {
    CAPTURE(r.iter);
    CHECK(std::isfinite(r.E_total));
    const Eigen::MatrixXd phi = flow.phi();
    for (int v = 0; v < tm.num_vertices(); ++v) CHECK(count_negative(phi, v) == 1);
    const MultiCutMesh& cut = flow.cut();
    CHECK(static_cast<int>(cut.face_region.size()) == cut.tm.num_faces());
    // the regions cover the mesh: sub-face areas add up to the total (scaled back to input units)
    CHECK(face_areas(cut.tm).sum() * flow.scale() * flow.scale() ==
          doctest::Approx(total_area).epsilon(1e-10));  // round-off only
    TriangleMesh unit = tm;  // the cut mesh is in the flow's unit-area coordinates
    unit.V /= flow.scale();
    check_multi_cut(unit, flow.phi(), cut);
    CHECK(r.regions == 3);
    CHECK(r.triple_points >= 2);
  });
  const auto& h = flow.history();
  CHECK(h.back().E_total < h.front().E_total);
}

TEST_CASE("multi init: specs, determinism and errors") {
  const TriangleMesh tm = test::icosphere(3);
  for (const std::string spec :
       {"normals:4", "random:5,7", "random:3", "meancurv:3", "patch:0,0,1,0.8"}) {
    CAPTURE(spec);
    const Eigen::MatrixXd phi = initial_multi_level_set(tm, spec);
    CHECK(phi.rows() == tm.num_vertices());
    CHECK(phi.allFinite());
    for (int v = 0; v < tm.num_vertices(); ++v) CHECK(count_negative(phi, v) == 1);
    CHECK(initial_multi_level_set(tm, spec) == phi);  // deterministic
  }
  CHECK(initial_multi_level_set(tm, "normals:6").cols() == 6);
  CHECK(initial_multi_level_set(tm, "random:5,1") != initial_multi_level_set(tm, "random:5,2"));
  // normals:6 on a sphere: six well-spread clusters, none empty
  {
    const auto labels = region_labels(initial_multi_level_set(tm, "normals:6"));
    std::set<int> used(labels.begin(), labels.end());
    CHECK(used.size() == 6);
  }
  // patch: the disk around the north pole of radius 0.8 holds exactly the vertices within 0.8
  {
    const auto labels = region_labels(initial_multi_level_set(tm, "patch:0,0,1,0.8"));
    for (int v = 0; v < tm.num_vertices(); ++v) {
      const double geo = std::acos(std::clamp(tm.V(v, 2), -1.0, 1.0));
      if (geo < 0.7) CHECK(labels[v] == 0);  // 0.1 slack for the fast-marching error
      if (geo > 0.9) CHECK(labels[v] == 1);
    }
  }
  // labels: per vertex and per face files
  const std::string path = "multi_labels_test.txt";
  {
    std::ofstream out(path);
    for (int v = 0; v < tm.num_vertices(); ++v) out << (tm.V(v, 2) > 0 ? 1 : 0) << "\n";
  }
  const auto from_file = region_labels(initial_multi_level_set(tm, "labels:" + path));
  for (int v = 0; v < tm.num_vertices(); ++v) CHECK(from_file[v] == (tm.V(v, 2) > 0 ? 1 : 0));
  {
    std::ofstream out(path);
    for (int f = 0; f < tm.num_faces(); ++f) out << f % 3 << "\n";
  }
  CHECK(initial_multi_level_set(tm, "labels:" + path).cols() == 3);
  {
    std::ofstream out(path);
    out << "1\n2\n";
  }
  CHECK_THROWS_AS(initial_multi_level_set(tm, "labels:" + path), ArgumentError);
  std::remove(path.c_str());
  for (const std::string bad :
       {"", "normals", "normals:", "normals:1", "normals:x", "normals:3,4", "random:0",
        "random:3,-1", "random:3,2,1", "meancurv:100000", "patch:0,0,1", "patch:0,0,1,-1",
        "patch:a,0,1,1", "voronoi:3", "labels:"}) {
    CAPTURE(bad);
    CHECK_THROWS_AS(initial_multi_level_set(tm, bad), ArgumentError);
  }
  CHECK_THROWS_AS(initial_multi_level_set(tm, "labels:/nonexistent/file.txt"), IoError);
}

TEST_CASE("multi flow: normals:8 on spot and fertility lowers E_total over 40 iterations" *
          doctest::test_suite("slow")) {
  for (const std::string name : {"spot.obj", "fertility.off"}) {
    CAPTURE(name);
    const TriangleMesh tm = load_shared(name);
    CutFlowOptions opt;
    opt.max_iterations = 40;
    opt.stop_window = 0;
    const auto t0 = std::chrono::steady_clock::now();
    MultiRegionFlow flow(tm, initial_multi_level_set(tm, "normals:8"), opt);
    flow.run([&](const MultiRegionRecord& r) {
      CAPTURE(r.iter);
      CHECK(std::isfinite(r.E_total));
      const Eigen::MatrixXd phi = flow.phi();
      int bad = 0;
      for (int v = 0; v < tm.num_vertices(); ++v) bad += count_negative(phi, v) != 1;
      CHECK(bad == 0);
      if (std::getenv("CUTFLOW_MULTI_VERBOSE"))
        std::printf(
            "%s %d E_D %.5f len %.5f E %.5f regions %d patches %d triple %d events %d tau %g\n",
            name.c_str(), r.iter, r.E_dirichlet, r.cut_length_normalized, r.E_total, r.regions,
            r.patches, r.triple_points, r.topology_events, r.tau);
    });
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const auto& h = flow.history();
    REQUIRE(h.size() == 41);
    MESSAGE(name << ": E_total " << h.front().E_total << " -> " << h.back().E_total << ", E_D "
                 << h.front().E_dirichlet << " -> " << h.back().E_dirichlet << ", regions "
                 << h.front().regions << " -> " << h.back().regions << ", patches "
                 << h.front().patches << " -> " << h.back().patches << ", triple points "
                 << h.front().triple_points << " -> " << h.back().triple_points
                 << ", topology events " << h.back().total_topology_events << ", " << seconds
                 << " s");
    // A visible decrease, beyond the iteration-to-iteration noise of E_D (about ±0.5 on spot).
    // Measured: spot 18.42 -> 17.09 (0.93), fertility 23.50 -> 18.58 (0.79).
    CHECK(h.back().E_total < 0.95 * h.front().E_total);
    CHECK(h.back().regions >= 3);  // several regions survive
    TriangleMesh unit = tm;        // the cut mesh is in the flow's unit-area coordinates
    unit.V /= flow.scale();
    check_multi_cut(unit, flow.phi(), flow.cut());  // the final cut is still valid
  }
}

TEST_CASE("multi cut: polylines chain between triple points, loops close") {
  for (int level : {3, 4}) {
    CAPTURE(level);
    const TriangleMesh tm = test::icosphere(level);
    const MultiCutMesh cut = extract_multi_cut_mesh(tm, test::three_sectors(tm));
    REQUIRE(cut.num_triple_points() == 2);  // the three sectors meet once near each pole
    const auto lines = cut_polylines(cut);
    REQUIRE(lines.size() == 3);  // one chain per pair of regions
    std::set<std::pair<int, int>> segs;
    for (const auto& s : cut.segments) segs.insert({std::min(s[0], s[1]), std::max(s[0], s[1])});
    const int t0 = cut.triple_point_vertex(0), t1 = cut.triple_point_vertex(1);
    std::set<std::pair<int, int>> covered;
    size_t total = 0;
    for (const auto& line : lines) {
      REQUIRE(line.size() >= 2);
      // every chain runs from one triple point to the other and never passes through one
      CHECK(std::set<int>{line.front(), line.back()} == std::set<int>{t0, t1});
      for (size_t i = 1; i + 1 < line.size(); ++i) CHECK(!(line[i] == t0 || line[i] == t1));
      for (size_t i = 0; i + 1 < line.size(); ++i) {
        const std::pair<int, int> e{std::min(line[i], line[i + 1]), std::max(line[i], line[i + 1])};
        CHECK(segs.count(e) == 1);        // consecutive vertices are a cut segment
        CHECK(covered.insert(e).second);  // used once
        ++total;
      }
    }
    CHECK(total == cut.segments.size());  // and every segment is used
  }
  // Two regions: the cut is one closed loop (first vertex repeated), no triple point.
  const TriangleMesh tm = test::icosphere(3);
  Eigen::MatrixXd phi2(tm.num_vertices(), 2);
  phi2.col(0) = (tm.V.col(2).array() - 0.2).matrix();
  phi2.col(1) = -phi2.col(0);
  const MultiCutMesh cut = extract_multi_cut_mesh(tm, phi2);
  const auto lines = cut_polylines(cut);
  REQUIRE(lines.size() == 1);
  CHECK(lines[0].front() == lines[0].back());
  CHECK(lines[0].size() == cut.segments.size() + 1);
  // An open path (degree-1 ends) and an empty input.
  const auto path = chain_cut_segments({{5, 6}, {7, 6}, {7, 8}});
  REQUIRE(path.size() == 1);
  CHECK(path[0] == std::vector<int>{5, 6, 7, 8});
  CHECK(chain_cut_segments({}).empty());
}

TEST_CASE(
    "multi flow: spot normals:8 decreases E_total nearly monotonically, few topology events") {
  const TriangleMesh tm = to_triangle_mesh(load_mesh(cutflow::test::bundled_spot()).mesh);
  CutFlowOptions opt;
  opt.max_iterations = 30;
  opt.stop_window = 0;
  MultiRegionFlow flow(tm, initial_multi_level_set(tm, "normals:8"), opt);
  flow.set_min_patch_area(0, 0);  // the steps only: no record after the last one
  flow.run();
  const auto& h = flow.history();
  REQUIRE(h.size() == 31);
  int increases = 0, late_events = 0, islands = 0, rejected = 0;
  double worst = 0;
  for (size_t i = 1; i < h.size(); ++i) {
    const double rel = (h[i].E_total - h[i - 1].E_total) / h[i - 1].E_total;
    if (rel > 0) ++increases, worst = std::max(worst, rel);
    if (i > 5) late_events += h[i].topology_events;
    islands += h[i].islands_removed;
    rejected += h[i].rejected_steps;
  }
  MESSAGE("spot normals:8, 30 iterations: E_total "
          << h.front().E_total << " -> " << h.back().E_total << ", " << increases
          << " increases (worst " << 100 * worst << "%), topology events after iteration 5: "
          << late_events << " (total " << h.back().total_topology_events << "), islands removed "
          << islands << ", rejected trials " << rejected << ", regions " << h.back().regions);
  // Before the fix (issue 4), over these 30 iterations: 10 increases of up to 3.9% and ≈90
  // topology events after iteration 5 (small patches pulsing). Measured with the energy guard
  // and island removal: 5 increases (worst 0.77%; an increase survives only when all 4 halvings
  // failed), 8 late events (13 in all). The bounds leave ≥ 1.6× margin for round-off drift in the
  // solves, and the old behaviour fails the last two.
  // Since issue 15 the guard is nonmonotone (GLL, M = 10): increases over the previous record
  // are allowed below the largest of the last 11. Measured: 11 increases (worst 2.1%), but 0
  // rejected trials (68 before) and a lower final E_total (17.03; 17.15 before).
  CHECK(increases <= 15);
  CHECK(worst < 0.03);
  CHECK(rejected <= 3);
  CHECK(late_events <= 30);
  CHECK(h.back().E_total < 0.95 * h.front().E_total);
  CHECK(h.back().regions >= 6);
}
