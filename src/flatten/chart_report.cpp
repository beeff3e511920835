#include "cutflow/flatten/chart_report.h"

#include "cutflow/core/json_writer.h"

namespace cutflow {

std::string per_chart_json(const FlattenResult& result) {
  JsonWriter j;
  j.begin_array();
  for (size_t c = 0; c < result.charts.size(); ++c) {
    const Chart& ch = result.charts[c];
    const DistortionMetrics& m = ch.metrics;
    j.begin_object();
    j.field("id", static_cast<long>(c)).field("region", ch.side).field("patch", ch.patch);
    j.field("faces", ch.disk.num_faces()).field("area_3d", m.area_3d).field("area_2d", m.area_2d);
    j.field("mean_abs_log_area", m.area_distortion_mean_abs_log);
    j.field("predicted_mean_abs_log_area", ch.predicted_mean_abs_log_area);  // NaN → null
    j.field("boundary_log_area", ch.boundary_log_area);
    j.field("expected_mean_abs_log_area", ch.expected_mean_abs_log_area());  // NaN → null
    j.field("symmetric_dirichlet", m.symmetric_dirichlet_mean);
    j.field("conformal_symmetric_dirichlet", ch.conformal_metrics.symmetric_dirichlet_mean);
    j.field("boundary_length", ch.boundary_length).field("extra_cut_length", ch.extra_cut_length);
    j.field("flipped_triangles", ch.flipped_triangles)
        .field("boundary_overlaps", !ch.boundary_simple);
    j.field("boundary_length_error", ch.boundary_length_error);
    j.field("as_predicted", ch.as_predicted()).field("method", ch.method_name());
    j.field("discrete_conformal", ch.discrete_conformal);
    j.field("discrete_mean_abs_log_area", ch.discrete_mean_abs_log_area);  // NaN → null
    j.field("discrete_conformal_flips", ch.discrete_conformal_flips);
    j.field("untangled_triangles", ch.untangled_triangles)
        .field("untangled_vertices", ch.untangled_vertices);
    if (ch.isometric) j.field("isometric_iterations", ch.isometric_iterations);
    if (!ch.glued_from.empty()) {
      j.key("glued_from").begin_array();
      for (int id : ch.glued_from) j.value(static_cast<long>(id));
      j.end_array();
      j.field("glued_length", ch.glued_length);
    }
    j.end_object();
  }
  j.end_array();
  return j.str();
}

}  // namespace cutflow
