// Issue 15: "no chart under 0.5% of the surface area unless the shape demands it". At the end of
// a distortion target search each tiny patch is handed to its neighbours unless the flattening
// then misses D (src/api/tiny_charts.h); the ones kept are listed with the distortion without
// them.

#include <doctest/doctest.h>

#include "cutflow/cutflow.h"
#include "support/test_paths.h"

#include <cstdlib>
#include <string>
#include <vector>

using namespace cutflow;

namespace {

// The numbers after every `"key":` in `json`.
std::vector<double> numbers_after(const std::string& json, const std::string& key) {
  std::vector<double> out;
  const std::string k = "\"" + key + "\":";
  for (size_t at = json.find(k); at != std::string::npos; at = json.find(k, at + 1))
    out.push_back(std::strtod(json.c_str() + at + k.size(), nullptr));
  return out;
}

}  // namespace

TEST_CASE("api: at the defaults a tiny chart stays only when D is missed without it" *
          doctest::test_suite("slow")) {
  // Spot at the defaults: 13 charts, one of them the horn tip (0.1% of the area). Measured:
  // handing it over raises the flattened mean |log area| from 0.084 to 0.106 > D = 0.1, so it is
  // kept and listed.
  const Result r = cut_file(test::bundled_spot(), Options{});
  REQUIRE(r.status == "ok");
  REQUIRE(r.flattening);
  REQUIRE(r.options.max_distortion);
  const double D = *r.options.max_distortion;
  CHECK(r.flattening->metrics.area_distortion_mean_abs_log <= D);
  const std::string& json = r.distortion_target_json;
  const size_t at = json.find("\"tiny_charts\":");
  REQUIRE(at != std::string::npos);
  const std::string tiny = json.substr(at);
  const std::vector<double> tried = numbers_after(tiny, "tried");
  const std::vector<double> handed = numbers_after(tiny, "handed_over");
  const std::vector<double> without = numbers_after(tiny, "flattened_without");
  const std::vector<double> kept_area = numbers_after(tiny, "area_fraction");
  REQUIRE(tried.size() == 1);
  REQUIRE(handed.size() == 1);
  CAPTURE(tiny);
  CHECK(tried[0] >= 1);  // the horn tip at least
  CHECK(tried[0] == handed[0] + static_cast<double>(without.size()));
  for (double d : without) CHECK(d > D);  // kept: without it D is missed
  for (double a : kept_area) CHECK(a < 0.005);
  // Every chart under 0.5% of the area left in the output is one of those kept.
  double total = 0;
  for (const auto& c : r.flattening->charts) total += c.metrics.area_3d;
  int tiny_charts = 0;
  for (const auto& c : r.flattening->charts) tiny_charts += c.metrics.area_3d < 0.005 * total;
  CHECK(tiny_charts <= static_cast<int>(without.size()));
  CHECK(without.size() >= 1);  // the horn tip: the shape demands it
}

TEST_CASE("api: a kept hand-over leaves only its own flattening's warnings" *
          doctest::test_suite("slow")) {
  // chair.off on its own triangulation: 3 tiny patches are handed over, and every flattening has
  // 2 charts off their prediction. Each kept hand-over used to append its flattening's warning
  // to the one before (4 copies here; 9 on spider with --remesh auto).
  Options o;
  o.preprocessing.remesh = "none";
  const Result r = cut_file(test::shared_mesh("chair.off"), o);
  const std::string& json = r.distortion_target_json;
  const size_t at = json.find("\"tiny_charts\":");
  REQUIRE(at != std::string::npos);
  const std::vector<double> handed = numbers_after(json.substr(at), "handed_over");
  REQUIRE(handed.size() == 1);
  CHECK(handed[0] >= 1);
  int off_prediction = 0;
  for (size_t i = 0; i < r.warnings.size(); ++i) {
    CAPTURE(r.warnings[i]);
    off_prediction +=
        r.warnings[i].find("not flattened as the flow predicted") != std::string::npos;
    for (size_t k = 0; k < i; ++k) CHECK(r.warnings[k] != r.warnings[i]);
  }
  CHECK(off_prediction <= 1);
}
