#pragma once
/// \file pack_atlas.h
/// \brief A texture atlas (`--uv atlas`): the flattened charts, each turned to its smallest
/// bounding rectangle, scaled by one common factor (a uniform texel density, so relative sizes
/// stay true) and packed into the unit square for a square texture of `resolution` texels,
/// with at least `padding` texels between charts (half of it at the atlas border). The largest
/// common scale that fits is found by bisection over a skyline packing of the rectangles.

#include "cutflow/flatten/flatten_cut.h"

#include <vector>

namespace cutflow {

struct AtlasOptions {
  int resolution = 1024;  ///< texels along each side of the square atlas, 16 … 65536
  int padding = 4;        ///< texels kept free between charts, 0 … resolution / 8
};

/// \brief Where each chart went.
struct Atlas {
  std::vector<Eigen::MatrixX2d> chart_uv;  ///< per chart, per disk vertex, in [0, 1]²
  Eigen::MatrixXd corner_uv;   ///< like FlattenResult::corner_uv, atlas UVs (0 for skipped faces)
  double texels_per_unit = 0;  ///< the common scale: texels per input length unit
  double utilization = 0;      ///< Σ chart area in the atlas / atlas area
  int resolution = 0, padding = 0;
  /// Faces whose atlas UV area rounding could turn ≤ 0, and those lift_degenerate_faces() left so.
  int unsafe_uv_faces = 0, unsafe_uv_faces_left = 0;
};

/// \brief Packs \p result's charts. \throws ArgumentError for a resolution or padding out of
/// range, or a padding that leaves no room for the charts.
Atlas pack_atlas(const FlattenResult& result, const AtlasOptions& options = {});

/// \brief \p result with every chart's UVs (and corner_uv) replaced by the atlas's, e.g. for
/// write_pattern_obj(); metrics and layout fields are left as they were.
FlattenResult with_atlas_uv(const FlattenResult& result, const Atlas& atlas);

}  // namespace cutflow
