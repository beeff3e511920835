#include "batch_summary.h"

#include "cutflow/core/json_reader.h"
#include "cutflow/core/markup_escape.h"

#include "cutflow/core/atomic_file.h"
#include "cutflow/core/errors.h"
#include "cutflow/core/json_writer.h"

#include <cstdio>
#include <fstream>
#include <iterator>
#include <sstream>

namespace fs = std::filesystem;

namespace cutflow::cli {

namespace {

std::string slurp_file(const fs::path& path, bool& ok) {
  std::ifstream in(path, std::ios::binary);
  ok = static_cast<bool>(in);
  return ok ? std::string(std::istreambuf_iterator<char>(in), {}) : std::string();
}

void count_field(JsonWriter& j, const char* name, long x) {
  if (x < 0)
    j.key(name).null();
  else
    j.field(name, x);
}

void real_field(JsonWriter& j, const char* name, double x) {
  if (x < 0)
    j.key(name).null();
  else
    j.field(name, x);
}

long count_at(const JsonValue& v, const char* key) {
  const double x = v.number_at(key, -1);
  return x < 0 ? -1 : static_cast<long>(x);
}

std::string csv_cell(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

std::string number_cell(double x, bool integer) {
  if (x < 0) return "";
  char buf[40];
  if (integer)
    std::snprintf(buf, sizeof buf, "%ld", static_cast<long>(x));
  else
    std::snprintf(buf, sizeof buf, "%.6g", x);
  return buf;
}

// The columns of summary.csv and index.html, in order.
const char* kColumns[] = {"input",       "output",        "status",     "exit_code", "reason",
                          "vertices",    "faces",         "repairs",    "charts",    "distortion",
                          "seam_length", "stop_reason",   "iterations", "seconds",   "peak_rss_kb",
                          "remeshed",    "remeshed_faces"};

std::vector<std::string> cells(const BatchRecord& r) {
  return {r.input,
          r.output,
          r.status,
          r.exit_code < 0 ? "" : std::to_string(r.exit_code),
          r.reason,
          number_cell(static_cast<double>(r.vertices), true),
          number_cell(static_cast<double>(r.faces), true),
          number_cell(static_cast<double>(r.repairs), true),
          number_cell(static_cast<double>(r.charts), true),
          number_cell(r.distortion, false),
          number_cell(r.seam_length, false),
          r.stop_reason,
          number_cell(static_cast<double>(r.iterations), true),
          number_cell(r.seconds, false),
          number_cell(static_cast<double>(r.peak_rss_kb), true),
          r.remeshed < 0 ? "" : (r.remeshed ? "true" : "false"),
          number_cell(static_cast<double>(r.remeshed_faces), true)};
}

std::string index_html(const fs::path& out, const std::vector<BatchRecord>& records) {
  std::ostringstream os;
  os << "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>cutflow batch</title>\n"
        "<style>body{font-family:sans-serif}table{border-collapse:collapse}"
        "td,th{border:1px solid #ccc;padding:2px 6px;font-size:13px}th{cursor:pointer;"
        "background:#eee}tr.bad td{background:#fdd}tr.warn td{background:#ffd}"
        "img{max-width:180px;max-height:90px}</style></head><body>\n"
     << "<h1>cutflow batch: " << records.size() << " inputs</h1>\n"
     << "<p>Click a column header to sort.</p>\n<table id=\"t\"><thead><tr><th>preview</th>";
  for (const char* c : kColumns) os << "<th>" << c << "</th>";
  os << "</tr></thead><tbody>\n";
  std::error_code ec;
  const fs::path out_abs = fs::absolute(out, ec);
  for (const auto& r : records) {
    const char* cls = is_success(r.status) ? (r.status == "warning" ? "warn" : "") : "bad";
    os << "<tr class=\"" << cls << "\"><td>";
    if (!r.output.empty()) {
      const fs::path dir = fs::absolute(r.output, ec);
      const std::string rel = fs::relative(dir, out_abs, ec).generic_string();
      // The thumbnail (preview.png, else the pattern) links to the run's report.html if any.
      const std::string page =
          !ec && fs::exists(dir / "report.html", ec) ? "report.html" : "pattern.svg";
      const std::string thumb =
          !ec && fs::exists(dir / "preview.png", ec) ? "preview.png" : "pattern.svg";
      if (!ec && fs::exists(dir / thumb, ec))
        os << "<a href=\"" << markup_escape(rel) << "/" << page << "\"><img src=\""
           << markup_escape(rel) << "/" << thumb << "\" alt=\"preview\"></a>";
    }
    os << "</td>";
    for (const auto& c : cells(r)) os << "<td>" << markup_escape(c) << "</td>";
    os << "</tr>\n";
  }
  os << "</tbody></table>\n<script>\n"
        "document.querySelectorAll('#t th').forEach(function(th,col){th.onclick=function(){\n"
        " var body=document.querySelector('#t tbody'),rows=Array.from(body.rows);\n"
        " var dir=th.dataset.dir==='1'?-1:1;th.dataset.dir=dir===1?'1':'-1';\n"
        " rows.sort(function(a,b){var x=a.cells[col].textContent,y=b.cells[col].textContent;\n"
        "  var nx=parseFloat(x),ny=parseFloat(y);\n"
        "  if(!isNaN(nx)&&!isNaN(ny))return dir*(nx-ny);return dir*x.localeCompare(y);});\n"
        " rows.forEach(function(r){body.appendChild(r);});};});\n"
        "</script></body></html>\n";
  return os.str();
}

}  // namespace

bool is_success(const std::string& status) { return status == "ok" || status == "warning"; }

std::string record_json(const BatchRecord& r, bool with_key) {
  JsonWriter j;
  j.begin_object();
  j.field("input", r.input).field("output", r.output).field("status", r.status);
  if (r.exit_code < 0)
    j.key("exit_code").null();
  else
    j.field("exit_code", r.exit_code);
  j.field("reason", r.reason);
  count_field(j, "vertices", r.vertices);
  count_field(j, "faces", r.faces);
  count_field(j, "repairs", r.repairs);
  count_field(j, "charts", r.charts);
  real_field(j, "distortion", r.distortion);
  real_field(j, "seam_length", r.seam_length);
  j.field("stop_reason", r.stop_reason);
  count_field(j, "iterations", r.iterations);
  j.field("seconds", r.seconds).field("peak_rss_kb", r.peak_rss_kb);
  if (r.remeshed < 0)
    j.key("remeshed").null();
  else
    j.field("remeshed", r.remeshed == 1);
  count_field(j, "remeshed_faces", r.remeshed_faces);
  if (with_key) j.field("key", r.key);
  j.end_object();
  return j.str();
}

BatchRecord parse_record(const std::string& line, const std::string& what) {
  const JsonValue v = parse_json(line, what);
  if (v.type != JsonValue::Type::Object || !v.find("input") || !v.find("status"))
    throw InvalidInputError(what + ": not a batch record (needs input and status)");
  BatchRecord r;
  r.input = v.string_at("input", "");
  r.output = v.string_at("output", "");
  r.status = v.string_at("status", "");
  r.exit_code = static_cast<int>(v.number_at("exit_code", -1));
  r.reason = v.string_at("reason", "");
  r.vertices = count_at(v, "vertices");
  r.faces = count_at(v, "faces");
  r.repairs = count_at(v, "repairs");
  r.charts = count_at(v, "charts");
  r.distortion = v.number_at("distortion", -1);
  r.seam_length = v.number_at("seam_length", -1);
  r.stop_reason = v.string_at("stop_reason", "");
  r.iterations = count_at(v, "iterations");
  r.seconds = v.number_at("seconds", 0);
  r.peak_rss_kb = static_cast<long>(v.number_at("peak_rss_kb", 0));
  if (const JsonValue* m = v.find("remeshed"); m && m->type == JsonValue::Type::Bool)
    r.remeshed = m->boolean ? 1 : 0;
  r.remeshed_faces = count_at(v, "remeshed_faces");
  r.key = v.string_at("key", "");
  return r;
}

bool read_report_metrics(const fs::path& report, BatchRecord& r) {
  bool ok = false;
  const std::string text = slurp_file(report, ok);
  if (!ok) return false;
  JsonValue v;
  try {
    v = parse_json(text, report.string());
  } catch (const std::exception&) {
    return false;
  }
  std::vector<std::string> warnings;
  // Mesh-quality advisories (input.warnings) alone do not make a warning: a degraded result does
  // (report status warning, flattening fallbacks, patches left unflattened).
  if (v.string_at("status", "") == "warning") {
    const JsonValue* summary = v.find("summary");
    const JsonValue* list = summary ? summary->find("warnings") : nullptr;
    if (list && list->type == JsonValue::Type::Array)
      for (const auto& item : list->array)
        if (item.type == JsonValue::Type::String) warnings.push_back(item.string);
    if (warnings.empty()) warnings.push_back("report status is warning");
  }
  if (const JsonValue* in = v.find("input")) {
    r.vertices = count_at(*in, "vertices");
    r.faces = count_at(*in, "faces");
    if (const JsonValue* rep = in->find("repairs"); rep && rep->type == JsonValue::Type::Object) {
      r.repairs = 0;
      for (const auto& [name, count] : rep->object)
        if (count.type == JsonValue::Type::Number) r.repairs += static_cast<long>(count.number);
    }
    // input.remeshed is there when the flow ran on a preprocessed surface (e.g. --remesh auto,
    // the default, on a poor triangulation); input.remesh_decision says why.
    const JsonValue* pre = in->find("remeshed");
    r.remeshed = pre && pre->type == JsonValue::Type::Object ? 1 : 0;
    r.remeshed_faces = r.remeshed ? count_at(*pre, "faces") : -1;
  }
  if (const JsonValue* it = v.find("iterations"); it && it->type == JsonValue::Type::Array)
    r.iterations = it->array.empty() ? -1 : static_cast<long>(it->array.size()) - 1;
  r.stop_reason = v.string_at("stop_reason", "");
  if (const JsonValue* fin = v.find("final"); fin && fin->type == JsonValue::Type::Object) {
    r.charts = count_at(*fin, "charts");
    r.distortion = fin->number_at("area_distortion_mean_abs_log", -1);
    r.seam_length = fin->number_at("seam_length", fin->number_at("cut_length", -1));
    const long fallbacks = count_at(*fin, "flatten_fallbacks");
    if (fallbacks > 0)
      warnings.push_back(std::to_string(fallbacks) + " chart(s) flattened by a fallback");
    const long skipped = count_at(*fin, "skipped_patches");
    if (skipped > 0) warnings.push_back(std::to_string(skipped) + " patch(es) not flattened");
  }
  if (r.exit_code == 0) {
    r.status = warnings.empty() ? "ok" : "warning";
    r.reason.clear();
    for (size_t k = 0; k < warnings.size(); ++k) r.reason += (k ? "; " : "") + warnings[k];
  }
  return true;
}

void write_summaries(const fs::path& out, const std::vector<BatchRecord>& records) {
  std::string jsonl, csv;
  for (size_t k = 0; k < std::size(kColumns); ++k) csv += (k ? "," : "") + std::string(kColumns[k]);
  csv += "\n";
  for (const auto& r : records) {
    jsonl += record_json(r, false) + "\n";
    const auto row = cells(r);
    for (size_t k = 0; k < row.size(); ++k) csv += (k ? "," : "") + csv_cell(row[k]);
    csv += "\n";
  }
  write_file_atomically((out / "summary.jsonl").string(), jsonl);
  write_file_atomically((out / "summary.csv").string(), csv);
  write_file_atomically((out / "index.html").string(), index_html(out, records));
}

std::vector<BatchRecord> read_summary(const fs::path& summary_jsonl) {
  bool ok = false;
  const std::string text = slurp_file(summary_jsonl, ok);
  if (!ok) throw IoError(summary_jsonl.string() + ": cannot read");
  std::vector<BatchRecord> records;
  std::istringstream in(text);
  std::string line;
  for (int n = 1; std::getline(in, line); ++n)
    if (line.find_first_not_of(" \t\r") != std::string::npos)
      records.push_back(parse_record(line, summary_jsonl.string() + ":" + std::to_string(n)));
  return records;
}

}  // namespace cutflow::cli
