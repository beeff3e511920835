// The input boundary, CGAL style: read a polygon soup → repair the soup → check orientability →
// orient → build the halfedge mesh → fix non-manifold vertices → drop tiny components →
// validate → report. With options.repair == false the same steps run as detectors and the
// first defect found is refused instead of repaired.

#include "cutflow/mesh/load_mesh.h"

#include "cutflow/core/errors.h"
#include "polygon_soup.h"

#include <CGAL/Polygon_mesh_processing/connected_components.h>
#include <CGAL/Polygon_mesh_processing/manifoldness.h>
#include <CGAL/Polygon_mesh_processing/orient_polygon_soup.h>
#include <CGAL/Polygon_mesh_processing/polygon_soup_to_polygon_mesh.h>
#include <CGAL/boost/graph/helpers.h>

#include <cmath>
#include <unordered_set>

namespace cutflow {

namespace {

namespace PMP = CGAL::Polygon_mesh_processing;

/// Zero-area threshold relative to the squared bounding-box diagonal (the definition).
constexpr double kZeroAreaRel = 1e-12;

/// Records a repair; when repair is disabled, the defect is refused instead.
class RepairLog {
 public:
  RepairLog(MeshReport& report, bool repair, const std::string& name)
      : report_(report), repair_(repair), name_(name) {}
  void record(const std::string& key, long count, const std::string& defect) {
    if (count <= 0) return;
    if (!repair_)
      throw InvalidInputError(name_ + ": " + std::to_string(count) + " " + defect +
                              " (repair disabled)");
    report_.repairs[key] += count;
  }
  /// A user-requested filter (not a defect), applied even without repair.
  void record_filter(const std::string& key, long count) {
    if (count > 0) report_.repairs[key] += count;
  }

 private:
  MeshReport& report_;
  bool repair_;
  const std::string& name_;
};

// Steps 2-7 on a soup as read (`path` names it in messages).
LoadResult load_soup(internal::PolygonSoup soup, const std::string& path,
                     const LoadOptions& options) {
  LoadResult result;
  MeshReport& report = result.report;
  report.path = path;
  report.format = soup.format;
  report.input_vertices = static_cast<long>(soup.points.size());
  report.input_faces = static_cast<long>(soup.polygons.size());
  report.warnings = soup.warnings;
  RepairLog log(report, options.repair, path);

  // 2. Triangulate: polygons are legal input, not a defect, so this is no repair.
  report.triangulated_polygons = internal::triangulate_polygons(soup);

  // 3. Soup repairs. Order matters: merging points can make faces degenerate or duplicate,
  //    and removing faces can leave points unreferenced.
  log.record("merged_duplicate_vertices", internal::merge_duplicate_points(soup),
             "coincident vertices");
  log.record("removed_degenerate_faces", internal::remove_degenerate_faces(soup),
             "degenerate faces (repeated vertex index)");
  const long zero_area = internal::remove_zero_area_faces(soup, kZeroAreaRel);
  log.record("removed_zero_area_faces", zero_area, "zero-area faces");
  if (zero_area > 0)
    report.warnings.push_back("removed " + std::to_string(zero_area) +
                              " zero-area faces; this may have opened holes");
  log.record("removed_duplicate_faces", internal::remove_duplicate_faces(soup), "duplicate faces");
  log.record("removed_unreferenced_vertices", internal::remove_unreferenced_points(soup),
             "unreferenced vertices");
  if (soup.polygons.empty()) throw InvalidInputError(path + ": no valid faces remain after repair");

  // 4. Orientation: orient_polygon_soup would silently cut a Möbius strip open, so
  //    orientability is decided first on the manifold edges.
  const internal::OrientationAnalysis orient = internal::analyse_orientation(soup);
  if (!orient.is_orientable)
    throw InvalidInputError(path + ": non-orientable surface (face " +
                            std::to_string(orient.conflict_face) +
                            " cannot be oriented consistently with its neighbours)");
  log.record("reoriented_faces", orient.faces_to_flip, "inconsistently oriented faces");
  log.record("split_nonmanifold_edges", orient.nonmanifold_edges, "non-manifold edges");
  const std::size_t points_before = soup.points.size();
  // Reads points/polygons; writes flipped polygons and appends duplicated points wherever an
  // edge or vertex was non-manifold.
  PMP::orient_polygon_soup(soup.points, soup.polygons);
  long split_vertices = static_cast<long>(soup.points.size() - points_before);
  if (!PMP::is_polygon_soup_a_polygon_mesh(soup.polygons))
    throw InvalidInputError(path + ": still not a valid polygon mesh after repair");

  // 5. Build the halfedge mesh.
  Mesh& mesh = result.mesh;
  PMP::polygon_soup_to_polygon_mesh(soup.points, soup.polygons, mesh);
  if (mesh.number_of_faces() != soup.polygons.size())
    throw InvalidInputError(path + ": CGAL refused " +
                            std::to_string(soup.polygons.size() - mesh.number_of_faces()) +
                            " faces while building the mesh");
  // Pinched vertices survive orient_polygon_soup when their fans stay edge-connected elsewhere.
  split_vertices += static_cast<long>(PMP::duplicate_non_manifold_vertices(mesh));
  log.record("split_nonmanifold_vertices", split_vertices, "non-manifold vertices");

  // 6. Tiny components (user thresholds; 0 keeps everything).
  if (options.min_component_faces > 0 || options.min_component_area_fraction > 0) {
    auto fcc = mesh.add_property_map<FaceIndex, std::size_t>("f:cutflow_cc", 0).first;
    const std::size_t ncc = PMP::connected_components(mesh, fcc);
    std::vector<long> faces_in(ncc, 0);
    std::vector<double> area_in(ncc, 0.0);
    double total_area = 0;
    for (FaceIndex f : mesh.faces()) {
      const HalfedgeIndex h = mesh.halfedge(f);
      const double a =
          std::sqrt(CGAL::squared_area(mesh.point(mesh.source(h)), mesh.point(mesh.target(h)),
                                       mesh.point(mesh.target(mesh.next(h)))));
      faces_in[fcc[f]] += 1;
      area_in[fcc[f]] += a;
      total_area += a;
    }
    std::vector<std::size_t> drop;
    long dropped_faces = 0;
    for (std::size_t c = 0; c < ncc; ++c)
      if (faces_in[c] < options.min_component_faces ||
          area_in[c] < options.min_component_area_fraction * total_area) {
        drop.push_back(c);
        dropped_faces += faces_in[c];
      }
    if (drop.size() == ncc)
      throw InvalidInputError(path + ": every component is below the size thresholds");
    if (!drop.empty()) {
      PMP::remove_connected_components(mesh, drop, fcc);
      log.record_filter("removed_small_components", static_cast<long>(drop.size()));
      log.record_filter("removed_small_component_faces", dropped_faces);
    }
    mesh.remove_property_map(fcc);
  }
  // Removing faces can leave isolated vertices behind; they are garbage for every later stage.
  std::vector<VertexIndex> isolated;
  for (VertexIndex v : mesh.vertices())
    if (mesh.is_isolated(v)) isolated.push_back(v);
  for (VertexIndex v : isolated) mesh.remove_vertex(v);
  mesh.collect_garbage();

  // 7. Validate: what later stages rely on.
  if (!CGAL::is_valid_polygon_mesh(mesh))
    throw InvalidInputError(path + ": mesh still invalid after repair");
  if (!CGAL::is_triangle_mesh(mesh))
    throw InvalidInputError(path + ": mesh is not a triangle mesh after triangulation");

  fill_mesh_report(mesh, report);
  return result;
}

}  // namespace

LoadResult load_mesh(const std::string& path, const LoadOptions& options) {
  // 1. Read: the soup as stored (reads bytes, gunzips, parses; throws on malformed input).
  return load_soup(internal::read_polygon_soup(path), path, options);
}

LoadResult load_mesh(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, const std::string& name,
                     const LoadOptions& options) {
  CUTFLOW_CHECK(V.cols() == 3 && F.cols() == 3,
                name + ": expected #V x 3 positions and #F x 3 indices");
  CUTFLOW_CHECK(V.allFinite(), name + ": non-finite vertex coordinates");
  CUTFLOW_CHECK(F.size() == 0 || (F.minCoeff() >= 0 && F.maxCoeff() < V.rows()),
                name + ": face index out of range [0, " + std::to_string(V.rows()) + ")");
  internal::PolygonSoup soup;
  soup.format = "arrays";
  for (Eigen::Index i = 0; i < V.rows(); ++i) soup.points.emplace_back(V(i, 0), V(i, 1), V(i, 2));
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    soup.polygons.push_back({static_cast<std::size_t>(F(f, 0)), static_cast<std::size_t>(F(f, 1)),
                             static_cast<std::size_t>(F(f, 2))});
  if (soup.polygons.empty()) throw InvalidInputError(name + ": no faces");
  return load_soup(std::move(soup), name, options);
}

}  // namespace cutflow
