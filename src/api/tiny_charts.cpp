// Tiny charts (issue 15): "no chart under 0.5% of the surface area unless the shape demands it",
// made testable: a tiny patch is handed to its neighbours unless the flattening then misses D.
// Measured on the default runs (README, "Tiny charts").

#include "tiny_charts.h"

#include "preprocess.h"

#include "cutflow/core/json_writer.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <utility>
#include <vector>

namespace cutflow::api {

std::string hand_over_tiny_charts(Result& result, MultiRegionFlow& flow, double D, double max_area,
                                  const std::function<void(MultiRegionFlow&)>& flatten_again,
                                  const std::function<void(const MultiRegionRecord&)>& on_record,
                                  double& flattened) {
  const double before = flattened;
  struct Kept {
    double area, without;
  };
  std::vector<Kept> kept;
  std::vector<int> tried;  // seeds (lowest vertex) of the patches tried
  int handed = 0;
  const int max_tries = 8;  // one Yamabe solve and one flattening each
  const bool quiet = !result.options.verbose;
  for (int t = 0; t < max_tries; ++t) {
    const std::vector<MultiRegionFlow::Patch> patches = flow.small_patches(max_area);
    const auto next = std::find_if(patches.begin(), patches.end(), [&](const auto& p) {
      return std::find(tried.begin(), tried.end(), p.seed) == tried.end();
    });
    if (next == patches.end()) break;
    const MultiRegionFlow::Patch p = *next;
    tried.push_back(p.seed);
    Result saved = result;
    const Eigen::MatrixXd state = flow.state();
    const MultiRegionRecord r = flow.hand_over_patch(p.seed);
    double without = std::numeric_limits<double>::quiet_NaN();
    if (r.crossings > 0 && std::isfinite(r.E_total)) {
      result.options.verbose = false;  // the tries' flattenings say nothing
      flatten_again(flow);             // a kept hand-over keeps only its own flattening's warnings
      result.options.verbose = !quiet;
      if (result.flattening) without = result.flattening->metrics.area_distortion_mean_abs_log;
    }
    if (without <= D) {
      ++handed, flattened = without;
      continue;
    }
    result = std::move(saved);
    flow.restore_state(state);  // the state the outputs hold
    kept.push_back({p.area, without});
  }
  if (handed > 0) {
    MultiRegionRecord rec = flow.history().back();
    rec.patches_absorbed = handed;
    on_record(rec);
    result.iteration_written = static_cast<int>(result.iterations.size()) - 1;
  }
  JsonWriter j;
  j.begin_object().field("max_area", max_area).field("tried", static_cast<int>(tried.size()));
  j.field("handed_over", handed).field("flattened_before", before);
  j.key("kept").begin_array();
  for (const Kept& k : kept)
    j.begin_object()
        .field("area_fraction", k.area)
        .field("flattened_without", k.without)
        .end_object();
  j.end_array().end_object();
  if (!tried.empty()) {
    char buf[240];
    std::snprintf(buf, sizeof buf,
                  "tiny charts (< %.2g%% of the area): %d of %d handed to their neighbours, %d "
                  "kept (without them max_distortion %g is missed)",
                  100 * max_area, handed, static_cast<int>(tried.size()),
                  static_cast<int>(kept.size()), D);
    say(result.options, buf);
  }
  return j.str();
}

}  // namespace cutflow::api
