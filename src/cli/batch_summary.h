#pragma once
// The per-input record of `cutflow batch`: one line of OUT/summary.jsonl and summary.csv, also
// kept (with its resume key) as OUT/<name>/batch.json; and the summary files and overview page
// written from a list of records.

#include <filesystem>
#include <string>
#include <vector>

namespace cutflow::cli {

struct BatchRecord {
  std::string input;   ///< the path as given (or as found under a given directory)
  std::string output;  ///< OUT/<stable name>, "" when no child ran
  std::string status;  ///< ok, warning, refused, failed, timeout, crashed, interrupted
  int exit_code = -1;  ///< the child's exit code; -1 when it ran into a signal or did not run
  std::string reason;  ///< why the status is not ok ("" when ok)
  long vertices = -1, faces = -1, repairs = -1, charts = -1;  ///< -1: unknown (written null)
  /// Whether the flow ran on a preprocessed surface (report.json input.remeshed: --remesh auto
  /// remeshed a poor triangulation, or --remesh/--refine-curvature asked for it); -1: unknown
  int remeshed = -1;
  long remeshed_faces = -1;  ///< faces of that surface; -1: not remeshed or unknown
  double distortion = -1;   ///< mean |log area ratio| of the flattening; -1: unknown
  double seam_length = -1;  ///< seams of the flattening (cut length without it), input units
  std::string stop_reason;  ///< the flow's stop_reason
  long iterations = -1;
  double seconds = 0;    ///< wall-clock time of the child
  long peak_rss_kb = 0;  ///< the child's peak resident set (wait4 ru_maxrss), KiB
  std::string key;       ///< resume key (batch.json only, not in the summary)
};

/// True for the statuses of a usable result (ok, warning).
bool is_success(const std::string& status);

/// One JSON line (no newline); with_key adds the resume key.
std::string record_json(const BatchRecord& r, bool with_key);
/// Parses a line of record_json. Throws InvalidInputError naming `what`.
BatchRecord parse_record(const std::string& line, const std::string& what);

/// Fills the metrics (and status ok/warning with its reason) from a child's report.json; false
/// if it is missing or unreadable.
bool read_report_metrics(const std::filesystem::path& report, BatchRecord& r);

/// Writes OUT/summary.jsonl, OUT/summary.csv and OUT/index.html, each atomically.
void write_summaries(const std::filesystem::path& out, const std::vector<BatchRecord>& records);

/// The records of OUT/summary.jsonl. Throws IoError / InvalidInputError.
std::vector<BatchRecord> read_summary(const std::filesystem::path& summary_jsonl);

}  // namespace cutflow::cli
