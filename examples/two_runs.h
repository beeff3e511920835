#pragma once
// The setup the seam-control examples (04, 05, 06) share: the same run without the control (the
// reference) and with it, both written under OUTDIR, then a check printed as "met"/"MISSED".

#include <cutflow/cutflow.h>

#include <cstdio>
#include <exception>
#include <filesystem>
#include <functional>
#include <string>

struct TwoRuns {
  cutflow::Result reference;   ///< without the control, written to OUTDIR/<reference name>
  cutflow::Result controlled;  ///< with it, written to OUTDIR/<controlled name>
};

/// Runs `options` on `mesh`, then again after `add_control(options, reference)` (which may read
/// the reference, e.g. its surface), and writes each run's outputs under `out`.
inline TwoRuns run_without_and_with(
    const std::string& mesh, cutflow::Options options,
    const std::function<void(cutflow::Options&, const cutflow::Result&)>& add_control,
    const std::filesystem::path& out, const std::string& reference_name,
    const std::string& controlled_name) {
  TwoRuns runs;
  runs.reference = cutflow::cut_file(mesh, options);
  cutflow::write_outputs(runs.reference, (out / reference_name).string());
  add_control(options, runs.reference);
  runs.controlled = cutflow::cut_file(mesh, options);
  cutflow::write_outputs(runs.controlled, (out / controlled_name).string());
  return runs;
}

/// The flattening's mean |log area ratio| of a run (its area distortion).
inline double area_distortion(const cutflow::Result& r) {
  return r.flattening->metrics.area_distortion_mean_abs_log;
}

/// Prints "<what>: met|MISSED" and returns `met`.
inline bool report_check(const char* what, bool met) {
  std::printf("%s: %s\n", what, met ? "met" : "MISSED");
  return met;
}

/// main()'s body: its return value (0 when every check is met), or 1 after printing an error.
inline int run_example(const std::function<bool()>& body) {
  try {
    return body() ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
}
