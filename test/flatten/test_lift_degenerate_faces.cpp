#include <doctest/doctest.h>

#include "cutflow/flatten/flatten_disk.h"
#include "cutflow/flatten/lift_degenerate_faces.h"

#include <limits>

using namespace cutflow;

namespace {

using Vec2 = Eigen::Vector2d;

TriangleMesh mesh(const std::vector<Eigen::Vector3d>& v, const std::vector<Eigen::Vector3i>& f) {
  TriangleMesh tm;
  tm.V.resize(static_cast<Eigen::Index>(v.size()), 3);
  tm.F.resize(static_cast<Eigen::Index>(f.size()), 3);
  for (size_t i = 0; i < v.size(); ++i) tm.V.row(static_cast<Eigen::Index>(i)) = v[i].transpose();
  for (size_t i = 0; i < f.size(); ++i) tm.F.row(static_cast<Eigen::Index>(i)) = f[i].transpose();
  return tm;
}

Vec2 at(const Eigen::MatrixX2d& uv, int v) { return uv.row(v).transpose(); }

int unsafe_faces(const TriangleMesh& tm, const Eigen::MatrixX2d& uv) {
  int n = 0;
  for (int f = 0; f < tm.num_faces(); ++f)
    n += !uv_area_is_safe(at(uv, tm.F(f, 0)), at(uv, tm.F(f, 1)), at(uv, tm.F(f, 2)));
  return n;
}

bool boundary_simple(const Eigen::MatrixX2d& uv, const std::vector<int>& loop) {
  Eigen::MatrixX2d p(static_cast<Eigen::Index>(loop.size()), 2);
  for (size_t i = 0; i < loop.size(); ++i) p.row(static_cast<Eigen::Index>(i)) = uv.row(loop[i]);
  return polygon_is_simple(p);
}

}  // namespace

TEST_CASE("uv_area_is_safe: counter-clockwise with an area no reader's rounding can flip") {
  const Vec2 o(1e5, -3e5);
  CHECK(uv_area_is_safe(o, o + Vec2(1, 0), o + Vec2(0, 1)));
  CHECK_FALSE(uv_area_is_safe(o, o + Vec2(0, 1), o + Vec2(1, 0)));        // clockwise
  CHECK_FALSE(uv_area_is_safe(o, o + Vec2(1, 0), o + Vec2(2, 0)));        // on one line
  CHECK_FALSE(uv_area_is_safe(o, o, o));                                  // a point
  CHECK_FALSE(uv_area_is_safe(o, o + Vec2(700, 0), o + Vec2(1, 1e-12)));  // 7e-16·ℓ²
  CHECK(uv_area_is_safe(o, o + Vec2(700, 0), o + Vec2(1, 1e-7)));
}

// peterbilt_truck's case: a sliver ear along a straight chart boundary (its tip has no other face),
// laid out at coordinates of ~1e5, where its corners ended on one line.
TEST_CASE("lift_degenerate_faces: a sliver ear on the boundary moves its tip off the line only") {
  const TriangleMesh tm = mesh({{0, 0, 0}, {1, -1e-9, 0}, {2, 0, 0}, {2, 1, 0}, {0, 1, 0}},
                               {{0, 1, 2}, {0, 2, 3}, {0, 3, 4}});
  const std::vector<int> loop = {0, 1, 2, 3, 4};
  const Vec2 offset(123456.789, 98765.4321);
  Eigen::MatrixX2d uv(5, 2);
  for (int v = 0; v < 5; ++v) uv.row(v) = (tm.V.row(v).head<2>().transpose() + offset).transpose();
  uv(1, 1) = offset.y();  // the tip on the line through its neighbours: area 0
  REQUIRE(unsafe_faces(tm, uv) == 1);
  const Eigen::MatrixX2d before = uv;

  const LiftResult r = lift_degenerate_faces(tm, loop, uv);
  CHECK(r.unsafe_before == 1);
  CHECK(r.lifted == 1);
  CHECK(r.left == 0);
  CHECK(unsafe_faces(tm, uv) == 0);
  CHECK(boundary_simple(uv, loop));
  // Moved straight off the line by the height that gives the ear its 3D area (1e-9), no more.
  CHECK(uv(1, 0) == before(1, 0));
  CHECK(before(1, 1) - uv(1, 1) == doctest::Approx(1e-9).epsilon(1e-3));
  for (int v : {0, 2, 3, 4}) CHECK(uv.row(v) == before.row(v));
}

// peterbilt_truck's one-face charts: a face of zero 3D area, two corners at one point.
TEST_CASE("lift_degenerate_faces: a face of zero area with two corners at one point") {
  const TriangleMesh tm = mesh({{0, 0, 0}, {1.955, 0, 0}, {1.955, 0, 0}}, {{0, 1, 2}});
  Eigen::MatrixX2d uv(3, 2);
  uv << 1e5, 2e5, 1e5 + 1.955, 2e5, 1e5 + 1.955, 2e5;
  const LiftResult r = lift_degenerate_faces(tm, {0, 1, 2}, uv);
  CHECK(r.lifted == 1);
  CHECK(r.left == 0);
  CHECK(unsafe_faces(tm, uv) == 0);
  // The least lift, kLiftAreaRatio of the longest edge squared, would be a height below the
  // coordinates' last place (2.9e-11 at 2e5), so 2 ε × the coordinates instead.
  const Vec2 a = at(uv, 1) - at(uv, 0), b = at(uv, 2) - at(uv, 0);
  const double height = 2 * std::numeric_limits<double>::epsilon() * (2e5 + 1.955);
  CHECK(0.5 * (a.x() * b.y() - a.y() * b.x()) == doctest::Approx(0.5 * 1.955 * height));
}

// An interior vertex dragged onto a boundary edge's line: lifting the face must keep its three
// neighbours counter-clockwise and the boundary simple, whichever corner moves.
TEST_CASE("lift_degenerate_faces: a face lifted without spoiling its neighbours") {
  const TriangleMesh tm = mesh({{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0.5, 0.01, 0}},
                               {{0, 1, 4}, {1, 2, 4}, {2, 3, 4}, {3, 0, 4}});
  const std::vector<int> loop = {0, 1, 2, 3};
  Eigen::MatrixX2d uv(5, 2);
  uv << 0, 0, 1, 0, 1, 1, 0, 1, 0.5, 0;
  REQUIRE(unsafe_faces(tm, uv) == 1);
  const LiftResult r = lift_degenerate_faces(tm, loop, uv);
  CHECK(r.lifted == 1);
  CHECK(unsafe_faces(tm, uv) == 0);
  CHECK(boundary_simple(uv, loop));
  // The target is the face's 3D area (0.005) in the chart's scale (≈ 1): the move is ~0.01.
  double moved = 0;
  const Eigen::MatrixX2d start =
      (Eigen::MatrixX2d(5, 2) << 0, 0, 1, 0, 1, 1, 0, 1, 0.5, 0).finished();
  for (int v = 0; v < 5; ++v) moved = std::max(moved, (uv.row(v) - start.row(v)).norm());
  CHECK(moved < 0.05);
}

// Safe faces are left exactly as they are.
TEST_CASE("lift_degenerate_faces: a map without unsafe faces is unchanged") {
  const TriangleMesh tm =
      mesh({{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}}, {{0, 1, 2}, {0, 2, 3}});
  Eigen::MatrixX2d uv(4, 2);
  uv << 5e4, 5e4, 5e4 + 1, 5e4, 5e4 + 1, 5e4 + 1, 5e4, 5e4 + 1;
  const Eigen::MatrixX2d before = uv;
  const LiftResult r = lift_degenerate_faces(tm, {0, 1, 2, 3}, uv);
  CHECK(r.unsafe_before == 0);
  CHECK(uv == before);
}

// peterbilt_truck's chart 637 at a39fe98, as laid out: a fan of four slivers around vertex 0, all
// six corners within 3e-9 of one line 500 units long at y ≈ 1.2e5. Face 1 was flipped in
// cut_mesh.obj (area −1.1e-9). Lifting it by its own 3D area spoils face 0 (area 3.8e-11), so
// the lift must step down to a few units in the last place.
TEST_CASE("lift_degenerate_faces: peterbilt_truck's fan of slivers at layout coordinates ~1e5") {
  const TriangleMesh tm = mesh({{-106.6200001, 138.890002, -149.7104919},
                                {-106.6200996, 138.890002, -150.5528066},
                                {-106.6201038, 138.890002, -150.5881717},
                                {-106.678469, 138.8900009, -644.4164263},
                                {-106.6795198, 138.8900008, -653.3069789},
                                {-106.6201086, 138.890002, -150.629242}},
                               {{0, 1, 2}, {0, 2, 3}, {0, 3, 4}, {0, 4, 5}});
  Eigen::MatrixX2d uv(6, 2);
  uv << 6900.3500303666733, 124464.33718449531, 6901.1923451373723, 124464.33718449522,
      6901.2277102349672, 124464.33718449531, 7395.05596828325, 124464.33718449272,
      7403.9465209598793, 124464.33718449782, 6901.2687804678872, 124464.33718449539;
  const std::vector<int> loop = {0, 1, 2, 3, 4, 5};
  const Vec2 e = at(uv, 2) - at(uv, 0), g = at(uv, 3) - at(uv, 0);
  REQUIRE(e.x() * g.y() - e.y() * g.x() < 0);  // flipped as written
  const Eigen::MatrixX2d before = uv;
  const LiftResult r = lift_degenerate_faces(tm, loop, uv);
  CHECK(r.unsafe_before == 1);
  CHECK(r.left == 0);
  CHECK(unsafe_faces(tm, uv) == 0);
  CHECK(boundary_simple(uv, loop));
  CHECK((uv - before).cwiseAbs().maxCoeff() < 1e-9);
}
