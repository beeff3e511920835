#include "cutflow/solve/dirichlet_solver.h"

#include "cutflow/core/errors.h"
#include "cutflow/core/parallel.h"
#include "cutflow/geometry/operators.h"

#include <algorithm>
#include <numeric>
#include <utility>

namespace cutflow {

void DirichletSolver::set_parent(const TriangleMesh& parent, const std::string& context) {
  const int n0 = parent.num_vertices();
  // Lower triangle of the vertex adjacency: the diagonal and every edge of every face.
  std::vector<Triplet> t;
  t.reserve(static_cast<size_t>(n0) + 3 * static_cast<size_t>(parent.num_faces()));
  for (int i = 0; i < n0; ++i) t.emplace_back(i, i, 1.0);
  for (int f = 0; f < parent.num_faces(); ++f)
    for (int c = 0; c < 3; ++c) {
      const int a = parent.F(f, c), b = parent.F(f, (c + 1) % 3);
      CUTFLOW_CHECK(a >= 0 && a < n0 && b >= 0 && b < n0,
                    context + ": face index out of range in the parent mesh");
      if (a != b) t.emplace_back(std::max(a, b), std::min(a, b), 1.0);
    }
  parent_A_ = SparseMatrix(n0, n0);
  parent_A_.setFromTriplets(t.begin(), t.end());
  parent_A_.makeCompressed();
  parent_n_ = n0;
  parent_F_ = parent.F;
  parent_slot_.resize(parent.num_faces(), 3);
  for (int f = 0; f < parent.num_faces(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int i = parent.F(f, (k + 1) % 3), j = parent.F(f, (k + 2) % 3);
      const int lo = std::min(i, j), hi = std::max(i, j);
      const auto* first = parent_A_.innerIndexPtr() + parent_A_.outerIndexPtr()[lo];
      const auto* last = parent_A_.innerIndexPtr() + parent_A_.outerIndexPtr()[lo + 1];
      const auto* pos = std::lower_bound(first, last, hi);
      parent_slot_(f, k) = lo == hi ? -1 : static_cast<int>(pos - parent_A_.innerIndexPtr());
    }
  // One fill-reducing order of the whole parent (CHOLMOD's choice, e.g. METIS on large meshes),
  // computed once: a block is analyzed with its restriction, which needs no ordering of its own
  // and fills no more than the whole order does on it.
  PositiveDefiniteSolver whole;
  whole.set_context(context);
  whole.analyze(parent_A_);
  const std::vector<int> order = whole.order();
  parent_rank_.assign(order.size(), 0);
  for (size_t k = 0; k < order.size(); ++k) parent_rank_[order[k]] = static_cast<int>(k);
  blocks_.clear();
  factored_ = false;
  use_parent_ = false;
}

void DirichletSolver::set_parent(const DirichletSolver& other) {
  CUTFLOW_CHECK(other.parent_n_ >= 0,
                "DirichletSolver::set_parent: the other solver has no parent");
  parent_A_ = other.parent_A_;
  parent_n_ = other.parent_n_;
  parent_F_ = other.parent_F_;
  parent_slot_ = other.parent_slot_;
  parent_rank_ = other.parent_rank_;
  blocks_.clear();
  factored_ = false;
  use_parent_ = false;
}

namespace {
// Blocks smaller than this are factored simplicially (PositiveDefiniteSolver::set_simplicial:
// a cut into 10 regions leaves blocks of 10²–10⁴ vertices, where the supernodal factorization
// costs 1.3–7× more; the crossover was measured between 8000 and 12000 rows).
constexpr int kSimplicialBelow = 10000;

int find_root(std::vector<int>& root, int v) {
  while (root[v] != v) v = root[v] = root[root[v]];  // path halving
  return v;
}
}  // namespace

// Assembles L restricted to the parent vertices into the parent pattern straight from the faces'
// cotangents, without forming L: each face adds its stiffness ½cot(θ_k) on edge (i, j) to the
// pattern (free–free couplings, marked in coupled_, and diagonals) or to L_IB (free–fixed, rows:
// free parent vertices). Free vertices joined by a coupling are united in block_root_. Returns
// false, leaving the solver unchanged, when L does not fit (a free cut vertex, a coupling that is
// not a parent edge).
bool DirichletSolver::assemble_parent_from_faces(const TriangleMesh& tm,
                                                 const Eigen::MatrixX3d& cot,
                                                 const std::vector<char>& fixed,
                                                 const std::vector<int>* face_parent) {
  const int n0 = parent_n_, n = tm.num_vertices();
  if (n0 < 0 || n < n0) return false;
  for (int i = n0; i < n; ++i)
    if (!fixed[i]) return false;
  if (face_parent && static_cast<int>(face_parent->size()) != tm.num_faces()) face_parent = nullptr;
  const auto* outer = parent_A_.outerIndexPtr();
  const auto* inner = parent_A_.innerIndexPtr();
  std::vector<double> values(static_cast<size_t>(parent_A_.nonZeros()), 0.0);
  // The diagonal is summed per vertex (the same terms in the same order as into values[outer[i]],
  // so the same numbers) and copied in at the end: one indirection less on the hottest access.
  std::vector<double> diagonal(static_cast<size_t>(n0), 0.0);
  std::vector<char> coupled(values.size(), 0);
  std::vector<int> root(static_cast<size_t>(n0), -1);
  for (int i = 0; i < n0; ++i)
    if (!fixed[i]) root[i] = i;
  std::vector<Triplet> ib;
  const int num_parent_faces = static_cast<int>(parent_F_.rows());
  for (int f = 0; f < tm.num_faces(); ++f) {
    if (cot(f, 0) == 0.0 && cot(f, 1) == 0.0 && cot(f, 2) == 0.0) continue;  // degenerate face
    // A face that is its parent face (same corners, same order) has its entries in the table.
    int pf = face_parent ? (*face_parent)[f] : -1;
    if (pf >= 0 && !(pf < num_parent_faces && tm.F(f, 0) == parent_F_(pf, 0) &&
                     tm.F(f, 1) == parent_F_(pf, 1) && tm.F(f, 2) == parent_F_(pf, 2)))
      pf = -1;
    for (int k = 0; k < 3; ++k) {
      const int i = tm.F(f, (k + 1) % 3), j = tm.F(f, (k + 2) % 3);
      const double w = 0.5 * cot(f, k);
      const bool free_i = !fixed[i], free_j = !fixed[j];  // free implies a parent vertex
      if (free_i) diagonal[i] += w;
      if (free_j) diagonal[j] += w;
      if (free_i && free_j) {
        const int lo = std::min(i, j), hi = std::max(i, j);
        std::ptrdiff_t at = pf >= 0 ? parent_slot_(pf, k) : -1;
        if (at < 0) {
          const auto* first = inner + outer[lo];
          const auto* last = inner + outer[lo + 1];
          const auto* pos = std::lower_bound(first, last, hi);
          if (pos == last || *pos != hi) return false;
          at = pos - inner;
        }
        if (lo == hi)  // a face with a repeated corner: the entry is the diagonal
          diagonal[lo] -= w;
        else
          values[at] -= w;
        coupled[at] = 1;
        const int ri = find_root(root, i), rj = find_root(root, j);
        if (ri != rj) root[std::max(ri, rj)] = std::min(ri, rj);  // the root is the smallest
      } else if (free_i) {
        ib.emplace_back(i, j, -w);
      } else if (free_j) {
        ib.emplace_back(j, i, -w);
      }
    }
  }
  for (int i = 0; i < n0; ++i) values[outer[i]] = diagonal[i];
  std::copy(values.begin(), values.end(), parent_A_.valuePtr());
  coupled_ = std::move(coupled);
  block_root_ = std::move(root);
  L_IB_ = SparseMatrix(n0, n);
  L_IB_.setFromTriplets(ib.begin(), ib.end());
  return true;
}

namespace {
// Positions of the sorted `sub` in the sorted `super`, or an empty vector if `sub` ⊄ `super`.
std::vector<int> positions_in(const std::vector<int>& sub, const std::vector<int>& super) {
  std::vector<int> pos;
  pos.reserve(sub.size());
  auto it = super.begin();
  for (const int v : sub) {
    it = std::lower_bound(it, super.end(), v);
    if (it == super.end() || *it != v) return {};
    pos.push_back(static_cast<int>(it - super.begin()));
  }
  return pos;
}
}  // namespace

// Splits the assembled parent-pattern matrix into its diagonal blocks and factors each, largest
// first, on all cores. A block's matrix lives on its domain, a superset of its free vertices
// where the others get identity rows and explicit zero couplings. A block whose free vertices
// lie in the domain of a block of the last factor() (it kept or lost vertices, e.g. on the side
// the cut moved into) takes over that block's pattern and solver, so it is factored numerically
// only; the others are analyzed on their own vertices. (Padding new domains with rings of
// vertices, so that growing blocks fit too, was measured slower: the padding's fill costs more
// than the analyses it saves.)
void DirichletSolver::factor_blocks(const std::string& context) {
  const int n0 = parent_n_;
  std::vector<int> block_of(static_cast<size_t>(n0), -1);
  std::vector<std::vector<int>> members;
  for (int v = 0; v < n0; ++v) {
    if (block_root_[v] < 0) continue;
    const int r = find_root(block_root_, v);  // r ≤ v: the block's smallest vertex came first
    if (r == v) {
      block_of[v] = static_cast<int>(members.size());
      members.emplace_back();
    }
    block_of[v] = block_of[r];
    members[block_of[v]].push_back(v);
  }
  // Match each new block with the old block that held its first vertex that was free before.
  std::vector<int> old_owner(static_cast<size_t>(n0), -1);
  for (int b = 0; b < static_cast<int>(blocks_.size()); ++b)
    for (const int local : blocks_[b].free_local) old_owner[blocks_[b].domain[local]] = b;
  std::vector<char> claimed(blocks_.size(), 0);
  std::vector<Block> blocks(members.size());
  for (size_t b = 0; b < members.size(); ++b) {
    Block& block = blocks[b];
    int old = -1;
    for (const int v : members[b])
      if (old_owner[v] >= 0) {
        old = old_owner[v];
        break;
      }
    if (old >= 0 && !claimed[old]) {
      std::vector<int> local = positions_in(members[b], blocks_[old].domain);
      if (!local.empty()) {
        claimed[old] = 1;
        block.domain = std::move(blocks_[old].domain);
        block.free_local = std::move(local);
        block.A = std::move(blocks_[old].A);
        block.solver = std::move(blocks_[old].solver);
      }
    }
    block.vertices = std::move(members[b]);
    block.solver.set_context(context);
  }
  std::sort(blocks.begin(), blocks.end(), [](const Block& a, const Block& b) {
    return a.vertices.size() > b.vertices.size() ||
           (a.vertices.size() == b.vertices.size() && a.vertices.front() < b.vertices.front());
  });
  blocks_.clear();  // no stale blocks if a factorization throws
  int analyses = 0;
  for (Block& block : blocks)
    if (block.domain.empty()) {  // a new pattern
      block.domain = block.vertices;
      block.free_local.resize(block.vertices.size());
      std::iota(block.free_local.begin(), block.free_local.end(), 0);
      ++analyses;
    }
  block_analyses_ = analyses;

  const auto* outer = parent_A_.outerIndexPtr();
  const auto* inner = parent_A_.innerIndexPtr();
  const double* values = parent_A_.valuePtr();
  // Blocks are independent and each is factored exactly as alone: the result does not depend
  // on the number of threads. With a multithreaded BLAS the blocks go one at a time instead.
  const FactorizationPhase timing;
  parallel_for(
      static_cast<int>(blocks.size()),
      [&](int b) {
        Block& block = blocks[b];
        const auto& dom = block.domain;
        const int m = static_cast<int>(dom.size());
        std::vector<char> is_free(static_cast<size_t>(m), 0);
        for (const int local : block.free_local) is_free[local] = 1;
        // Position in the domain of each parent vertex (−1: outside), per thread: domains of
        // different blocks may overlap. Reset after use.
        thread_local std::vector<int> local_of;
        if (static_cast<int>(local_of.size()) != n0) local_of.assign(static_cast<size_t>(n0), -1);
        for (int c = 0; c < m; ++c) local_of[dom[c]] = c;
        // Lower triangle on the domain: the parent pattern restricted to it (ascending vertices
        // keep each column's rows ascending), values only between this block's free vertices.
        std::vector<SparseMatrix::StorageIndex> col(static_cast<size_t>(m) + 1, 0), row;
        std::vector<double> val;
        row.reserve(4 * static_cast<size_t>(m));
        val.reserve(row.capacity());
        for (int c = 0; c < m; ++c) {
          const int j = dom[c];
          row.push_back(c);  // the diagonal leads each lower column of parent_A_
          val.push_back(is_free[c] ? values[outer[j]] : 1.0);
          for (auto k = outer[j] + 1; k < outer[j + 1]; ++k) {
            const int local = local_of[inner[k]];
            if (local < 0) continue;
            row.push_back(static_cast<SparseMatrix::StorageIndex>(local));
            val.push_back(is_free[c] && coupled_[k] ? values[k] : 0.0);  // coupled: same block
          }
          col[c + 1] = static_cast<SparseMatrix::StorageIndex>(row.size());
        }
        for (int c = 0; c < m; ++c) local_of[dom[c]] = -1;
        const bool new_pattern = block.A.rows() != m;  // a reused block keeps its domain
        block.A = Eigen::Map<const SparseMatrix>(m, m, static_cast<Eigen::Index>(row.size()),
                                                 col.data(), row.data(), val.data());
        if (new_pattern) block.solver.set_simplicial(m < kSimplicialBelow);
        if (new_pattern && !parent_rank_.empty()) {
          // The domain in the whole's fill order (ranks are distinct: one order, sorted by value).
          std::vector<std::pair<int, int>> ranked(static_cast<size_t>(m));
          for (int c = 0; c < m; ++c) ranked[c] = {parent_rank_[dom[c]], c};
          std::sort(ranked.begin(), ranked.end());
          std::vector<int> local_order(static_cast<size_t>(m));
          for (int c = 0; c < m; ++c) local_order[c] = ranked[c].second;
          block.solver.analyze(block.A, local_order);
        }
        block.solver.factorize(block.A);  // numeric only, unless the pattern is new
      },
      solver_threads() > 1 ? 1 : 0);
  blocks_ = std::move(blocks);
}

void DirichletSolver::factor_general(const SparseMatrix& L, const std::vector<char>& fixed) {
  const int n = static_cast<int>(L.rows());
  interior_.clear();
  interior_of_.assign(n, -1);
  for (int i = 0; i < n; ++i)
    if (!fixed[i]) {
      interior_of_[i] = static_cast<int>(interior_.size());
      interior_.push_back(i);
    }
  // Split L into L_II (to factor) and L_IB (to move Dirichlet data to the right-hand side).
  std::vector<Triplet> ii, ib;
  for (int col = 0; col < n; ++col)
    for (SparseMatrix::InnerIterator it(L, col); it; ++it) {
      const int r = interior_of_[it.row()];
      if (r < 0) continue;
      if (fixed[col])
        ib.emplace_back(r, col, it.value());
      else
        ii.emplace_back(r, interior_of_[col], it.value());
    }
  const int m = static_cast<int>(interior_.size());
  SparseMatrix LII(m, m);
  LII.setFromTriplets(ii.begin(), ii.end());
  L_IB_ = SparseMatrix(m, n);
  L_IB_.setFromTriplets(ib.begin(), ib.end());
  // compute() analyzes L_II's own pattern.
  if (m > 0) solver_.compute(LII);
}

// What both factor() paths do first: validate and record the Dirichlet set.
void DirichletSolver::begin_factor(int n, const std::vector<char>& fixed,
                                   const std::string& context) {
  if (static_cast<int>(fixed.size()) != n) throw Error(context + ": fixed mask has wrong size");
  factored_ = false;
  fixed_ = fixed;
  num_interior_ = static_cast<int>(std::count(fixed.begin(), fixed.end(), char(0)));
  solver_.set_context(context);
}

void DirichletSolver::factor(const SparseMatrix& L, const std::vector<char>& fixed,
                             const std::string& context) {
  CUTFLOW_CHECK(L.rows() == L.cols(), context + ": matrix is not square");
  begin_factor(static_cast<int>(L.rows()), fixed, context);
  // The general path does not use the parent's pattern.
  use_parent_ = false;
  factor_general(L, fixed);
  factored_ = true;
}

void DirichletSolver::factor(const TriangleMesh& tm, const FaceOperators& faces,
                             const std::vector<char>& fixed, const std::string& context,
                             const std::vector<int>* face_parent) {
  CUTFLOW_CHECK(faces.cotan.rows() == tm.num_faces(),
                context + ": face cotangents do not match the mesh");
  begin_factor(tm.num_vertices(), fixed, context);
  use_parent_ = assemble_parent_from_faces(tm, faces.cotan, fixed, face_parent);
  if (use_parent_)
    factor_blocks(context);
  else
    factor_general(cotan_laplacian(tm, faces), fixed);
  factored_ = true;
}

// Validates f and g and returns g zeroed on the free rows (the Dirichlet data g_B).
Eigen::MatrixXd DirichletSolver::dirichlet_data(const Eigen::MatrixXd& f,
                                                const Eigen::MatrixXd& g) const {
  if (!factored_) throw SolverError("DirichletSolver::solve called before factor");
  const int n = static_cast<int>(fixed_.size());
  if (f.rows() != n || g.rows() != n || f.cols() != g.cols())
    throw SolverError("DirichletSolver::solve: right-hand side has the wrong shape");
  Eigen::MatrixXd gB = g;
  for (int i = 0; i < n; ++i)
    if (!fixed_[i]) gB.row(i).setZero();
  return gB;
}

// Parent mode: block `block`'s solution, one column per entry of `columns`, on its free
// vertices. rhs = f − L_IB g_B on the parent vertices. Columns whose right-hand side is zero on
// the block are not solved (their solution is exactly zero there).
Eigen::MatrixXd DirichletSolver::solve_block(const Block& block, const Eigen::MatrixXd& rhs,
                                             const std::vector<Eigen::Index>& columns) const {
  const auto& vs = block.vertices;
  const auto m = static_cast<Eigen::Index>(block.domain.size());
  const auto k = static_cast<Eigen::Index>(columns.size());
  Eigen::MatrixXd local = Eigen::MatrixXd::Zero(m, k);  // zero on vertices not free here
  for (size_t r = 0; r < vs.size(); ++r)
    for (Eigen::Index c = 0; c < k; ++c) local(block.free_local[r], c) = rhs(vs[r], columns[c]);
  std::vector<Eigen::Index> active;
  for (Eigen::Index c = 0; c < k; ++c)
    if (!local.col(c).isZero(0.0)) active.push_back(c);
  Eigen::MatrixXd x = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(vs.size()), k);
  if (active.empty()) return x;
  Eigen::MatrixXd packed(m, static_cast<Eigen::Index>(active.size()));
  for (size_t c = 0; c < active.size(); ++c) packed.col(c) = local.col(active[c]);
  const Eigen::MatrixXd solved = block.solver.solve(packed);
  for (size_t c = 0; c < active.size(); ++c)
    for (size_t r = 0; r < vs.size(); ++r) x(r, active[c]) = solved(block.free_local[r], c);
  return x;
}

Eigen::MatrixXd DirichletSolver::solve(const Eigen::MatrixXd& f, const Eigen::MatrixXd& g) const {
  const Eigen::MatrixXd gB = dirichlet_data(f, g);
  Eigen::MatrixXd x = gB;
  if (use_parent_) {
    const Eigen::MatrixXd rhs = f.topRows(parent_n_) - L_IB_ * gB;
    std::vector<Eigen::Index> all(static_cast<size_t>(f.cols()));
    std::iota(all.begin(), all.end(), 0);
    parallel_for(static_cast<int>(blocks_.size()), [&](int b) {
      const Eigen::MatrixXd xb = solve_block(blocks_[b], rhs, all);
      const auto& vs = blocks_[b].vertices;
      for (size_t r = 0; r < vs.size(); ++r) x.row(vs[r]) = xb.row(r);
    });
    return x;
  }
  const int m = static_cast<int>(interior_.size());
  if (m == 0) return x;
  Eigen::MatrixXd rhs = -(L_IB_ * gB);
  for (int r = 0; r < m; ++r) rhs.row(r) += f.row(interior_[r]);
  const Eigen::MatrixXd xI = solver_.solve(rhs);
  for (int r = 0; r < m; ++r) x.row(interior_[r]) = xI.row(r);
  return x;
}

Eigen::VectorXd DirichletSolver::solve_entries(const Eigen::MatrixXd& f, const Eigen::MatrixXd& g,
                                               const std::vector<int>& column) const {
  const int n = static_cast<int>(fixed_.size());
  if (static_cast<int>(column.size()) != n)
    throw SolverError("DirichletSolver::solve_entries: column list has the wrong size");
  for (const int c : column)
    if (c < 0 || c >= f.cols())
      throw SolverError("DirichletSolver::solve_entries: column index out of range");
  if (!use_parent_) {
    const Eigen::MatrixXd x = solve(f, g);
    Eigen::VectorXd out(n);
    for (int i = 0; i < n; ++i) out[i] = x(i, column[i]);
    return out;
  }
  const Eigen::MatrixXd gB = dirichlet_data(f, g);
  Eigen::VectorXd out(n);
  for (int i = 0; i < n; ++i) out[i] = gB(i, column[i]);  // free rows are overwritten below
  const Eigen::MatrixXd rhs = f.topRows(parent_n_) - L_IB_ * gB;
  parallel_for(static_cast<int>(blocks_.size()), [&](int b) {
    const auto& vs = blocks_[b].vertices;
    // The block's wanted columns, usually one (a region's blocks want the region's column).
    std::vector<Eigen::Index> wanted;
    for (const int v : vs)
      if (std::find(wanted.begin(), wanted.end(), column[v]) == wanted.end())
        wanted.push_back(column[v]);
    const Eigen::MatrixXd xb = solve_block(blocks_[b], rhs, wanted);
    for (size_t r = 0; r < vs.size(); ++r)
      out[vs[r]] = xb(static_cast<Eigen::Index>(r),
                      std::find(wanted.begin(), wanted.end(), column[vs[r]]) - wanted.begin());
  });
  return out;
}

}  // namespace cutflow
