#pragma once
/// \file chart_report.h
/// \brief What happened to every chart of a flat pattern, as JSON (report.json's `per_chart`).

#include "cutflow/flatten/flatten_cut.h"

#include <string>

namespace cutflow {

/// \brief A JSON array, one object per chart in chart order: id, region, patch, faces,
/// area_3d, area_2d, mean_abs_log_area, predicted_mean_abs_log_area (null without a
/// prediction), symmetric_dirichlet, conformal_symmetric_dirichlet (of the conformal map, before
/// an isometric one), boundary_length, extra_cut_length, flipped_triangles, boundary_overlaps,
/// as_predicted, method (Chart::method_name()), discrete_conformal,
/// discrete_mean_abs_log_area, discrete_conformal_flips, untangled_triangles, untangled_vertices
/// and, for an isometric map, isometric_iterations.
/// Lengths and areas in the units of the cut mesh given to flatten_cut().
std::string per_chart_json(const FlattenResult& result);

}  // namespace cutflow
