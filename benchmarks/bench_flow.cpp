// Benchmark of the cut flow: per-stage seconds, the per-iteration median, and — the yardstick —
// one numeric Cholesky factorization of the same mesh's cotan Laplacian in the same run.
//
// usage: bench_flow [--iters N] [--multi SPEC] [--energy E] [--step S[,S...]] [--subdivide-to F]
//                   [--threads T] [--max-distortion D] [MESH ...]
//   --iters N         flow iterations (steps) per mesh, default 10
//   --multi SPEC      run the N-region flow (MultiRegionFlow) from initial_multi_level_set(SPEC),
//                     e.g. "normals:10", instead of the two-region flow
//   --energy E        dirichlet (default), rescaled or hencky, with its default length weight
//   --step S,...      step controls to run, each from the same initial cut, in this order
//                     (default "line-search,adaptive": the CLI's default mode first). With the
//                     line search an iteration may evaluate rejected trials; their time is part
//                     of the iteration's
//   --subdivide-to F  midpoint-subdivide each mesh (1 → 4 faces) until it has at least F faces
//                     before running (e.g. 1000000; slow, so off by default)
//   --threads T       BLAS threads of the factorizations (set_solver_threads; default 1), used
//                     by the yardstick and the flow alike
//   --max-distortion D  the CLI's default mode: the distortion target search
//                     (cut_to_distortion_target, D = 0.1 by default there) instead of one run at
//                     the energy's default length weight; every stage's iterations count, the
//                     first stage runs at most N iterations, the later ones the library's 40, each
//                     with the flow's own stopping test (with a fixed weight there is none: N
//                     iterations). Needs --multi; `--multi normals:8 --energy hencky
//                     --max-distortion 0.1` is what `cutflow flow MESH` runs. time_to_quality is
//                     null there (E_total of different stages is taken at different α)
//   MESH              default: a ladder of meshes from ../shared/meshes (run from the repo root)
// Prints one JSON object per mesh on its own line: the mesh, the yardstick
// (factorization_seconds: the median of the numeric factorizations timed 3 times before the
// runs, 3 times after and once every 5 iterations in between, outside the iterations' timings,
// so that the yardstick meets the same load; factorization_cpu_seconds: the same in thread CPU
// time; factorization_samples: their number) and "runs", one object per step control:
//   factorization_equivalents_per_iteration  median over iterations of the iteration's wall
//                       seconds (rejected trials included) / factorization_seconds
//   cpu_factorization_equivalents_per_iteration  the same in process CPU seconds (all threads)
//                       over factorization_cpu_seconds: steadier on a loaded machine
//   time_to_quality_seconds  cumulative run seconds until E_total ≤ E_best + 1% |E_best|, with
//                       E_best the lowest E_total any run reached on this mesh (null: never)
//   cpu_mean_seconds_per_iteration  where an iteration's CPU goes, thread CPU summed over
//                       threads: symbolic analyses, the other numeric factorizations (Yamabe
//                       blocks), the length step's factorizations and solves, the other solves,
//                       and the rest (extraction, redistancing, assembly, gradients)
//   E_total_per_record  the run's E_total per record (compare trajectories across builds)
// The first run's fields are also repeated at the top level (the default mode, as before).
// peak_rss_mb is the process's peak so far, so run one mesh per process to attribute it
// (benchmarks/run_benchmarks.sh does).

#include "cutflow/core/json_writer.h"
#include "cutflow/flow/distortion_target.h"
#include "cutflow/flow/initialize.h"
#include "cutflow/flow/length_smoothing.h"
#include "cutflow/flow/multi_region_flow.h"
#include "cutflow/geometry/operators.h"
#include "cutflow/levelset/multi_level_set.h"
#include "cutflow/mesh/load_mesh.h"
#include "cutflow/mesh/mesh_conversion.h"
#include "cutflow/solve/linear_solver.h"

#include <sys/resource.h>
#include <ctime>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <iostream>
#include <limits>
#include <map>
#include <unordered_map>

using namespace cutflow;
using Clock = std::chrono::steady_clock;

// The yardstick is sampled 3 times before the runs, 3 times after, and once every this many
// iterations in between (outside the iterations' timings).
constexpr int kYardstickEvery = 5;

static double since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

static double peak_rss_mb() {
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  return static_cast<double>(ru.ru_maxrss) / 1024.0;
}

static double cpu_seconds(clockid_t clock) {
  timespec t{};
  clock_gettime(clock, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

static double median(std::vector<double> x) {
  if (x.empty()) return 0;
  std::sort(x.begin(), x.end());
  return x[x.size() / 2];
}

// One level of midpoint subdivision: every edge gets its midpoint, every face becomes four with
// the parent's orientation. Keeps a closed manifold closed and manifold.
static TriangleMesh midpoint_subdivide(const TriangleMesh& tm) {
  const int nv = tm.num_vertices(), nf = tm.num_faces();
  std::unordered_map<std::uint64_t, int> mid;
  mid.reserve(static_cast<size_t>(nf) * 2);
  std::vector<Eigen::RowVector3d> extra;
  auto midpoint = [&](int a, int b) {
    const std::uint64_t key = (static_cast<std::uint64_t>(std::min(a, b)) << 32) |
                              static_cast<std::uint32_t>(std::max(a, b));
    auto it = mid.find(key);
    if (it != mid.end()) return it->second;
    const int id = nv + static_cast<int>(extra.size());
    extra.push_back(0.5 * (tm.V.row(a) + tm.V.row(b)));
    mid.emplace(key, id);
    return id;
  };
  TriangleMesh out;
  out.F.resize(4 * nf, 3);
  for (int f = 0; f < nf; ++f) {
    const int a = tm.F(f, 0), b = tm.F(f, 1), c = tm.F(f, 2);
    const int ab = midpoint(a, b), bc = midpoint(b, c), ca = midpoint(c, a);
    out.F.row(4 * f + 0) << a, ab, ca;
    out.F.row(4 * f + 1) << ab, b, bc;
    out.F.row(4 * f + 2) << ca, bc, c;
    out.F.row(4 * f + 3) << ab, bc, ca;
  }
  out.V.resize(nv + static_cast<int>(extra.size()), 3);
  out.V.topRows(nv) = tm.V;
  for (size_t k = 0; k < extra.size(); ++k) out.V.row(nv + static_cast<int>(k)) = extra[k];
  return out;
}

#ifndef CUTFLOW_BENCH_NO_STATS
static void write_solver_counts(JsonWriter& j, const SolverStatistics& a, const SolverStatistics& b,
                                int steps) {
  const double d = steps > 0 ? steps : 1;
  // Counted per PositiveDefiniteSolver: the cut flows factor the Dirichlet problems by blocks
  // (one per piece of the free vertices), so "factorizations" counts blocks, "analyses" the
  // blocks whose pattern was new, and "factorization_seconds" the wall time of those phases.
  j.key("solver_per_iteration").begin_object();
  j.field("analyses", static_cast<double>(b.analyses - a.analyses) / d);
  j.field("factorizations", static_cast<double>(b.factorizations - a.factorizations) / d);
  j.field("solves", static_cast<double>(b.solves - a.solves) / d);
  // The flow's own numeric factorizations: how much of an iteration they take.
  j.field("factorization_seconds", (b.factorization_seconds - a.factorization_seconds) / d);
  j.end_object();
}
#endif

template <class Record>
static void write_timings(JsonWriter& j, const std::vector<Record>& history) {
  std::vector<double> per_iter, per_evaluation;
  std::map<std::string, std::vector<double>> stages;
  int rejected = 0;
  for (const auto& r : history) {
    if (r.iter == 0) continue;  // the initial evaluation has no step
    per_iter.push_back(r.seconds);
    per_evaluation.push_back(r.seconds / (1 + r.rejected_steps));
    rejected += r.rejected_steps;
    for (const auto& [name, sec] : r.stages) stages[name].push_back(sec);
  }
  const double med = median(per_iter);
  j.field("steps", static_cast<int>(per_iter.size()));
  j.field("iteration_median_seconds", med);
  j.field("rejected_steps", rejected);
  j.field("evaluation_median_seconds", median(per_evaluation));
  j.key("stage_median_seconds").begin_object();
  for (const auto& [name, v] : stages) j.field(name, median(v));
  j.end_object();
  j.field("E_total_first", history.front().E_total);
  j.field("E_total_last", history.back().E_total);
}

int main(int argc, char** argv) {
  int iters = 10;
  long subdivide_to = 0;
  std::string multi;
  DistortionEnergy energy = DistortionEnergy::Dirichlet;
  std::vector<StepControl> steps = {StepControl::LineSearch, StepControl::Adaptive};
  std::vector<std::string> meshes;
  double max_distortion = 0;  // > 0: the distortion target search
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--iters" && i + 1 < argc)
      iters = std::stoi(argv[++i]);
    else if (a == "--multi" && i + 1 < argc)
      multi = argv[++i];
    else if (a == "--subdivide-to" && i + 1 < argc)
      subdivide_to = std::stol(argv[++i]);
    else if (a == "--energy" && i + 1 < argc)
      energy = parse_distortion_energy(argv[++i]);
    else if (a == "--step" && i + 1 < argc) {
      steps.clear();
      std::string list = argv[++i];
      for (size_t at = 0; at <= list.size();) {
        const size_t comma = std::min(list.find(',', at), list.size());
        steps.push_back(parse_step_control(list.substr(at, comma - at)));
        at = comma + 1;
      }
    } else if (a == "--threads" && i + 1 < argc)
      set_solver_threads(std::stoi(argv[++i]));
    else if (a == "--max-distortion" && i + 1 < argc)
      max_distortion = std::stod(argv[++i]);
    else
      meshes.push_back(a);
  }
  if (max_distortion > 0 && multi.empty()) {
    std::cerr << "bench_flow: --max-distortion needs --multi SPEC\n";
    return 2;
  }
  if (max_distortion > 0) steps.resize(1);  // the search is run once, with the first control
  if (meshes.empty())
    for (const char* name :
         {"spot.obj", "fertility.off", "bunny_watertight.obj", "armadillo.obj", "kitten.obj"})
      meshes.push_back(std::string("../shared/meshes/") + name);

  for (const auto& path : meshes) {
    JsonWriter j;
    j.begin_object().field("mesh", path).field("iterations", iters);
    try {
      TriangleMesh tm = to_triangle_mesh(load_mesh(path).mesh);
      if (subdivide_to > 0) {
        int levels = 0;
        const auto t0 = Clock::now();
        while (tm.num_faces() < subdivide_to) tm = midpoint_subdivide(tm), ++levels;
        j.field("subdivision_levels", levels).field("subdivision_seconds", since(t0));
      }
      j.field("vertices", tm.num_vertices()).field("faces", tm.num_faces());

      j.field("threads", solver_threads());
      // Yardstick: analyze once, then time numeric factorizations of L + εW (PD): three before
      // and three after the flow, and their median, as one sample is at the mercy of the
      // machine's other load and the flow changes the cache state.
      const SparseMatrix L = cotan_laplacian(tm);
      const SparseMatrix W = vertex_mass_matrix(tm);
      // A shift of 1e-8 relative to L's diagonal makes it definite without changing its cost.
      const double shift = 1e-8 * L.diagonal().mean() / W.diagonal().mean();
      const SparseMatrix A = L + shift * W;
      PositiveDefiniteSolver yardstick;
      auto t_analyze = Clock::now();
      yardstick.analyze(A);
      j.field("backend", yardstick.backend() == SolverBackend::Cholmod ? "cholmod" : "eigen_ldlt");
      j.field("analyze_seconds", since(t_analyze));
      std::vector<double> samples, cpu_samples;
      auto sample_factorizations = [&](int reps) {
        for (int rep = 0; rep < reps; ++rep) {
          const auto t0 = Clock::now();
          const double c0 = cpu_seconds(CLOCK_THREAD_CPUTIME_ID);
          yardstick.factorize(A);
          cpu_samples.push_back(cpu_seconds(CLOCK_THREAD_CPUTIME_ID) - c0);
          samples.push_back(since(t0));
        }
      };
      sample_factorizations(3);

      CutFlowOptions opt;
      opt.energy = energy;
      opt.length_weight = default_length_weight(energy);
      j.field("energy", to_string(energy));
      opt.max_iterations = iters;
      if (max_distortion <= 0) opt.stop_window = 0;  // a fixed weight: exactly N iterations
      // One run per step control from the same initial cut; each run's JSON is written after
      // all of them (time to quality needs the best E_total of every run).
      struct RunResult {
        std::string json;          // the run's fields, without braces
        std::vector<double> E, t;  // E_total and cumulative run seconds per record
        std::vector<double> cpu;   // process CPU seconds per iteration
        // Per iteration: where its CPU went (thread CPU summed over threads, solver counters).
        std::map<std::string, std::vector<double>> cpu_parts;
        double median_seconds = 0;  // wall seconds per iteration, rejected trials included
        int rejected = 0;
      };
      std::vector<RunResult> results;
      double E_best = std::numeric_limits<double>::infinity();
      for (const StepControl step : steps) {
        opt.step_control = step;
        JsonWriter r;
        r.begin_object().field("step_control", to_string(step));
        RunResult res;
        // Runs `flow` (or the target search from it) with the per-record callback, then writes
        // the run's fields. `records` are the records the callback saw (every stage's).
        std::vector<MultiRegionRecord> records;
        Eigen::MatrixXd start_phi;  // the target search's start (input units)
        auto run_flow = [&](auto& flow) {
#ifndef CUTFLOW_BENCH_NO_STATS
          const SolverStatistics s0 = PositiveDefiniteSolver::statistics();
#endif
          double cpu_mark = cpu_seconds(CLOCK_PROCESS_CPUTIME_ID);
#ifndef CUTFLOW_BENCH_NO_STATS
          SolverStatistics solver_mark = PositiveDefiniteSolver::statistics();
          LengthStepStatistics length_mark = length_step_statistics();
#endif
          const auto t0 = Clock::now();
          auto on_record = [&](const auto& rec) {
            records.push_back(rec);
            const double now = cpu_seconds(CLOCK_PROCESS_CPUTIME_ID);
            if (rec.iter > 0) res.cpu.push_back(now - cpu_mark);
#ifndef CUTFLOW_BENCH_NO_STATS
            const SolverStatistics s = PositiveDefiniteSolver::statistics();
            const LengthStepStatistics l = length_step_statistics();
            if (rec.iter > 0) {
              auto& p = res.cpu_parts;
              const double length_factor =
                  l.factorization_cpu_seconds - length_mark.factorization_cpu_seconds;
              const double length_solve = l.solve_cpu_seconds - length_mark.solve_cpu_seconds;
              // The length step's factorizations and solves are also solver work: split off.
              const double analysis = s.analysis_cpu_seconds - solver_mark.analysis_cpu_seconds;
              const double factor =
                  s.factorization_cpu_seconds - solver_mark.factorization_cpu_seconds;
              const double solve = s.solve_cpu_seconds - solver_mark.solve_cpu_seconds;
              p["analysis"].push_back(analysis);
              p["factorization_other"].push_back(factor - length_factor);
              p["solve_other"].push_back(solve - length_solve);
              p["length_step_factorization"].push_back(length_factor);
              p["length_step_solve"].push_back(length_solve);
              p["rest"].push_back(now - cpu_mark - analysis - factor - (solve - length_solve) -
                                  length_solve);
              p["length_step_factorizations"].push_back(
                  static_cast<double>(l.factorizations - length_mark.factorizations));
              p["analyses"].push_back(static_cast<double>(s.analyses - solver_mark.analyses));
            }
            solver_mark = s;
            length_mark = l;
#endif
            cpu_mark = now;
            // One more yardstick sample every kYardstickEvery iterations, between iterations (the
            // marks are taken again after it), so that it meets the load the iterations met.
            if (rec.iter > 0 && rec.iter % kYardstickEvery == 0) {
              sample_factorizations(1);
              cpu_mark = cpu_seconds(CLOCK_PROCESS_CPUTIME_ID);
#ifndef CUTFLOW_BENCH_NO_STATS
              solver_mark = PositiveDefiniteSolver::statistics();
              length_mark = length_step_statistics();
#endif
            }
          };
          if (max_distortion > 0) {
            DistortionTargetOptions target;
            target.max_distortion = max_distortion;
            std::unique_ptr<MultiRegionFlow> chosen;
            const DistortionTargetResult found =
                cut_to_distortion_target(tm, start_phi, opt, target, chosen, on_record);
            r.field("max_distortion", max_distortion);
            r.field("stages", static_cast<int>(found.path.size()));
            r.field("final_alpha", found.final_alpha);
            r.field("reached", found.reached);
          } else {
            flow.run(on_record);
          }
          r.field("run_seconds", since(t0));
#ifndef CUTFLOW_BENCH_NO_STATS
          write_solver_counts(r, s0, PositiveDefiniteSolver::statistics(),
                              static_cast<int>(records.size()));
#endif
          double t = 0;
          std::vector<double> per_iter;
          for (const auto& rec : records) {
            if (rec.iter > 0) t += rec.seconds, per_iter.push_back(rec.seconds);
            res.rejected += rec.rejected_steps;
            res.E.push_back(rec.E_total);
            res.t.push_back(t);
            E_best = std::min(E_best, rec.E_total);
          }
          res.median_seconds = median(per_iter);
          if (max_distortion > 0) res.E.clear();  // E_total at different α: no time to quality
          write_timings(r, records);
          // E_total per record, to check that a change to the solvers leaves the flow's
          // trajectory as it was (round-off only).
          r.key("E_total_per_record").begin_array();
          for (const auto& rec : records) r.value(rec.E_total);
          r.end_array();
          if (!res.cpu_parts.empty()) {
            // Mean thread CPU seconds per iteration (and counts) by part; "rest" is the process
            // CPU outside the solvers: extraction, redistancing, assembly, gradients.
            r.key("cpu_mean_seconds_per_iteration").begin_object();
            for (const auto& [name, v] : res.cpu_parts) {
              double sum = 0;
              for (double x : v) sum += x;
              r.field(name, sum / static_cast<double>(v.size()));
            }
            r.end_object();
          }
          r.field("regions_left", records.back().regions);
        };
        if (multi.empty()) {
          r.field("flow", "two_region");
          const auto t0 = Clock::now();
          MultiRegionFlow flow(tm, two_region_level_sets(initial_level_set(tm, "")),
                               two_region_descent(opt));
          r.field("setup_seconds", since(t0));
          run_flow(flow);
        } else {
          r.field("flow", "multi_region").field("init", multi);
          const auto t0 = Clock::now();
          start_phi = initial_multi_level_set(tm, multi);
          MultiRegionFlow flow(tm, start_phi, opt);
          r.field("regions", flow.num_regions());
          r.field("setup_seconds", since(t0));
          run_flow(flow);
        }
        r.end_object();
        res.json = r.str();
        results.push_back(std::move(res));
      }
      sample_factorizations(3);
      const double factor = median(samples), factor_cpu = median(cpu_samples);
      j.field("factorization_samples", static_cast<int>(samples.size()));
      j.field("factorization_seconds", factor);
      j.field("factorization_cpu_seconds", factor_cpu);
      j.field("E_total_best_any_mode", E_best);
      // Each run's object gets its time to quality and CPU ratio appended (before its brace).
      std::vector<std::string> runs;
      for (const auto& res : results) {
        double ttq = -1;
        for (size_t i = 0; i < res.E.size(); ++i)
          if (res.E[i] <= E_best + 0.01 * std::abs(E_best)) {
            ttq = res.t[i];
            break;
          }
        JsonWriter extra;
        extra.begin_object();
        if (ttq >= 0)
          extra.field("time_to_quality_seconds", ttq);
        else
          extra.key("time_to_quality_seconds").null();
        extra.field("factorization_equivalents_per_iteration", res.median_seconds / factor);
        extra.field("cpu_iteration_median_seconds", median(res.cpu));
        extra.field("cpu_factorization_equivalents_per_iteration", median(res.cpu) / factor_cpu);
        extra.end_object();
        const std::string e = extra.str();
        runs.push_back(res.json.substr(0, res.json.size() - 1) + "," + e.substr(1));
      }
      // The default mode's (the first run's) figures at the top level too.
      const RunResult& first = results.front();
      j.field("default_step_control", to_string(steps.front()));
      j.field("default_iteration_median_seconds", first.median_seconds);
      j.field("default_factorization_equivalents_per_iteration", first.median_seconds / factor);
      j.field("default_cpu_factorization_equivalents_per_iteration",
              median(first.cpu) / factor_cpu);
      j.field("default_rejected_steps", first.rejected);
      j.key("runs").begin_array();
      for (const auto& run : runs) j.raw(run);
      j.end_array();
    } catch (const std::exception& e) {
      j.field("error", e.what());
    }
    j.field("peak_rss_mb", peak_rss_mb());
    j.end_object();
    std::cout << j.str() << std::endl;
  }
  return 0;
}
