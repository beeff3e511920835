#pragma once
// Internal to src/api (not installed): Options::output_on "input" -- the UVs of the flow
// surface's charts carried over to the input's charts, as FlattenOptions::alternative_map.
//
// Why: on a coarse input (a CAD mesh of slivers) the input's own flattening of a chart can be
// far more distorted than the flow surface's flattening of the same region (truck.obj: a 40-face
// input chart at mean |log area| 0.299, its 580-face remeshed counterpart 0.014). The remeshed
// chart's map read at the input's vertices is a map of the input chart too; flatten_cut() keeps
// it where it is injective and less distorted (prefer_alternative_map()).
// Measured (truck.obj, --remesh auto, the defaults): 28 of 591 input charts take it, 408 have a
// counterpart; mean |log area| on the input 0.0525 -> 0.0446 (0.0310 on the remeshed surface).
// Most candidates flip or overlap (the input chart runs across a seam the flow
// surface's chart was cut or split along: its disk is cut elsewhere) or are more distorted: the
// fine map read only at the coarse vertices is not the best map of the coarse faces (a cap in
// the test: 0.371 carried, 0.341 its own, 0.308 the fine map).

#include "cutflow/flatten/flatten_cut.h"
#include "cutflow/geometry/closest_point.h"

#include <memory>
#include <vector>

namespace cutflow::api {

class CarriedUv {
 public:
  /// \param from the flattening of the flow's cut (3D in the same units as the charts asked
  ///        for); kept by reference: it must outlive this object
  explicit CarriedUv(const FlattenResult& from);

  /// \brief The chart of `from` a chart of the input corresponds to: among those of the same
  /// side (region), the one holding the closest points of most of its area (face centroids,
  /// weighted by face area); -1 if none.
  int matched_chart(const Chart& chart) const;

  /// \brief chart.disk's vertices mapped to their closest points on matched_chart()'s disk and
  /// given the UV interpolated there (barycentric), #V_disk×2; empty when nothing matched.
  Eigen::MatrixX2d operator()(const Chart& chart) const;

 private:
  const FlattenResult& from_;
  std::vector<int> chart_of_face_;         // face of the merged disks -> chart of from_
  std::unique_ptr<ClosestPointTree> all_;  // every chart's disk, merged
  mutable std::vector<std::unique_ptr<ClosestPointTree>> per_chart_;  // built when matched
};

}  // namespace cutflow::api
