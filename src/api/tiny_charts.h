#pragma once
// Internal to src/api (not installed): tiny charts at the end of a distortion target search.

#include "cutflow/cutflow.h"
#include "cutflow/flow/multi_region_flow.h"

#include <functional>
#include <string>

namespace cutflow::api {

/// A chart under this fraction of the surface area is tiny (issue 15: "no chart under 0.5% of
/// the surface area unless the shape demands it").
constexpr double kTinyChartArea = 0.005;

/// \brief After a distortion target search that met D: every patch of the chosen state under
/// `max_area` of the surface (smallest first, at most 8 tries) is handed to its neighbours and
/// the result flattened again (`flatten_again`, which drops the old flattening, its cut
/// polylines and warnings, and fills `result` anew); the hand-over is kept when
/// the flattened mean |log area| stays <= D, else undone (`result` and the flow's state back).
/// A kept patch is one the shape demands: without it D is missed. With a hand-over kept, the
/// state is one more record (`on_record`), the one written. Returns report.json's
/// distortion_target.tiny_charts object and sets `flattened` to the final value.
std::string hand_over_tiny_charts(Result& result, MultiRegionFlow& flow, double D, double max_area,
                                  const std::function<void(MultiRegionFlow&)>& flatten_again,
                                  const std::function<void(const MultiRegionRecord&)>& on_record,
                                  double& flattened);

}  // namespace cutflow::api
