#pragma once
/// \file multi_level_set.h
/// \brief N-region level sets (paper App. A, after Losasso et al. 2006): a #V×N matrix φ whose
/// column k is the signed distance to the boundary of region Ω_k, negative inside Ω_k.
///
/// A vertex belongs to the region of its smallest entry (ties go to the lowest index). After
/// project_level_set() exactly one entry per row is negative, so "φ_k < 0" and "label = k" agree.

#include "cutflow/cut/extract_multi_cut_mesh.h"  // region_labels
#include "cutflow/geometry/triangle_mesh.h"
#include "cutflow/redistance/redistance.h"

#include <string>
#include <vector>

namespace cutflow {

/// \brief Losasso projection (§3.1): from each row subtract the mean of its two smallest entries,
/// so the smallest becomes negative and every other entry non-negative. An exact tie of the two
/// smallest is resolved towards the lower index by making its entry the tiniest negative normal
/// double, so that every vertex has exactly one negative entry.
/// \note Preserves region_labels(phi). With N = 1 the column is made −|φ| (one region everywhere).
void project_level_set(Eigen::MatrixXd& phi);

/// \brief Signed distances from a labelling: column k is −d inside region k and +d outside, d
/// the fast-marching distance from the label boundary. The boundary of region k is taken at the
/// midpoints of edges whose end labels differ in "is k", so both ends are seeded with half the
/// edge length (the smallest over such edges). Where no seed of region k is reachable (a
/// component entirely inside or outside Ω_k) the value is ∓(sum of all edge lengths), larger
/// than any geodesic distance. The result is projected (project_level_set()).
/// \param labels #V region indices in [0, num_regions)
/// \throws InvalidInputError if labels has the wrong size or an index is out of range.
Eigen::MatrixXd level_set_from_labels(const TriangleMesh& tm, const std::vector<int>& labels,
                                      int num_regions);

/// \brief Redistances every column (redistance() of each φ_k, which keeps the values at vertices
/// next to ∂Ω_k), with the Losasso projection before (so the signs of φ_k equal the labels) and
/// after (so exactly one entry stays negative). Labels are unchanged. Columns of empty regions
/// are only projected.
/// \throws InvalidInputError if phi has non-finite values or the wrong number of rows.
Eigen::MatrixXd redistance_multi(const TriangleMesh& tm, const Eigen::MatrixXd& phi,
                                 const FastMarchingOptions& options = {});
/// \brief The same with the mesh's adjacency built once (the flows' path); the columns are
/// spread over the cores, with results independent of the thread count.
Eigen::MatrixXd redistance_multi(const Redistancer& redistancer, const Eigen::MatrixXd& phi,
                                 const FastMarchingOptions& options = {});

/// \brief Removes islands below the mesh resolution: every connected set of equally labelled
/// vertices (joined by edges) whose vertex dual areas sum to less than `min_area` and that
/// borders another region is handed to its neighbours. Each of its vertices moves to the region
/// of its second smallest entry (φ_k is raised above it), then the rows are projected
/// (project_level_set()). Values are not redistanced here.
/// \returns the number of islands removed.
int remove_small_islands(const TriangleMesh& tm, Eigen::MatrixXd& phi, double min_area);

/// \brief remove_small_islands() for many calls on one mesh (the flows call it every step): the
/// vertex adjacency and dual areas are built once.
class IslandRemover {
 public:
  explicit IslandRemover(const TriangleMesh& tm);
  int remove(Eigen::MatrixXd& phi, double min_area) const;

 private:
  Eigen::VectorXd area_;          // vertex dual areas
  std::vector<int> start_, nbr_;  // vertex adjacency, CSR
};

/// \brief Parses a multi-region initialization spec and evaluates it on `tm` (input units).
/// Each spec yields vertex labels, turned into signed distances by level_set_from_labels():
///  - `normals:K` — K clusters of area-weighted vertex normals: K well-spread centres by
///    farthest-point sampling on the normal sphere (starting from vertex 0's normal), assignment
///    by largest dot product, 5 Lloyd iterations (area-weighted mean normal per cluster), then
///    two passes of a 1-ring majority vote on the labels (removes single-vertex islands).
///  - `random:K[,SEED]` — K distinct seed vertices drawn with std::mt19937(SEED) (default 0;
///    index = draw mod #V), then the geodesic Voronoi diagram by fast marching.
///  - `meancurv:K` — signed mean curvature H = n·(L X)/(2𝒜) smoothed by one backward-Euler heat
///    step (W_V + c L)H = W_V H₀ with c = (5 h)² (h the mean edge length), cut into K bands of
///    equal vertex count.
///  - `patch:X,Y,Z,R` — region 0 is the geodesic disk of radius R (input units) around the vertex
///    nearest to (X, Y, Z); region 1 the rest.
///  - `labels:FILE` — one integer ≥ 0 per line, per vertex (#V lines) or per face (#F lines; a
///    vertex takes its incident faces' most frequent label, ties to the lowest); N = max + 1.
/// K must be in [2, min(#V, 256)]. Deterministic for a given spec.
/// \returns #V×N projected signed distances (N = K, 2 for patch).
/// \throws ArgumentError on an unknown or malformed spec; IoError if a labels file cannot be read.
Eigen::MatrixXd initial_multi_level_set(const TriangleMesh& tm, const std::string& spec);

/// \brief The two-region level set φ (region 0 where φ < 0) as the #V×2 pair [φ, −φ] the flow
/// takes (the plane inits, initial_level_set()).
Eigen::MatrixXd two_region_level_sets(const Eigen::VectorXd& phi);

}  // namespace cutflow
