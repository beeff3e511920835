#include "cutflow/solve/linear_solver.h"

#include "cutflow/core/errors.h"

#include <Eigen/SparseCholesky>

#ifdef CUTFLOW_HAS_CHOLMOD
#include <dlfcn.h>
#include <Eigen/CholmodSupport>
#endif

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <ctime>
#include <mutex>
#include <string>

namespace cutflow {

namespace {
std::atomic<long> g_analyses{0}, g_factorizations{0}, g_solves{0};
std::atomic<long long> g_factorization_ns{0};  // wall time inside numeric factorizations
// Thread CPU time inside analyze(), numeric factorizations and solves, summed over threads.
std::atomic<long long> g_analysis_cpu_ns{0}, g_factorization_cpu_ns{0}, g_solve_cpu_ns{0};

std::atomic<int> g_phase_depth{0};  // open FactorizationPhase scopes

long long now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

// Adds the thread CPU time of its scope to `sum`.
struct CpuTimer {
  std::atomic<long long>& sum;
  long long start = thread_cpu_ns();
  explicit CpuTimer(std::atomic<long long>& s) : sum(s) {}
  ~CpuTimer() { sum += thread_cpu_ns() - start; }
};

// Adds the wall time of its scope to g_factorization_ns, unless a FactorizationPhase counts it.
struct FactorizationTimer {
  long long start = now_ns();
  ~FactorizationTimer() {
    if (g_phase_depth.load() == 0) g_factorization_ns += now_ns() - start;
  }
};
}  // namespace

long long thread_cpu_ns() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<long long>(t.tv_sec) * 1000000000LL + t.tv_nsec;
}

FactorizationPhase::FactorizationPhase() : start_ns_(now_ns()) {
  if (g_phase_depth++ != 0) start_ns_ = -1;  // an outer phase counts this time
}

FactorizationPhase::~FactorizationPhase() {
  if (start_ns_ >= 0) g_factorization_ns += now_ns() - start_ns_;
  --g_phase_depth;
}

// === implementation ===========================================================================

namespace {
// A multithreaded BLAS sums in a thread-count-dependent order, so results differ in their last
// bits between thread counts. The default is one thread (byte-identical outputs on every
// machine); set_solver_threads() trades that for speed in CHOLMOD's supernodal BLAS calls.
std::atomic<int> g_blas_threads{1};

// OpenBLAS is found at run time, so any BLAS still links (another BLAS keeps its own default).
void apply_blas_threads() {
#ifdef CUTFLOW_HAS_CHOLMOD
  using SetThreads = void (*)(int);
  static const auto set =
      reinterpret_cast<SetThreads>(dlsym(RTLD_DEFAULT, "openblas_set_num_threads"));
  static int applied = 0;
  static std::mutex m;
  std::lock_guard<std::mutex> lock(m);
  if (set && applied != g_blas_threads.load()) {
    applied = g_blas_threads.load();
    set(applied);
  }
#endif
}
}  // namespace

void set_solver_threads(int threads) {
  g_blas_threads = std::max(1, threads);
  apply_blas_threads();
}

int solver_threads() { return g_blas_threads.load(); }

#ifdef CUTFLOW_HAS_CHOLMOD
namespace {
// Eigen's supernodal LLT plus one operation it lacks: taking over another solver's symbolic
// analysis (a copy of its CHOLMOD factor), so that factorizations of many matrices with one
// pattern cost a single analysis.
class CholmodLLT : public Eigen::CholmodSupernodalLLT<SparseMatrix, Eigen::Lower> {
 public:
  bool adopt_analysis(const CholmodLLT& other) {
    if (!other.m_analysisIsOk || !other.m_cholmodFactor) return false;
    cholmod_factor* copy = cholmod_copy_factor(other.m_cholmodFactor, &cholmod());
    if (!copy) return false;
    if (m_cholmodFactor) cholmod_free_factor(&m_cholmodFactor, &cholmod());
    m_cholmodFactor = copy;
    this->m_isInitialized = true;
    m_info = Eigen::Success;
    m_analysisIsOk = true;
    m_factorizationIsOk = false;
    return true;
  }

  // analyzePattern() with a caller's fill-reducing order instead of CHOLMOD's own choice (only
  // the symbolic factorization is computed, no ordering).
  bool analyze_with_order(const SparseMatrix& A, const std::vector<int>& order) {
    if (m_cholmodFactor) cholmod_free_factor(&m_cholmodFactor, &cholmod());
    cholmod_sparse view = Eigen::viewAsCholmod(A.selfadjointView<Eigen::Lower>());
    cholmod_common& c = cholmod();
    const int methods = c.nmethods, ordering = c.method[0].ordering;
    c.nmethods = 1;
    c.method[0].ordering = CHOLMOD_GIVEN;
    std::vector<int> perm(order);  // CHOLMOD takes a non-const pointer
    m_cholmodFactor = cholmod_analyze_p(&view, perm.data(), nullptr, 0, &c);
    c.nmethods = methods;
    c.method[0].ordering = ordering;
    this->m_isInitialized = true;
    m_analysisIsOk = m_cholmodFactor != nullptr;
    m_info = m_analysisIsOk ? Eigen::Success : Eigen::NumericalIssue;
    m_factorizationIsOk = false;
    return m_analysisIsOk;
  }

  // The fill-reducing order of the current analysis (L->Perm), empty without one.
  std::vector<int> order() const {
    if (!m_cholmodFactor || !m_cholmodFactor->Perm) return {};
    const int* p = static_cast<const int*>(m_cholmodFactor->Perm);
    return std::vector<int>(p, p + m_cholmodFactor->n);
  }
};
}  // namespace
#endif

struct PositiveDefiniteSolver::Impl {
  SolverBackend backend = SolverBackend::EigenLDLT;
  std::string context;
  int n = -1;               // size of the analyzed matrix, −1 before analyze()
  bool simplicial = false;  // set_simplicial(): CHOLMOD's simplicial LDLᵀ at the next analysis
  bool is_factored = false;
  // Pattern of the analyzed matrix, kept to detect a factorize() call with another pattern.
  std::vector<SparseMatrix::StorageIndex> outer, inner;

#ifdef CUTFLOW_HAS_CHOLMOD
  CholmodLLT cholmod;
#endif
  Eigen::SimplicialLDLT<SparseMatrix, Eigen::Lower> ldlt;

  std::string where() const {
    const std::string b = backend == SolverBackend::Cholmod ? "CHOLMOD" : "Eigen LDLT";
    return "linear solver (" + b + (context.empty() ? "" : ", " + context) + ")";
  }
  std::string size_text(const SparseMatrix& A) const {
    return " [matrix " + std::to_string(A.rows()) + "x" + std::to_string(A.cols()) + ", nnz " +
           std::to_string(A.nonZeros()) + "]";
  }

  bool same_pattern(const SparseMatrix& A) const {
    if (A.rows() != n || A.nonZeros() != static_cast<Eigen::Index>(inner.size())) return false;
    return std::equal(outer.begin(), outer.end(), A.outerIndexPtr()) &&
           std::equal(inner.begin(), inner.end(), A.innerIndexPtr());
  }

  void analyze(const SparseMatrix& A_in, const std::vector<int>* order = nullptr) {
    CUTFLOW_CHECK(A_in.rows() == A_in.cols(), where() + ": matrix is not square" + size_text(A_in));
    CUTFLOW_CHECK(!order || static_cast<Eigen::Index>(order->size()) == A_in.rows(),
                  where() + ": order has the wrong size" + size_text(A_in));
    SparseMatrix A = A_in;
    A.makeCompressed();
    n = static_cast<int>(A.rows());
    outer.assign(A.outerIndexPtr(), A.outerIndexPtr() + A.outerSize() + 1);
    inner.assign(A.innerIndexPtr(), A.innerIndexPtr() + A.nonZeros());
    is_factored = false;
    if (n == 0) return;
    ++g_analyses;
    const CpuTimer cpu(g_analysis_cpu_ns);
#ifdef CUTFLOW_HAS_CHOLMOD
    if (backend == SolverBackend::Cholmod) {
      apply_blas_threads();
      cholmod.cholmod().print = 0;  // we report failures ourselves, with context
      cholmod.cholmod().supernodal = simplicial ? CHOLMOD_SIMPLICIAL : CHOLMOD_SUPERNODAL;
      if (order)
        cholmod.analyze_with_order(A, *order);
      else
        cholmod.analyzePattern(A);
      if (cholmod.info() != Eigen::Success)
        throw SolverError(where() + ": symbolic analysis failed" + size_text(A));
      return;
    }
#endif
    ldlt.analyzePattern(A);
    if (ldlt.info() != Eigen::Success)
      throw SolverError(where() + ": symbolic analysis failed" + size_text(A));
  }

  void factorize(const SparseMatrix& A_in) {
    SparseMatrix compressed;  // a copy only when the input is not compressed already
    if (!A_in.isCompressed()) {
      compressed = A_in;
      compressed.makeCompressed();
    }
    const SparseMatrix& A = A_in.isCompressed() ? A_in : compressed;
    // A different pattern would silently use a wrong elimination tree: analyze again instead.
    if (n < 0 || !same_pattern(A)) analyze(A);
    is_factored = false;
    // CHOLMOD does not reliably flag NaN entries, so check them before factoring.
    for (Eigen::Index k = 0; k < A.nonZeros(); ++k)
      if (!std::isfinite(A.valuePtr()[k]))
        throw SolverError(where() + ": matrix has a non-finite entry" + size_text(A));
    if (n == 0) {
      is_factored = true;
      return;
    }
    ++g_factorizations;
    const FactorizationTimer timer;
    const CpuTimer cpu(g_factorization_cpu_ns);
#ifdef CUTFLOW_HAS_CHOLMOD
    if (backend == SolverBackend::Cholmod) {
      cholmod.factorize(A);
      if (cholmod.info() != Eigen::Success)
        throw SolverError(where() + ": factorization failed, matrix is not positive definite" +
                          size_text(A));
      is_factored = true;
      return;
    }
#endif
    ldlt.factorize(A);
    // LDLᵀ succeeds on indefinite matrices; positive definiteness is D > 0.
    if (ldlt.info() != Eigen::Success || !ldlt.vectorD().allFinite() ||
        ldlt.vectorD().minCoeff() <= 0)
      throw SolverError(where() + ": factorization failed, matrix is not positive definite" +
                        size_text(A));
    is_factored = true;
  }

  Eigen::MatrixXd solve(const Eigen::MatrixXd& b) const {
    if (!is_factored) throw SolverError(where() + ": solve() called before factorize()");
    if (b.rows() != n)
      throw SolverError(where() + ": right-hand side has " + std::to_string(b.rows()) +
                        " rows, matrix has " + std::to_string(n));
    if (!b.allFinite())
      throw SolverError(where() +
                        ": right-hand side has a non-finite entry (n=" + std::to_string(n) + ")");
    if (n == 0) return b;
    ++g_solves;
    const CpuTimer cpu(g_solve_cpu_ns);
    Eigen::MatrixXd x;
#ifdef CUTFLOW_HAS_CHOLMOD
    if (backend == SolverBackend::Cholmod)
      x = cholmod.solve(b);
    else
#endif
      x = ldlt.solve(b);
    if (!x.allFinite())
      throw SolverError(where() + ": solution has a non-finite entry (n=" + std::to_string(n) +
                        ")");
    return x;
  }
};

// === public class =============================================================================

PositiveDefiniteSolver::PositiveDefiniteSolver(SolverBackend backend)
    : impl_(std::make_unique<Impl>()) {
  if (backend == SolverBackend::Cholmod && !has_cholmod())
    throw SolverError("linear solver: CHOLMOD requested but cutflow was built without it");
  if (backend == SolverBackend::Auto)
    backend = has_cholmod() ? SolverBackend::Cholmod : SolverBackend::EigenLDLT;
  impl_->backend = backend;
}

PositiveDefiniteSolver::~PositiveDefiniteSolver() = default;
PositiveDefiniteSolver::PositiveDefiniteSolver(PositiveDefiniteSolver&&) noexcept = default;
PositiveDefiniteSolver& PositiveDefiniteSolver::operator=(PositiveDefiniteSolver&&) noexcept =
    default;

void PositiveDefiniteSolver::analyze(const SparseMatrix& A) { impl_->analyze(A); }

void PositiveDefiniteSolver::analyze(const SparseMatrix& A, const std::vector<int>& order) {
  impl_->analyze(A, &order);
}

std::vector<int> PositiveDefiniteSolver::order() const {
#ifdef CUTFLOW_HAS_CHOLMOD
  if (impl_->backend == SolverBackend::Cholmod && impl_->n > 0) return impl_->cholmod.order();
#endif
  return {};
}

bool PositiveDefiniteSolver::adopt_analysis(const PositiveDefiniteSolver& analyzed) {
#ifdef CUTFLOW_HAS_CHOLMOD
  const Impl& other = *analyzed.impl_;
  if (impl_->backend != SolverBackend::Cholmod || other.backend != SolverBackend::Cholmod ||
      other.n <= 0 || !impl_->cholmod.adopt_analysis(other.cholmod))
    return false;
  impl_->n = other.n;
  impl_->outer = other.outer;
  impl_->inner = other.inner;
  impl_->is_factored = false;
  impl_->cholmod.cholmod().print = 0;
  return true;
#else
  (void)analyzed;
  return false;
#endif
}
void PositiveDefiniteSolver::factorize(const SparseMatrix& A) { impl_->factorize(A); }
void PositiveDefiniteSolver::compute(const SparseMatrix& A) {
  impl_->analyze(A);
  impl_->factorize(A);
}

Eigen::MatrixXd PositiveDefiniteSolver::solve(const Eigen::MatrixXd& b) const {
  return impl_->solve(b);
}
Eigen::VectorXd PositiveDefiniteSolver::solve(const Eigen::VectorXd& b) const {
  return impl_->solve(Eigen::MatrixXd(b)).col(0);
}

SolverBackend PositiveDefiniteSolver::backend() const { return impl_->backend; }
int PositiveDefiniteSolver::rows() const { return impl_->is_factored ? impl_->n : 0; }

bool PositiveDefiniteSolver::has_cholmod() {
#ifdef CUTFLOW_HAS_CHOLMOD
  return true;
#else
  return false;
#endif
}

SolverStatistics PositiveDefiniteSolver::statistics() {
  SolverStatistics s;
  s.analyses = g_analyses.load();
  s.factorizations = g_factorizations.load();
  s.solves = g_solves.load();
  s.factorization_seconds = 1e-9 * static_cast<double>(g_factorization_ns.load());
  s.analysis_cpu_seconds = 1e-9 * static_cast<double>(g_analysis_cpu_ns.load());
  s.factorization_cpu_seconds = 1e-9 * static_cast<double>(g_factorization_cpu_ns.load());
  s.solve_cpu_seconds = 1e-9 * static_cast<double>(g_solve_cpu_ns.load());
  return s;
}

void PositiveDefiniteSolver::set_context(std::string context) {
  impl_->context = std::move(context);
}
void PositiveDefiniteSolver::set_simplicial(bool simplicial) { impl_->simplicial = simplicial; }

// === principal_submatrix ======================================================================

SparseMatrix principal_submatrix(const SparseMatrix& A, const std::vector<int>& idx) {
  CUTFLOW_CHECK(A.rows() == A.cols(), "principal_submatrix: matrix is not square");
  // new_index[old] = position in idx, or −1 when the row/column is dropped.
  std::vector<int> new_index(static_cast<size_t>(A.rows()), -1);
  for (size_t k = 0; k < idx.size(); ++k) {
    const int i = idx[k];
    CUTFLOW_CHECK(i >= 0 && i < A.rows(), "principal_submatrix: index " + std::to_string(i) +
                                              " out of range [0, " + std::to_string(A.rows()) +
                                              ")");
    CUTFLOW_CHECK(new_index[i] < 0,
                  "principal_submatrix: index " + std::to_string(i) + " appears twice");
    new_index[i] = static_cast<int>(k);
  }
  std::vector<Triplet> triplets;
  for (size_t k = 0; k < idx.size(); ++k)
    for (SparseMatrix::InnerIterator it(A, idx[k]); it; ++it) {
      const int r = new_index[it.row()];
      if (r >= 0) triplets.emplace_back(r, static_cast<int>(k), it.value());
    }
  const auto m = static_cast<Eigen::Index>(idx.size());
  SparseMatrix S(m, m);
  S.setFromTriplets(triplets.begin(), triplets.end());
  return S;
}

}  // namespace cutflow
