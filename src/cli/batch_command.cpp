// `cutflow batch`: runs `cutflow flow` on many inputs, each in its own child process (its own
// process group, optional time and address-space limits), resumable from per-input records, with
// a summary line per input (OUT/summary.jsonl, summary.csv, index.html). `--shard I/N` takes a
// stable subset, `--merge` joins the summaries of several runs.

#include "batch_summary.h"
#include "cli_args.h"

#include "cutflow/core/atomic_file.h"
#include "cutflow/core/errors.h"
#include "cutflow/cutflow.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/time.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <map>
#include <set>
#include <sstream>

namespace fs = std::filesystem;

namespace cutflow::cli {

namespace {

const std::vector<CliOption> kBatchOptions = {
    {"--output", "OUT",
     "output folder (also -o): OUT/<name>/ per input, OUT/summary.jsonl, "
     "summary.csv, index.html"},
    {"--jobs", "N",
     "parallel children (also -j; default: the core count); each runs with "
     "--threads 1 unless --threads is given"},
    {"--timeout", "S", "kill an input's child (its whole process group) after S seconds"},
    {"--memory-limit", "GB",
     "address-space limit per child (setrlimit RLIMIT_AS; counts virtual "
     "memory, so leave headroom over the peak RSS in the summary)"},
    {"--shard", "I/N", "run only the inputs whose relative path hashes to I mod N (0 <= I < N)"},
    {"--list", "FILE", "read input paths from FILE, one a line ('#' starts a comment line)"},
    {"--force", "", "rerun every input, even if its outputs are complete"},
    {"--retry-failed", "", "rerun inputs that were refused, failed, timed out or crashed"},
    {"--grace", "S",
     "on SIGINT/SIGTERM, seconds a running child gets to write its best state "
     "before it is killed (default 10)"},
    {"--merge", "", "merge the summaries of the OUT folders given as inputs into -o OUT"},
    {"--quiet", "", "no progress output (children run with --quiet too)"},
    {"--help", "", "show this help"},
};

const char* kBatchUsage =
    "cutflow batch INPUT... -o OUT [batch options] [flow options]\n"
    "       cutflow batch --merge OUT1 OUT2 ... -o OUT";
const char* kBatchDescription =
    "Runs `cutflow flow` on every input, each in its own child process. INPUT is a mesh file or a\n"
    "directory searched recursively for .obj .off .ply .stl (optionally .gz). Every flow option\n"
    "(see cutflow flow --help) is accepted and applied to each input. OUT/<name>/ holds the\n"
    "input's usual outputs plus log.txt (the child's stderr) and batch.json (its record); <name>\n"
    "is the path relative to the directory given (or the path as given), '/' mapped to '__';\n"
    "names that collide get a hash suffix. OUT/summary.jsonl gets a line per input as it\n"
    "finishes and is rewritten at the end with exactly one line per input; summary.csv has the\n"
    "same columns. status: ok, warning, refused (missing/unreadable input, or the child exited\n"
    "3), failed (any other error), timeout, crashed (killed by a signal), interrupted.\n"
    "A rerun skips inputs whose record matches the input's content, the flow options and the\n"
    "cutflow version; unsuccessful ones rerun only with --retry-failed.\n"
    "exit codes: 0 every input ok or warning, 1 some are not, 2 bad arguments, 5 OUT not\n"
    "writable, 130 interrupted (SIGINT/SIGTERM).";

// Options of the batch itself: not passed to the children and not part of the resume key.
const std::set<std::string> kBatchOnly = {"--output", "--jobs",  "--timeout", "--memory-limit",
                                          "--shard",  "--list",  "--force",   "--retry-failed",
                                          "--grace",  "--merge", "--quiet",   "--help"};
// Flow options that do not change the results (not part of the resume key).
const std::set<std::string> kNotInKey = {"--threads"};

volatile sig_atomic_t g_stop_signal = 0;
volatile sig_atomic_t g_stop_count = 0;

void on_stop_signal(int signo) {
  g_stop_signal = signo;
  g_stop_count = g_stop_count + 1;
}

// ---- hashing (FNV-1a 64: stable across machines and runs) ----

uint64_t fnv1a(const void* data, size_t n, uint64_t h = 1469598103934665603ULL) {
  const auto* p = static_cast<const unsigned char*>(data);
  for (size_t k = 0; k < n; ++k) {
    h ^= p[k];
    h *= 1099511628211ULL;
  }
  return h;
}
uint64_t fnv1a(const std::string& s) { return fnv1a(s.data(), s.size()); }

std::string hex(uint64_t h, int digits) {
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return std::string(buf).substr(16 - digits);
}

// Hash of a file's bytes; false if it cannot be read.
bool hash_file(const std::string& path, std::string& out) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return false;
  uint64_t h = 1469598103934665603ULL;
  std::vector<char> buf(1 << 16);
  while (in) {
    in.read(buf.data(), static_cast<std::streamsize>(buf.size()));
    h = fnv1a(buf.data(), static_cast<size_t>(in.gcount()), h);
  }
  if (in.bad()) return false;
  out = hex(h, 16);
  return true;
}

// ---- inputs ----

struct Entry {
  std::string input;   // as given, or <dir as given>/<relative path>
  std::string rel;     // relative to the directory given, or as given: names and shards
  std::string refuse;  // refused before any child runs (missing, unreadable, a directory)
  std::string name;    // the output folder's name
};

std::string lowercase(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

bool is_mesh_file_name(const std::string& file) {
  std::string base = lowercase(file);
  if (base.size() > 3 && base.compare(base.size() - 3, 3, ".gz") == 0) base.resize(base.size() - 3);
  for (const char* ext : {".obj", ".off", ".ply", ".stl"}) {
    const size_t n = std::strlen(ext);
    if (base.size() > n && base.compare(base.size() - n, n, ext) == 0) return true;
  }
  return false;
}

class InputCollector {
 public:
  // `out`: the batch's output folder, never searched (it may lie inside an input directory).
  InputCollector(const fs::path& out, bool quiet) : quiet_(quiet) {
    std::error_code ec;
    out_ = fs::weakly_canonical(out, ec);
  }

  // A path from the command line or a list; directories are searched only when `search_dirs`.
  void add(const std::string& path, bool search_dirs) {
    std::error_code ec;
    const fs::file_status st = fs::status(path, ec);
    if (fs::is_directory(st)) {
      if (!search_dirs) {
        push({path, path,
              "is a directory (a list names files; give directories on the command line)", ""});
        return;
      }
      std::vector<std::string> found;
      fs::recursive_directory_iterator it(path, fs::directory_options::skip_permission_denied, ec),
          end;
      if (ec) {
        push({path, path, "cannot read directory: " + ec.message(), ""});
        return;
      }
      for (; it != end; it.increment(ec)) {
        if (ec) break;
        std::error_code fec;
        if (it->is_directory(fec) && fs::weakly_canonical(it->path(), fec) == out_) {
          it.disable_recursion_pending();
          continue;
        }
        if (it->is_regular_file(fec) && is_mesh_file_name(it->path().filename().string()))
          found.push_back(fs::relative(it->path(), path, fec).generic_string());
      }
      std::sort(found.begin(), found.end());
      if (found.empty() && !quiet_)
        std::cerr << "cutflow batch: warning: no mesh files in " << path << "\n";
      for (const auto& rel : found) push({(fs::path(path) / rel).string(), rel, "", ""});
      return;
    }
    Entry e{path, path, "", ""};
    if (!fs::exists(st)) {
      e.refuse = "no such file";
    } else if (!fs::is_regular_file(st)) {
      e.refuse = "not a regular file";
    } else if (access(path.c_str(), R_OK) != 0) {
      e.refuse = std::string("cannot read: ") + std::strerror(errno);
    }
    push(e);
  }

  void add_list(const std::string& list) {
    std::ifstream in(list);
    if (!in) throw ArgumentError("batch: --list " + list + ": cannot read");
    std::string line;
    while (std::getline(in, line)) {
      const size_t a = line.find_first_not_of(" \t\r");
      if (a == std::string::npos || line[a] == '#') continue;
      const size_t b = line.find_last_not_of(" \t\r");
      add(line.substr(a, b - a + 1), false);
    }
  }

  std::vector<Entry>& entries() { return entries_; }

 private:
  void push(Entry e) {
    std::error_code ec;
    const std::string id = fs::weakly_canonical(e.input, ec).string();
    if (!seen_.insert(ec ? e.input : id).second) {
      if (!quiet_)
        std::cerr << "cutflow batch: " << e.input << " is listed more than once; running it once\n";
      return;
    }
    entries_.push_back(std::move(e));
  }

  bool quiet_;
  fs::path out_;
  std::set<std::string> seen_;
  std::vector<Entry> entries_;
};

// The relative path with separators mapped to "__" and anything unusual to '_'.
std::string folder_name(const std::string& rel) {
  std::string out;
  std::stringstream ss(fs::path(rel).generic_string());
  std::string part;
  while (std::getline(ss, part, '/')) {
    if (part.empty() || part == ".") continue;
    if (!out.empty()) out += "__";
    for (char c : part) {
      const bool plain = std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '-' ||
                         c == '_' || c == '+';
      out += plain ? c : '_';
    }
  }
  if (out.empty()) out = "input";
  if (out[0] == '.') out[0] = '_';
  return out;
}

// Stable names for all entries (before sharding, so every shard names alike).
void assign_names(std::vector<Entry>& entries) {
  static const std::set<std::string> reserved = {"summary.jsonl", "summary.csv", "index.html"};
  std::map<std::string, int> count;
  for (auto& e : entries) count[lowercase(e.name = folder_name(e.rel))]++;
  for (auto& e : entries)
    if (count[lowercase(e.name)] > 1 || reserved.count(lowercase(e.name)))
      e.name += "-" + hex(fnv1a(e.input), 8);
}

// ---- the resume key ----

std::string options_text(const CliArgs& args) {
  auto values = args.all_values;  // std::map: sorted, so order-independent
  // The default --remesh spelled out: records from before it became auto (issue 21; same
  // version) ran on the input's own triangulation and are rerun, and `--remesh auto` given
  // explicitly shares the default's records.
  values.emplace("--remesh", std::vector<std::string>{kDefaultRemesh});
  std::string text;
  for (const auto& [name, all] : values)
    if (!kBatchOnly.count(name) && !kNotInKey.count(name))
      for (const auto& value : all)
        text += name + "=" + value + "\n";  // repeatable: each, in order
  return text;
}

// ---- children ----

struct Job {
  size_t entry = 0;
  pid_t pid = -1;
  std::chrono::steady_clock::time_point start;
  bool timed_out = false, stopped = false, killed = false;
};

std::string self_executable() {
  char buf[4096];
  const ssize_t n = readlink("/proc/self/exe", buf, sizeof buf - 1);
  if (n <= 0) throw Error("batch: cannot find the cutflow executable (/proc/self/exe)");
  return std::string(buf, static_cast<size_t>(n));
}

std::string signal_name(int sig) {
  const char* d = strsignal(sig);
  return "signal " + std::to_string(sig) + (d ? std::string(" (") + d + ")" : "");
}

// The child's own message: the last "error:" line of its log, else its last line.
std::string reason_from_log(const fs::path& log) {
  std::ifstream in(log);
  std::string line, last, last_error;
  while (std::getline(in, line)) {
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    last = line;
    if (line.find("error:") != std::string::npos) last_error = line;
  }
  std::string r = last_error.empty() ? last : last_error;
  for (const char* prefix : {"cutflow: error: ", "cutflow: "})
    if (r.rfind(prefix, 0) == 0) r = r.substr(std::strlen(prefix));
  return r;
}

struct Settings {
  fs::path out;
  int jobs = 1;
  double timeout = 0, grace = 10, memory_gb = 0;
  bool quiet = false, force = false, retry_failed = false;
  std::vector<std::string> child_args;  // flow options for every child
};

pid_t launch(const std::string& exe, const Entry& e, const fs::path& dir, const Settings& s) {
  std::vector<std::string> args = {"cutflow", "flow", e.input, "-o", dir.string()};
  args.insert(args.end(), s.child_args.begin(), s.child_args.end());
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  const std::string log = (dir / "log.txt").string();
  const pid_t parent = getpid();
  const pid_t pid = fork();
  if (pid < 0) throw Error(std::string("batch: fork failed: ") + std::strerror(errno));
  if (pid == 0) {
    setpgid(0, 0);
    prctl(PR_SET_PDEATHSIG, SIGKILL);  // a killed batch (even kill -9) leaves no orphans
    if (getppid() != parent) _exit(126);
    sigset_t none;
    sigemptyset(&none);
    sigprocmask(SIG_SETMASK, &none, nullptr);
    if (s.memory_gb > 0) {
      rlimit lim;
      lim.rlim_cur = lim.rlim_max = static_cast<rlim_t>(s.memory_gb * 1073741824.0);
      setrlimit(RLIMIT_AS, &lim);
    }
    const int in = open("/dev/null", O_RDONLY);
    const int fd = open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (in >= 0) dup2(in, STDIN_FILENO);
    if (fd >= 0) {
      dup2(fd, STDOUT_FILENO);
      dup2(fd, STDERR_FILENO);
    }
    execv(exe.c_str(), argv.data());
    const char msg[] = "cutflow batch: exec of the cutflow executable failed\n";
    if (write(STDERR_FILENO, msg, sizeof msg - 1) < 0) {
    }
    _exit(127);
  }
  setpgid(pid, pid);  // also here, so the group exists before any kill(-pid)
  return pid;
}

BatchRecord finished_record(const Entry& e, const fs::path& dir, const Job& job, int wstatus,
                            const rusage& ru, double seconds, const Settings& s) {
  BatchRecord r;
  r.input = e.input;
  r.output = dir.string();
  r.seconds = seconds;
  r.peak_rss_kb = ru.ru_maxrss;
  const fs::path report = dir / "report.json";
  if (WIFEXITED(wstatus)) {
    r.exit_code = WEXITSTATUS(wstatus);
    const bool have_report = read_report_metrics(report, r);
    switch (r.exit_code) {
      case 0:
        if (!have_report) {
          r.status = "failed";
          r.reason = "exited 0 without a readable report.json";
        }
        break;
      case 3:
        r.status = "refused";
        break;
      case 130:
        r.status = "interrupted";
        break;
      default:
        r.status = "failed";
    }
    if (r.exit_code != 0) {
      r.reason = reason_from_log(dir / "log.txt");
      if (r.reason.empty()) r.reason = "exit code " + std::to_string(r.exit_code);
      if (r.exit_code == 127) r.reason = "cannot run the cutflow executable";
    }
    if (r.status == "interrupted") r.reason = "interrupted (best state written): " + r.reason;
  } else {
    const int sig = WIFSIGNALED(wstatus) ? WTERMSIG(wstatus) : 0;
    read_report_metrics(report, r);  // a report from an earlier stage, if any
    r.exit_code = -1;
    if (job.timed_out) {
      r.status = "timeout";
      char buf[120];
      std::snprintf(buf, sizeof buf, "timed out after %g s; process group killed", s.timeout);
      r.reason = buf;
    } else if (job.stopped) {
      r.status = "interrupted";
      r.reason = "batch interrupted; killed after the grace period";
    } else {
      r.status = "crashed";
      r.reason = "killed by " + signal_name(sig);
      if (s.memory_gb > 0) {
        char buf[80];
        std::snprintf(buf, sizeof buf, " (under --memory-limit %g GB of address space)",
                      s.memory_gb);
        r.reason += buf;
      }
    }
  }
  return r;
}

// ---- progress ----

class Progress {
 public:
  Progress(size_t total, bool quiet)
      : total_(total),
        quiet_(quiet),
        tty_(isatty(STDERR_FILENO)),
        t0_(std::chrono::steady_clock::now()) {}

  void finished(const BatchRecord& r, bool resumed) {
    ++done_;
    if (!is_success(r.status)) ++bad_;
    if (resumed) ++resumed_;
    if (quiet_) return;
    if (tty_) std::fprintf(stderr, "\r\033[K");
    const int w = static_cast<int>(std::to_string(total_).size());
    const std::string remeshed =
        r.remeshed == 1 ? "  (remeshed: " + std::to_string(r.remeshed_faces) + " faces)" : "";
    std::fprintf(stderr, "[%*zu/%zu] %-11s %7.1fs  %s%s%s%s\n", w, done_, total_, r.status.c_str(),
                 r.seconds, r.input.c_str(), remeshed.c_str(), resumed ? "  (done before)" : "",
                 r.reason.empty() || is_success(r.status) ? "" : ("  " + r.reason).c_str());
    bar();
  }

  // Redraws the bar in place, at most 4 times a second unless `now`.
  void bar(bool now = true) {
    if (quiet_ || !tty_ || done_ >= total_) return;
    const auto t = std::chrono::steady_clock::now();
    if (!now && t - last_bar_ < std::chrono::milliseconds(250)) return;
    last_bar_ = t;
    const double elapsed = std::chrono::duration<double>(t - t0_).count();
    const size_t run = done_ - resumed_;
    const int width = 30;
    const int filled = total_ ? static_cast<int>(width * done_ / total_) : width;
    std::string eta = "?";
    if (run > 0) {
      const double left = elapsed / static_cast<double>(run) * static_cast<double>(total_ - done_);
      char buf[32];
      std::snprintf(buf, sizeof buf, "%dm%02ds", static_cast<int>(left) / 60,
                    static_cast<int>(left) % 60);
      eta = buf;
    }
    std::fprintf(stderr, "\r\033[K[%-*s] %zu/%zu done, %zu not ok, ETA %s", width,
                 std::string(static_cast<size_t>(filled), '#').c_str(), done_, total_, bad_,
                 eta.c_str());
    std::fflush(stderr);
  }

  void clear() {
    if (!quiet_ && tty_) std::fprintf(stderr, "\r\033[K");
  }

 private:
  size_t total_, done_ = 0, bad_ = 0, resumed_ = 0;
  bool quiet_, tty_;
  std::chrono::steady_clock::time_point t0_, last_bar_;
};

void sleep_ms(int ms) {
  timespec ts{0, ms * 1000000L};
  nanosleep(&ts, nullptr);
}

double parse_positive(const CliArgs& args, const std::string& name, double fallback) {
  const double x = args.get_double(name, fallback);
  if (args.has(name) && !(x > 0)) throw ArgumentError("batch: " + name + " must be > 0");
  return x;
}

void make_output_folder(const fs::path& out) {
  std::error_code ec;
  fs::create_directories(out, ec);
  if (ec || !fs::is_directory(out))
    throw OutputError(out.string() + ": cannot create the output folder" +
                      (ec ? ": " + ec.message() : ""));
  const fs::path probe = out / ".cutflow_write_test";
  {
    std::ofstream f(probe);
    if (!f) throw OutputError(out.string() + ": output folder is not writable");
  }
  fs::remove(probe, ec);
}

int exit_code_of(const std::vector<BatchRecord>& records) {
  for (const auto& r : records)
    if (!is_success(r.status)) return 1;
  return 0;
}

void print_totals(const std::vector<BatchRecord>& records, const fs::path& out, size_t resumed) {
  std::map<std::string, int> by_status;
  for (const auto& r : records) by_status[r.status]++;
  std::cerr << "cutflow batch: " << records.size() << " inputs:";
  const char* sep = " ";
  for (const auto& [status, n] : by_status) {
    std::cerr << sep << n << " " << status;
    sep = ", ";
  }
  if (resumed) std::cerr << " (" << resumed << " done before)";
  std::cerr << "; summary in " << (out / "summary.jsonl").string() << "\n";
}

int run_merge(const CliArgs& args, const fs::path& out, bool quiet) {
  if (args.positional.empty()) throw ArgumentError("batch --merge: give the OUT folders to merge");
  std::vector<BatchRecord> merged;
  std::set<std::string> seen;
  for (const auto& dir : args.positional) {
    const fs::path summary = fs::path(dir) / "summary.jsonl";
    if (!fs::exists(summary))
      throw ArgumentError("batch --merge: " + summary.string() + ": no such file");
    for (auto& r : read_summary(summary)) {
      if (!seen.insert(r.input).second) {
        if (!quiet)
          std::cerr << "cutflow batch: " << r.input
                    << " is in more than one summary; keeping the first\n";
        continue;
      }
      merged.push_back(std::move(r));
    }
  }
  make_output_folder(out);
  write_summaries(out, merged);
  if (!quiet) print_totals(merged, out, 0);
  return exit_code_of(merged);
}

}  // namespace

int run_batch(const std::vector<std::string>& argv_in) {
  // -j N / -jN are the one short option besides -o.
  std::vector<std::string> argv;
  for (size_t i = 0; i < argv_in.size(); ++i) {
    const std::string& a = argv_in[i];
    if (a == "-j")
      argv.push_back("--jobs");
    else if (a.size() > 2 && a.compare(0, 2, "-j") == 0)
      argv.push_back("--jobs=" + a.substr(2));
    else
      argv.push_back(a);
  }
  std::vector<CliOption> spec = kBatchOptions;
  for (const auto& o : flow_option_spec())
    if (!kBatchOnly.count(o.name)) spec.push_back(o);
  const CliArgs args = parse_cli_args(argv, spec);
  if (args.has("--help")) {
    std::cout << format_help(kBatchUsage, kBatchDescription, kBatchOptions)
              << "\nflow options (applied to every input): see cutflow flow --help\n";
    return 0;
  }
  if (!args.has("--output")) throw ArgumentError("batch: missing -o OUT");
  Settings s;
  s.out = args.get("--output", "");
  s.quiet = args.has("--quiet");
  if (args.has("--merge")) return run_merge(args, s.out, s.quiet);

  if (args.positional.empty() && !args.has("--list"))
    throw ArgumentError("batch: give INPUT files or directories, or --list FILE (see --help)");
  const long cores = sysconf(_SC_NPROCESSORS_ONLN);
  s.jobs = args.get_int("--jobs", cores > 0 ? static_cast<int>(cores) : 1);
  if (s.jobs < 1) throw ArgumentError("batch: --jobs must be >= 1");
  s.timeout = parse_positive(args, "--timeout", 0);
  s.memory_gb = parse_positive(args, "--memory-limit", 0);
  s.grace = args.get_double("--grace", 10);
  if (!(s.grace >= 0)) throw ArgumentError("batch: --grace must be >= 0");
  s.force = args.has("--force");
  s.retry_failed = args.has("--retry-failed");
  int shard = 0, shards = 1;
  if (args.has("--shard")) {
    const std::string v = args.get("--shard", "");
    char tail = 0;
    if (std::sscanf(v.c_str(), "%d/%d%c", &shard, &shards, &tail) != 2 || shards < 1 || shard < 0 ||
        shard >= shards)
      throw ArgumentError("batch: --shard expects I/N with 0 <= I < N, got '" + v + "'");
  }
  validate_flow_options(args);  // a bad flow option fails once here, not once per input
  auto takes_value = [&](const std::string& name) {
    for (const auto& o : spec)
      if (o.name == name) return !o.value.empty();
    return false;
  };
  for (const auto& [name, all] : args.all_values)  // a repeatable option: every value
    if (!kBatchOnly.count(name))
      for (const auto& value : all)
        s.child_args.push_back(takes_value(name) ? name + "=" + value : name);
  if (!args.has("--threads")) s.child_args.push_back("--threads=1");
  if (s.quiet) s.child_args.push_back("--quiet");

  InputCollector collector(s.out, s.quiet);
  for (const auto& p : args.positional) collector.add(p, true);
  if (args.has("--list")) collector.add_list(args.get("--list", ""));
  std::vector<Entry> all = std::move(collector.entries());
  if (all.empty()) throw ArgumentError("batch: no inputs found");
  assign_names(all);
  std::vector<Entry> entries;
  for (auto& e : all)
    if (shards == 1 || fnv1a(fs::path(e.rel).generic_string()) % static_cast<uint64_t>(shards) ==
                           static_cast<uint64_t>(shard))
      entries.push_back(std::move(e));

  make_output_folder(s.out);
  // One batch per OUT at a time; the lock goes with the process (also on kill -9).
  const int lock = open((s.out / ".batch.lock").c_str(), O_WRONLY | O_CREAT | O_CLOEXEC, 0644);
  if (lock < 0 || flock(lock, LOCK_EX | LOCK_NB) != 0)
    throw OutputError(s.out.string() + ": another cutflow batch is writing to this folder");
  const std::string exe = self_executable();
  const std::string options = options_text(args);
  const fs::path jsonl_path = s.out / "summary.jsonl";
  FILE* jsonl = std::fopen(jsonl_path.c_str(), "w");
  if (!jsonl) throw OutputError(jsonl_path.string() + ": cannot open for writing");
  auto append = [&](const BatchRecord& r) {
    std::fprintf(jsonl, "%s\n", record_json(r, false).c_str());
    std::fflush(jsonl);
  };

  struct sigaction sa {
  }, old_int{}, old_term{};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, &old_int);
  sigaction(SIGTERM, &sa, &old_term);
  g_stop_signal = 0;
  g_stop_count = 0;

  std::vector<BatchRecord> records(entries.size());
  std::vector<std::string> keys(entries.size());
  std::vector<size_t> queue;
  Progress progress(entries.size(), s.quiet);
  size_t resumed = 0;
  for (size_t i = 0; i < entries.size(); ++i) {
    const Entry& e = entries[i];
    BatchRecord& r = records[i];
    r.input = e.input;
    std::string content;
    if (e.refuse.empty() && !hash_file(e.input, content)) {
      entries[i].refuse = "cannot read";
    }
    if (!e.refuse.empty()) {
      r.status = "refused";
      r.reason = e.input + ": " + e.refuse;
      append(r);
      progress.finished(r, false);
      continue;
    }
    keys[i] = hex(fnv1a(std::string(CUTFLOW_VERSION) + "\n" + options + content), 16);
    const fs::path dir = s.out / e.name;
    const fs::path record_path = dir / "batch.json";
    if (!s.force && fs::exists(record_path)) {
      try {
        std::ifstream in(record_path);
        const BatchRecord prev =
            parse_record(std::string(std::istreambuf_iterator<char>(in), {}), record_path.string());
        const bool complete = is_success(prev.status) && fs::exists(dir / "report.json");
        const bool unsuccessful = prev.status == "refused" || prev.status == "failed" ||
                                  prev.status == "timeout" || prev.status == "crashed";
        if (prev.key == keys[i] && (complete || (unsuccessful && !s.retry_failed))) {
          r = prev;
          r.input = e.input;
          r.output = dir.string();
          append(r);
          progress.finished(r, true);
          ++resumed;
          continue;
        }
      } catch (const std::exception&) {
        // An unreadable record: run the input again.
      }
    }
    queue.push_back(i);
  }

  std::vector<Job> running;
  size_t next = 0;
  bool stopping = false;
  auto stop_deadline = std::chrono::steady_clock::time_point::max();
  auto finish = [&](const Job& job, int wstatus, const rusage& ru) {
    const Entry& e = entries[job.entry];
    const fs::path dir = s.out / e.name;
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - job.start).count();
    BatchRecord r = finished_record(e, dir, job, wstatus, ru, seconds, s);
    r.key = keys[job.entry];
    try {
      write_file_atomically((dir / "batch.json").string(), record_json(r, true) + "\n");
    } catch (const std::exception& ex) {
      if (!s.quiet) std::cerr << "cutflow batch: warning: " << ex.what() << "\n";
    }
    r.key.clear();
    records[job.entry] = r;
    append(r);
    progress.finished(r, false);
  };

  while (next < queue.size() || !running.empty()) {
    const auto now = std::chrono::steady_clock::now();
    if (g_stop_signal && !stopping) {
      stopping = true;
      progress.clear();
      if (!s.quiet)
        std::cerr << "cutflow batch: " << signal_name(g_stop_signal) << ": starting no new inputs; "
                  << running.size() << " running get " << s.grace << " s to stop\n";
      for (auto& job : running) {
        job.stopped = true;
        kill(-job.pid, SIGINT);
      }
      stop_deadline = now + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                std::chrono::duration<double>(s.grace));
    }
    if (stopping && (now >= stop_deadline || g_stop_count > 1)) {
      for (auto& job : running)
        if (!job.killed) {
          kill(-job.pid, SIGKILL);
          job.killed = true;
        }
    }
    if (stopping && running.empty()) break;
    while (!stopping && running.size() < static_cast<size_t>(s.jobs) && next < queue.size()) {
      const size_t i = queue[next++];
      const fs::path dir = s.out / entries[i].name;
      std::error_code ec;
      fs::remove_all(dir, ec);  // stale outputs of an earlier run must not mix with this one
      fs::create_directories(dir, ec);
      if (ec) throw OutputError(dir.string() + ": cannot create: " + ec.message());
      Job job;
      job.entry = i;
      job.start = std::chrono::steady_clock::now();
      job.pid = launch(exe, entries[i], dir, s);
      running.push_back(job);
    }
    bool reaped = false;
    for (size_t k = 0; k < running.size();) {
      int wstatus = 0;
      rusage ru{};
      const pid_t p = wait4(running[k].pid, &wstatus, WNOHANG, &ru);
      if (p == running[k].pid) {
        kill(-running[k].pid, SIGKILL);  // anything the child left in its group
        finish(running[k], wstatus, ru);
        running.erase(running.begin() + static_cast<long>(k));
        reaped = true;
        continue;
      }
      Job& job = running[k];
      if (s.timeout > 0 && !job.killed &&
          std::chrono::duration<double>(now - job.start).count() > s.timeout) {
        kill(-job.pid, SIGKILL);
        job.timed_out = job.killed = true;
      }
      ++k;
    }
    if (!reaped) {
      progress.bar(false);
      sleep_ms(20);
    }
  }
  for (; next < queue.size(); ++next) {
    BatchRecord& r = records[queue[next]];
    r.status = "interrupted";
    r.reason = "not started: batch interrupted";
    append(r);
    progress.finished(r, false);
  }
  std::fclose(jsonl);
  sigaction(SIGINT, &old_int, nullptr);
  sigaction(SIGTERM, &old_term, nullptr);
  progress.clear();
  write_summaries(s.out, records);
  if (!s.quiet) print_totals(records, s.out, resumed);
  if (stopping) return 130;
  return exit_code_of(records);
}

}  // namespace cutflow::cli
