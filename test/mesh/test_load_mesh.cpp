// Tests of the input boundary: every shared mesh loads (or is refused for a stated reason),
// synthetic files in every format/encoding load to the right topology, and malformed files are
// refused with one InvalidInputError/IoError line naming the file.

#include <doctest/doctest.h>

#include "support/test_paths.h"

#include "cutflow/core/errors.h"
#include "cutflow/mesh/load_mesh.h"
#include "cutflow/mesh/mesh_conversion.h"
#include "support/mesh_generators.h"

#include <zlib.h>

#include <unistd.h>
#include <chrono>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <numeric>
#include <random>
#include <string>

using namespace cutflow;
namespace fs = std::filesystem;

namespace {

std::string shared_mesh(const std::string& name) { return cutflow::test::shared_mesh(name); }

/// A per-process scratch directory for written test files.
std::string scratch(const std::string& name) {
  const fs::path dir =
      fs::temp_directory_path() / ("cutflow_loader_test_" + std::to_string(getpid()));
  fs::create_directories(dir);
  return (dir / name).string();
}

std::string write_bytes(const std::string& name, const std::string& bytes) {
  const std::string path = scratch(name);
  std::ofstream out(path, std::ios::binary);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  return path;
}

std::string read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

int total_genus(const MeshReport& r) {
  return std::accumulate(r.genus_per_component.begin(), r.genus_per_component.end(), 0);
}

std::string gzip(const std::string& data) {
  std::string out(compressBound(static_cast<uLong>(data.size())) + 64, '\0');
  z_stream zs{};
  deflateInit2(&zs, Z_DEFAULT_COMPRESSION, Z_DEFLATED, 15 + 16, 8, Z_DEFAULT_STRATEGY);
  zs.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(data.data()));
  zs.avail_in = static_cast<uInt>(data.size());
  zs.next_out = reinterpret_cast<Bytef*>(out.data());
  zs.avail_out = static_cast<uInt>(out.size());
  deflate(&zs, Z_FINISH);
  out.resize(zs.total_out);
  deflateEnd(&zs);
  return out;
}

// --- the tetrahedron in every format -------------------------------------------------------
const double kTetV[4][3] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
const int kTetF[4][3] = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};

template <class T>
void put(std::string& s, T v, bool big_endian) {
  char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  if (big_endian) std::reverse(b, b + sizeof(T));  // host is little endian (x86/arm64)
  s.append(b, sizeof(T));
}

std::string tet_ply_binary(bool big_endian) {
  // Extra vertex property (double nx), an extra element, and an extra list on faces: all must
  // be skipped correctly.
  std::string s = std::string("ply\nformat ") +
                  (big_endian ? "binary_big_endian" : "binary_little_endian") +
                  " 1.0\ncomment test\nelement vertex 4\nproperty double x\nproperty float y\n"
                  "property double nx\nproperty int z\nelement extra 2\nproperty list uchar "
                  "float stuff\nelement face 4\nproperty list uchar uint vertex_indices\n"
                  "property list int float texcoord\nend_header\n";
  for (const auto& v : kTetV) {
    put<double>(s, v[0], big_endian);
    put<float>(s, static_cast<float>(v[1]), big_endian);
    put<double>(s, 7.0, big_endian);
    put<std::int32_t>(s, static_cast<std::int32_t>(v[2]), big_endian);
  }
  for (int e = 0; e < 2; ++e) {
    put<std::uint8_t>(s, 2, big_endian);
    put<float>(s, 1.f, big_endian);
    put<float>(s, 2.f, big_endian);
  }
  for (const auto& f : kTetF) {
    put<std::uint8_t>(s, 3, big_endian);
    for (int k : f) put<std::uint32_t>(s, static_cast<std::uint32_t>(k), big_endian);
    put<std::int32_t>(s, 1, big_endian);
    put<float>(s, 0.5f, big_endian);
  }
  return s;
}

std::string tet_ply_ascii() {
  std::string s =
      "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n"
      "property float z\nproperty uchar red\nelement face 4\nproperty list uchar int "
      "vertex_index\nend_header\n";
  for (const auto& v : kTetV)
    s += std::to_string(v[0]) + " " + std::to_string(v[1]) + " " + std::to_string(v[2]) + " 255\n";
  for (const auto& f : kTetF)
    s += "3 " + std::to_string(f[0]) + " " + std::to_string(f[1]) + " " + std::to_string(f[2]) +
         "\n";
  return s;
}

std::string tet_stl_binary(std::uint32_t claimed = 4) {
  std::string s(80, ' ');
  s.replace(0, 5, "solid");  // a binary STL may start with "solid": size decides
  put<std::uint32_t>(s, claimed, false);
  for (const auto& f : kTetF) {
    for (int k = 0; k < 3; ++k) put<float>(s, 0.f, false);  // normal, ignored
    for (int c : f)
      for (int d = 0; d < 3; ++d) put<float>(s, static_cast<float>(kTetV[c][d]), false);
    put<std::uint16_t>(s, 0, false);
  }
  return s;
}

std::string tet_stl_ascii() {
  std::string s = "solid tet\n";
  for (const auto& f : kTetF) {
    s += "  facet normal 0 0 0\n    outer loop\n";
    for (int c : f)
      s += "      vertex " + std::to_string(kTetV[c][0]) + " " + std::to_string(kTetV[c][1]) + " " +
           std::to_string(kTetV[c][2]) + "\n";
    s += "    endloop\n  endfacet\n";
  }
  return s + "endsolid tet\n";
}

std::string tet_off() {
  std::string s = "OFF\n# comment\n4 4 6\n";
  for (const auto& v : kTetV)
    s += std::to_string(v[0]) + " " + std::to_string(v[1]) + " " + std::to_string(v[2]) + "\n";
  for (const auto& f : kTetF)
    s += "3 " + std::to_string(f[0]) + " " + std::to_string(f[1]) + " " + std::to_string(f[2]) +
         " 255 0 0\n";
  return s;
}

void check_tet(const LoadResult& r) {
  CHECK(r.report.vertices == 4);
  CHECK(r.report.faces == 4);
  CHECK(r.report.edges == 6);
  CHECK(r.report.components == 1);
  CHECK(r.report.boundary_loops == 0);
  CHECK(total_genus(r.report) == 0);
  CHECK(r.report.total_repairs() == 0);
  CHECK(CGAL::is_triangle_mesh(r.mesh));
}

/// Checks an InvalidInputError whose single-line message names the file and contains `what`.
void check_refused(const std::string& path, const std::string& what,
                   const LoadOptions& options = {}) {
  CAPTURE(path);
  bool thrown = false;
  const auto start = std::chrono::steady_clock::now();
  try {
    load_mesh(path, options);
  } catch (const InvalidInputError& e) {
    thrown = true;
    const std::string msg = e.what();
    CAPTURE(msg);
    CHECK(msg.find(path) == 0);
    CHECK(msg.find('\n') == std::string::npos);
    CHECK(msg.find(what) != std::string::npos);
  }
  CHECK(thrown);
  // Garbage must be refused quickly, never by a long scan or a huge allocation.
  CHECK(std::chrono::steady_clock::now() - start < std::chrono::seconds(2));
}

}  // namespace

// === the shared mesh collection ===========================================================

namespace {

struct Expected {
  const char* file;
  long V, F;  // -1: not checked (repairs change the counts)
  int genus;  // -1: not checked
  int boundary_loops;
  const char* repair;  // a repair that must be reported (nullptr: none at all)
};

// From ../shared/meshes/MANIFEST.md. Clean meshes keep their counts exactly.
const Expected kExpected[] = {
    {"spot.obj", 2930, 5856, 0, 0, nullptr},
    {"bob_torus.ply", 250, 500, 1, 0, nullptr},
    {"bunny_watertight.obj", 34835, 69666, 0, 0, nullptr},
    {"armadillo.obj", 43243, 86482, 0, 0, nullptr},
    {"fertility.off", 4494, 9000, 4, 0, nullptr},
    {"kitten.obj", 53123, 106246, 1, 0, nullptr},
    {"hand.off", 1197, 2390, 0, 0, nullptr},
    {"sphere966.off", 926, 1848, 0, 0, nullptr},
    {"man.off", 17495, 34986, 0, 0, nullptr},
    {"male_body_f10000.obj", 5094, 10000, 0, 1, nullptr},
    {"hand_yaron_f10000.obj", 5213, 10000, 0, 1, nullptr},
    {"feline_half.obj", 10264, 20532, 2, 0, nullptr},
    {"face_bff.obj", 17157, 34144, 0, 1, nullptr},
    {"punctured_torus.obj", 4599, 9184, 1, 1, nullptr},
    {"hemisphere.obj", 2051, 4000, 0, 1, nullptr},
    {"decimated_knight.off", 502, 1000, 0, 0, nullptr},
    {"trefoil.obj", 4000, 8000, 1, 0, nullptr},
    {"ship_DTC.stl.gz", 58033, 116062, 0, 0, nullptr},
    {"blobby_3cc.off", 1820, 3417, 0, 4, nullptr},  // legit: open, 3 components, no defect
    {"dragon_100k.ply", -1, -1, -1, -1, "removed_duplicate_faces"},
    {"stanford_bunny_scan.obj", 35947 - 1113, 69451, 0, 5, "removed_unreferenced_vertices"},
    {"teapot.obj", -1, -1, -1, -1, "merged_duplicate_vertices"},
    {"truck.obj", -1, -1, -1, -1, "split_nonmanifold_edges"},
    {"inverted_triangles.obj", 12577, 24685, 0, 6, "reoriented_faces"},
    {"hourglass_ico.obj", -1, 40, -1, -1, "split_nonmanifold_vertices"},
    {"triple_vierbein.obj", -1, -1, -1, -1, "split_nonmanifold_edges"},
    {"chair.off", -1, -1, -1, -1, "merged_duplicate_vertices"},
    {"elephant_with_holes.off", -1, 4463, -1, -1, "merged_duplicate_vertices"},
    {"pig.stl", -1, 16848, -1, -1, "split_nonmanifold_vertices"},
    {"degtri_sliding.off", -1, 4, -1, -1, "removed_zero_area_faces"},
    {"zero_area_triangle.stl", -1, 13, -1, -1, "removed_zero_area_faces"},
    {"spider.obj", -1, -1, -1, -1, "merged_duplicate_vertices"},
    {"oak_chair.obj", -1, -1, -1, -1, "split_nonmanifold_edges"},
    {"peterbilt_truck.obj", -1, -1, -1, -1, "removed_duplicate_faces"},
    {"ogre.obj", -1, -1, -1, -1, "merged_duplicate_vertices"},
    {"artdemo_nonmanifold.obj", -1, -1, -1, -1, "split_nonmanifold_edges"},
    {"optcuts_48_zero_area.obj", -1, -1, -1, -1, "removed_zero_area_faces"},
    {"ultimaker_robot_support.stl", -1, 187974, -1, -1, "split_nonmanifold_vertices"},
    {"motorbike.obj", -1, -1, -1, -1, "removed_duplicate_faces"},
};

void check_shared_mesh(const Expected& e) {
  const std::string path = shared_mesh(e.file);
  CAPTURE(path);
  const LoadResult r = load_mesh(path);
  const MeshReport& rep = r.report;
  CAPTURE(rep.to_json());
  CHECK(CGAL::is_valid_polygon_mesh(r.mesh));
  CHECK(CGAL::is_triangle_mesh(r.mesh));
  CHECK_FALSE(r.mesh.has_garbage());
  CHECK(rep.vertices == static_cast<long>(r.mesh.number_of_vertices()));
  CHECK(rep.faces == static_cast<long>(r.mesh.number_of_faces()));
  CHECK(rep.genus_per_component.size() == static_cast<std::size_t>(rep.components));
  for (int g : rep.genus_per_component) CHECK(g >= 0);
  if (e.V >= 0) CHECK(rep.vertices == e.V);
  if (e.F >= 0) CHECK(rep.faces == e.F);
  if (e.genus >= 0) CHECK(total_genus(rep) == e.genus);
  if (e.boundary_loops >= 0) CHECK(rep.boundary_loops == e.boundary_loops);
  if (e.repair)
    CHECK(rep.repairs.count(e.repair) == 1);
  else
    CHECK(rep.total_repairs() == 0);
  // The report's JSON must at least be one object.
  const std::string json = rep.to_json();
  CHECK(json.front() == '{');
  CHECK(json.back() == '}');
}

}  // namespace

TEST_CASE("load_mesh: every shared mesh up to 5 MB loads with its repairs reported" *
          doctest::test_suite("slow")) {
  for (const Expected& e : kExpected) {
    const std::string path = shared_mesh(e.file);
    REQUIRE_MESSAGE(fs::exists(path), path);
    if (fs::file_size(path) > 5'000'000) continue;  // see the "large" test below
    check_shared_mesh(e);
  }
}

// About 10 s on a loaded 2-core machine, so it runs by default (no doctest::skip()).
TEST_CASE("load_mesh: large shared meshes (> 5 MB) load" * doctest::test_suite("slow")) {
  for (const Expected& e : kExpected) {
    const std::string path = shared_mesh(e.file);
    if (fs::exists(path) && fs::file_size(path) > 5'000'000) check_shared_mesh(e);
  }
}

TEST_CASE("load_mesh: the shared collection is complete" * doctest::test_suite("slow")) {
  // Every mesh listed in the folder is covered by the table above (or is moebius.obj).
  long files = 0;
  for (const auto& entry : fs::directory_iterator(cutflow::test::shared_mesh_dir())) {
    const std::string name = entry.path().filename().string();
    if (name == "MANIFEST.md") continue;
    ++files;
    bool listed = name == "moebius.obj";
    for (const Expected& e : kExpected) listed = listed || name == e.file;
    CHECK_MESSAGE(listed, name);
  }
  CHECK(files == 40);
}

TEST_CASE("load_mesh: moebius.obj is refused as non-orientable") {
  check_refused(cutflow::test::bundled_mesh("moebius.obj"), "non-orientable");
}

TEST_CASE("load_mesh: stanford bunny scan reports its unreferenced vertices" *
          doctest::test_suite("slow")) {
  const LoadResult r = load_mesh(shared_mesh("stanford_bunny_scan.obj"));
  CHECK(r.report.repairs.at("removed_unreferenced_vertices") == 1113);
  CHECK(r.report.input_vertices == 35947);
}

// === every format and encoding ==============================================================

TEST_CASE("load_mesh: tetrahedron in OFF, ascii PLY, binary PLY (LE/BE), STL (ascii/binary)") {
  check_tet(load_mesh(write_bytes("tet.off", tet_off())));
  check_tet(load_mesh(write_bytes("tet_ascii.ply", tet_ply_ascii())));
  check_tet(load_mesh(write_bytes("tet_le.ply", tet_ply_binary(false))));
  check_tet(load_mesh(write_bytes("tet_be.ply", tet_ply_binary(true))));
  check_tet(load_mesh(write_bytes("tet_bin.stl", tet_stl_binary())));
  check_tet(load_mesh(write_bytes("tet_ascii.stl", tet_stl_ascii())));
}

TEST_CASE("load_mesh: gzipped files are detected by magic bytes") {
  const LoadResult a = load_mesh(write_bytes("tet.ply.gz", gzip(tet_ply_binary(true))));
  check_tet(a);
  CHECK(a.report.format == "ply.gz");
  // Detection is by content, not by name.
  const LoadResult b = load_mesh(write_bytes("tet_gz.off", gzip(tet_off())));
  check_tet(b);
  CHECK(b.report.format == "off.gz");
}

TEST_CASE("load_mesh: OBJ quads, slash forms and negative indices") {
  const std::string cube =
      "# cube\nmtllib x.mtl\no cube\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n"
      "v 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\nvt 0 0\nvn 0 0 1\ns off\nusemtl m\n"
      "f 1/1 4/1 3/1 2/1\n"
      "f 5//1 6//1 7//1 8//1\n"
      "f 1/1/1 2/1/1 6/1/1 5/1/1\n"
      "f -6 -5 -1 -2\n"  // 3 4 8 7 relative to the 8 vertices so far
      "f 2 3 7 6\n"
      "f 4 1 5 8\n";
  const LoadResult r = load_mesh(write_bytes("cube.obj", cube));
  CHECK(r.report.vertices == 8);
  CHECK(r.report.faces == 12);
  CHECK(r.report.triangulated_polygons == 6);
  CHECK(total_genus(r.report) == 0);
  CHECK(r.report.boundary_loops == 0);
  CHECK(r.report.total_repairs() == 0);
}

TEST_CASE("load_mesh: a non-convex polygon is ear-clipped, not fanned") {
  // An L-shaped hexagon: a fan from vertex 0 would create a triangle outside the polygon
  // with the wrong orientation; ear clipping gives 4 triangles of total area 3.
  const std::string obj =
      "v 0 0 0\nv 2 0 0\nv 2 1 0\nv 1 1 0\nv 1 2 0\nv 0 2 0\n"
      "f 3 4 5 6 1 2\n";
  const LoadResult r = load_mesh(write_bytes("lshape.obj", obj));
  CHECK(r.report.faces == 4);
  double area = 0;
  for (FaceIndex f : r.mesh.faces()) {
    const HalfedgeIndex h = r.mesh.halfedge(f);
    const Vector3 n = CGAL::cross_product(
        r.mesh.point(r.mesh.target(h)) - r.mesh.point(r.mesh.source(h)),
        r.mesh.point(r.mesh.target(r.mesh.next(h))) - r.mesh.point(r.mesh.source(h)));
    CHECK(n.z() > 0);  // every triangle keeps the polygon's orientation
    area += 0.5 * n.z();
  }
  CHECK(area == doctest::Approx(3.0).epsilon(1e-12));  // exact up to round-off
}

// === repairs ================================================================================

TEST_CASE("load_mesh: a bowtie is split at its pinch vertex, refused without repair") {
  const std::string bowtie = "OFF\n5 2 0\n0 0 0\n1 0 0\n0 1 0\n-1 0 0\n0 -1 0\n3 0 1 2\n3 0 3 4\n";
  const std::string path = write_bytes("bowtie.off", bowtie);
  const LoadResult r = load_mesh(path);
  CHECK(r.report.repairs.count("split_nonmanifold_vertices") == 1);
  CHECK(r.report.vertices == 6);
  CHECK(r.report.faces == 2);
  CHECK(r.report.components == 2);
  CHECK(r.report.boundary_loops == 2);
  LoadOptions strict;
  strict.repair = false;
  check_refused(path, "non-manifold", strict);
}

TEST_CASE("load_mesh: soup defects are repaired and counted") {
  // Tetrahedron + duplicate vertex (5 = copy of 1) used by one face, a duplicate face,
  // a degenerate face, a flipped face, an unreferenced vertex.
  const std::string obj =
      "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nv 1 0 0\nv 9 9 9\n"
      "f 1 3 2\nf 1 5 4\nf 1 3 4\nf 2 3 4\nf 2 3 4\nf 1 1 2\n";
  const std::string path = write_bytes("defects.obj", obj);
  const LoadResult r = load_mesh(path);
  CAPTURE(r.report.to_json());
  CHECK(r.report.repairs.at("merged_duplicate_vertices") == 1);
  CHECK(r.report.repairs.at("removed_duplicate_faces") == 1);
  CHECK(r.report.repairs.at("removed_degenerate_faces") == 1);
  CHECK(r.report.repairs.at("removed_unreferenced_vertices") == 1);
  CHECK(r.report.repairs.at("reoriented_faces") == 1);
  CHECK(r.report.vertices == 4);
  CHECK(r.report.faces == 4);
  CHECK(total_genus(r.report) == 0);
  LoadOptions strict;
  strict.repair = false;
  check_refused(path, "repair disabled", strict);
}

TEST_CASE("load_mesh: small components are removed on request") {
  // A tetrahedron (4 faces) and an octahedron (8 faces), disjoint.
  TriangleMesh oct = test::octahedron();
  std::string off = "OFF\n" + std::to_string(4 + oct.num_vertices()) + " " +
                    std::to_string(4 + oct.num_faces()) + " 0\n";
  for (const auto& v : kTetV)
    off +=
        std::to_string(v[0] + 10) + " " + std::to_string(v[1]) + " " + std::to_string(v[2]) + "\n";
  for (int i = 0; i < oct.num_vertices(); ++i)
    off += std::to_string(oct.V(i, 0)) + " " + std::to_string(oct.V(i, 1)) + " " +
           std::to_string(oct.V(i, 2)) + "\n";
  for (const auto& f : kTetF)
    off += "3 " + std::to_string(f[0]) + " " + std::to_string(f[1]) + " " + std::to_string(f[2]) +
           "\n";
  for (int f = 0; f < oct.num_faces(); ++f)
    off += "3 " + std::to_string(oct.F(f, 0) + 4) + " " + std::to_string(oct.F(f, 1) + 4) + " " +
           std::to_string(oct.F(f, 2) + 4) + "\n";
  const std::string path = write_bytes("two_components.off", off);
  const LoadResult all = load_mesh(path);
  CHECK(all.report.components == 2);
  LoadOptions opt;
  opt.min_component_faces = 5;
  const LoadResult big = load_mesh(path, opt);
  CHECK(big.report.components == 1);
  CHECK(big.report.faces == 8);
  CHECK(big.report.vertices == 6);
  CHECK(big.report.repairs.at("removed_small_components") == 1);
  CHECK_FALSE(big.mesh.has_garbage());
}

// === malformed input ========================================================================

TEST_CASE("load_mesh: truncated binary STL is refused") {
  std::string stl = tet_stl_binary(5856);
  check_refused(write_bytes("trunc.stl", stl),
                "truncated binary STL: header says 5856 triangles but file holds 4");
}

TEST_CASE("load_mesh: NaN and inf coordinates are refused") {
  check_refused(write_bytes("nan.obj", "v 0 0 0\nv 1 nan 0\nv 0 1 0\nf 1 2 3\n"), "non-finite");
  check_refused(write_bytes("inf.off", "OFF\n3 1 0\n0 0 0\n1 inf 0\n0 1 0\n3 0 1 2\n"),
                "non-finite");
  std::string stl = tet_stl_binary();
  const float nanf = std::numeric_limits<float>::quiet_NaN();
  std::memcpy(&stl[84 + 12 + 4], &nanf, 4);
  check_refused(write_bytes("nan.stl", stl), "non-finite");
  check_refused(write_bytes("huge.obj", "v 0 0 1e999\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"),
                "bad vertex coordinate");
}

TEST_CASE("load_mesh: bad indices are refused") {
  const std::string v3 = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
  check_refused(write_bytes("zero.obj", v3 + "f 0 1 2\n"), "face index 0");
  check_refused(write_bytes("range.obj", v3 + "f 1 2 4\n"), "out of range");
  check_refused(write_bytes("relative.obj", v3 + "f -1 -2 -4\n"), "out of range");
  check_refused(write_bytes("garbage_index.obj", v3 + "f 1 2 x\n"), "bad face index");
  check_refused(write_bytes("range.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n"),
                "out of range");
  check_refused(write_bytes("negative.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 -1 2\n"),
                "out of range");
  std::string ply = tet_ply_ascii();
  ply.replace(ply.rfind("3 1 2 3"), 7, "3 1 2 9");
  check_refused(write_bytes("range.ply", ply), "out of range");
}

TEST_CASE("load_mesh: empty, missing and unreadable files are IoErrors") {
  CHECK_THROWS_AS(load_mesh(write_bytes("empty.obj", "")), IoError);
  CHECK_THROWS_AS(load_mesh(scratch("does_not_exist.obj")), IoError);
  CHECK_THROWS_AS(load_mesh(scratch("")), IoError);  // a directory
}

TEST_CASE("load_mesh: random bytes and one-byte files are refused quickly") {
  std::mt19937 rng(12345);
  std::string noise(100000, '\0');
  for (char& c : noise) c = static_cast<char>(rng() & 0xff);
  for (const char* ext : {"obj", "off", "ply", "stl", "bin", "obj.gz"}) {
    check_refused(write_bytes(std::string("random.") + ext, noise), "");
    check_refused(write_bytes(std::string("one.") + ext, "x"), "");
  }
  // Random bytes behind a valid-looking magic line still fail.
  check_refused(write_bytes("random_magic.ply", "ply\n" + noise), "");
  check_refused(write_bytes("random_magic.off", "OFF\n" + noise), "");
  check_refused(write_bytes("random_magic.stl", "solid x\n" + noise), "");
  check_refused(write_bytes("random_magic.obj.gz", "\x1f\x8b" + noise), "gzip");
  check_refused(write_bytes("text_without_faces.obj", "hello world\nthis is not a mesh\n"),
                "no faces");
}

TEST_CASE("load_mesh: lying headers are refused before allocating") {
  check_refused(
      write_bytes("lying.off", "OFF\n2000000000 2000000000 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n"),
      "lying header");
  check_refused(write_bytes("short.off", "OFF\n4 2 0\n0 0 0\n1 0 0\n0 1 0\n1 1 0\n3 0 1 2\n"),
                "lying header or truncated file");
  // Within the byte bound but still short of the promised faces.
  check_refused(write_bytes("short_faces.off",
                            "OFF\n3 3 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n# a long comment to pad "
                            "the file beyond the byte bound of its header\n"),
                "truncated OFF");
  std::string ply = tet_ply_binary(false);
  ply.replace(ply.find("element face 4"), 14, "element face 9");
  check_refused(write_bytes("lying_face.ply", ply), "");
  std::string big = tet_ply_binary(false);
  big.replace(big.find("element vertex 4"), 16, "element vertex 4000000000");
  check_refused(write_bytes("lying_vertex.ply", big), "lying header");
  std::string ascii = tet_ply_ascii();
  ascii.replace(ascii.find("element face 4"), 14, "element face 5");
  check_refused(write_bytes("lying_face_ascii.ply", ascii), "truncated ascii PLY");
  std::string list = tet_ply_binary(false);
  list[list.find("end_header\n") + 11 + 4 * 24 + 2 * 9] =
      static_cast<char>(250);  // face list length
  check_refused(write_bytes("lying_list.ply", list), "");
}

TEST_CASE("load_mesh: truncated gzip is refused" * doctest::test_suite("slow")) {
  const std::string gz = read_bytes(shared_mesh("ship_DTC.stl.gz"));
  REQUIRE(gz.size() > 100000);
  check_refused(write_bytes("truncated.stl.gz", gz.substr(0, 50000)), "truncated gzip");
  const std::string small = gzip(tet_off());
  check_refused(write_bytes("truncated_small.off.gz", small.substr(0, small.size() - 10)), "gzip");
}

TEST_CASE("load_mesh: truncated text files are refused") {
  std::string stl = tet_stl_ascii();
  check_refused(write_bytes("trunc_ascii.stl", stl.substr(0, stl.size() / 2)),
                "truncated ASCII STL");
  check_refused(write_bytes("no_endsolid.stl", stl.substr(0, stl.find("endsolid"))), "endsolid");
  check_refused(write_bytes("no_end_header.ply", "ply\nformat ascii 1.0\nelement vertex 3\n"),
                "end_header");
}

// === reports and conversions ================================================================

TEST_CASE("mesh_report: JSON escapes strings and is one object") {
  MeshReport r;
  r.path = "we\"ird\\name\n.obj";
  r.warnings = {"tab\there"};
  r.repairs["merged_duplicate_vertices"] = 3;
  const std::string json = r.to_json();
  CHECK(json.find("we\\\"ird\\\\name\\n.obj") != std::string::npos);
  CHECK(json.find("tab\\there") != std::string::npos);
  CHECK(json.find('\n') == std::string::npos);
  CHECK(json.front() == '{');
  CHECK(json.back() == '}');
  CHECK(r.total_repairs() == 3);
  CHECK(r.to_text().find("merged_duplicate_vertices: 3") != std::string::npos);
}

TEST_CASE("mesh_conversion: to_triangle_mesh and to_surface_mesh round-trip") {
  const LoadResult r = load_mesh(cutflow::test::bundled_mesh("bob_torus.ply"));
  const TriangleMesh tm = to_triangle_mesh(r.mesh);
  CHECK(tm.num_vertices() == 250);
  CHECK(tm.num_faces() == 500);
  const Mesh back = to_surface_mesh(tm);
  CHECK(back.number_of_faces() == 500);
  CHECK(CGAL::is_valid_polygon_mesh(back));
  const TriangleMesh again = to_triangle_mesh(back);
  CHECK(again.F == tm.F);
  CHECK(again.V == tm.V);
  // A face CGAL cannot add (a third face on one edge) is a TopologyError.
  TriangleMesh fin;
  fin.V.resize(5, 3);
  fin.V << 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, -1, 0, 0, 0, 1;
  fin.F.resize(3, 3);
  fin.F << 0, 1, 2, 1, 0, 3, 0, 1, 4;
  CHECK_THROWS_AS(to_surface_mesh(fin), TopologyError);
  fin.F(0, 0) = 7;
  CHECK_THROWS_AS(to_surface_mesh(fin), InvalidInputError);
}

TEST_CASE("load_mesh: the malformed files in test/data are refused") {
  const std::string dir = CUTFLOW_TEST_DATA_DIR;
  check_refused(dir + "/bad_index_zero.obj", "face index 0");
  check_refused(dir + "/bad_index_out_of_range.obj", "out of range");
  check_refused(dir + "/nan_coordinate.obj", "non-finite");
  check_refused(dir + "/lying_header.off", "lying header");
  check_refused(dir + "/lying_header_face_count.ply", "");
  LoadOptions strict;
  strict.repair = false;
  check_refused(dir + "/bowtie_nonmanifold_vertex.off", "non-manifold", strict);
  const LoadResult r = load_mesh(dir + "/bowtie_nonmanifold_vertex.off");
  CHECK(r.report.repairs.at("split_nonmanifold_vertices") == 1);
}
