#pragma once
/// \file dirichlet_solver.h
/// \brief Poisson problems L x = f with Dirichlet values on a vertex subset (paper Eq. 26–27):
/// factors L_II once and solves many right-hand sides, in one multi-column solve.
///
/// Parent-pattern mode (the cut flow's fast path). A cut mesh refines a fixed parent mesh: its
/// vertices [0, n₀) are the parent's, the rest are cut vertices. When every cut vertex is fixed,
/// the unknowns are parent vertices, and two of them are coupled in the cut mesh only through a
/// sub-face of a parent face they share, i.e. along a parent edge. So each factor(tm, faces, …)
/// adds the faces' stiffness straight into the parent's edge pattern, with no assembled L.
///
/// The cut separates the unknowns: L_II is block diagonal, one block per connected piece of the
/// free vertices (each side of each cut loop, each region). The blocks are factored separately,
/// on all cores: their factors together hold far fewer entries than a factor of the whole
/// Laplacian (whose ordering must treat the cut couplings as present), so one factor() costs less
/// than one factorization of the parent's Laplacian. set_parent() computes one fill-reducing
/// order of the whole parent; a new block is analyzed with its restriction (a symbolic
/// factorization, no ordering). A block keeps its analysis from one factor() to the next while
/// its free vertices stay within the vertices it was analyzed on (a block the cut moves into
/// loses vertices, which become identity rows). solve() solves each block only for the columns
/// with a non-zero right-hand side in it. A mesh that does not fit (a free cut vertex, a coupling
/// off the parent pattern) falls back to the general path, as does factor(L, …) of an assembled
/// matrix.

#include "cutflow/geometry/operators.h"
#include "cutflow/geometry/triangle_mesh.h"
#include "cutflow/solve/linear_solver.h"

#include <string>
#include <vector>

namespace cutflow {

class DirichletSolver {
 public:
  /// \brief Parent-pattern mode: records the lower triangle of the parent's vertex adjacency
  /// (diagonal + edges of `parent`'s faces) and a fill-reducing order of it (one symbolic
  /// analysis of the whole parent), used by every later factor() of a cut mesh of `parent`
  /// whose vertices ≥ #V(parent) are all fixed.
  /// \param context used in error messages
  void set_parent(const TriangleMesh& parent, const std::string& context);
  /// \brief set_parent() with the parent of `other` (its pattern and order copied, not
  /// recomputed: a second solver on the same parent, e.g. the flows' velocity extension).
  /// \throws InvalidInputError if set_parent() was never called on `other`.
  void set_parent(const DirichletSolver& other);

  /// \brief Factors the interior block L_II of `L` for the vertices with fixed[i] == 0 (general
  /// path: analyzes L_II's own pattern).
  /// \param L #V×#V symmetric PSD matrix (cotan Laplacian); L_II must be positive definite, i.e.
  ///        every connected component must hold a fixed vertex.
  /// \throws SolverError if L_II is not positive definite.
  void factor(const SparseMatrix& L, const std::vector<char>& fixed, const std::string& context);

  /// \brief factor() of the cotan Laplacian of `tm`, given its face cotangents, without forming
  /// L: in parent-pattern mode each face's stiffness is added straight into the analyzed pattern.
  /// Same matrix as factor(cotan_laplacian(tm), fixed, context) up to summation order.
  /// \param face_parent optional, #F(tm): the parent face of each face (a cut mesh's
  ///        face_parent). A face with its parent face's three corners then finds its edges' entries
  ///        from a table made by set_parent() instead of searching the pattern; same matrix.
  void factor(const TriangleMesh& tm, const FaceOperators& faces, const std::vector<char>& fixed,
              const std::string& context, const std::vector<int>* face_parent = nullptr);

  /// \brief Solves L_II x_I = f_I − L_IB g_B for every column; x_B = g_B.
  /// \param f #V×k integrated sources (only interior rows are read)
  /// \param g #V×k Dirichlet values (only fixed rows are read)
  /// \returns #V×k solutions.
  Eigen::MatrixXd solve(const Eigen::MatrixXd& f, const Eigen::MatrixXd& g) const;

  /// \brief Entry i of column column[i] of solve(f, g), for every vertex i: only the entries
  /// asked for are computed (in parent-pattern mode each block solves only the columns its
  /// vertices ask for; a region's blocks usually ask for one).
  /// \param column #V indices in [0, k)
  /// \returns #V values.
  Eigen::VectorXd solve_entries(const Eigen::MatrixXd& f, const Eigen::MatrixXd& g,
                                const std::vector<int>& column) const;

  const std::vector<char>& fixed() const { return fixed_; }
  int num_interior() const { return num_interior_; }
  bool is_factored() const { return factored_; }
  /// \brief Whether the last factor() used the parent pattern (factored by blocks).
  bool used_parent_pattern() const { return use_parent_; }
  /// \brief Parent-pattern mode: the number of blocks of the last factor(), and how many of
  /// them needed a new symbolic analysis.
  int num_blocks() const { return static_cast<int>(blocks_.size()); }
  int num_block_analyses() const { return block_analyses_; }

 private:
  // One diagonal block of L_II in parent-pattern mode, factored on its domain.
  struct Block {
    std::vector<int> vertices;    // its free parent vertices, ascending
    std::vector<int> domain;      // parent vertices of its matrix, ascending, ⊇ vertices
    std::vector<int> free_local;  // position in `domain` of each of `vertices`
    SparseMatrix A;               // lower triangle on the domain
    PositiveDefiniteSolver solver;
  };

  void begin_factor(int n, const std::vector<char>& fixed, const std::string& context);
  bool assemble_parent_from_faces(const TriangleMesh& tm, const Eigen::MatrixX3d& cot,
                                  const std::vector<char>& fixed,
                                  const std::vector<int>* face_parent);
  void factor_blocks(const std::string& context);
  void factor_general(const SparseMatrix& L, const std::vector<char>& fixed);
  Eigen::MatrixXd dirichlet_data(const Eigen::MatrixXd& f, const Eigen::MatrixXd& g) const;
  Eigen::MatrixXd solve_block(const Block& block, const Eigen::MatrixXd& rhs,
                              const std::vector<Eigen::Index>& columns) const;

  std::vector<char> fixed_;
  int num_interior_ = 0;
  std::vector<int> interior_;     // general mode: interior index → vertex
  std::vector<int> interior_of_;  // general mode: vertex → interior index or −1
  // Rows: interior index (general mode) or parent vertex (parent mode); columns: every vertex,
  // only fixed ones non-zero.
  SparseMatrix L_IB_;
  PositiveDefiniteSolver solver_;  // general mode
  bool factored_ = false;
  // Parent-pattern mode.
  int parent_n_ = -1;          // n₀, −1 without set_parent()
  SparseMatrix parent_A_;      // n₀×n₀ lower triangle, fixed pattern, values per factor()
  Eigen::MatrixX3i parent_F_;  // the parent's faces
  // Per parent face and corner k: the entry of parent_A_ of the edge opposite k (−1: a repeated
  // corner, searched instead).
  Eigen::MatrixX3i parent_slot_;
  std::vector<char> coupled_;     // per entry of parent_A_: a free–free coupling of this cut
  std::vector<int> block_root_;   // union–find over free parent vertices (−1: fixed)
  std::vector<int> parent_rank_;  // position of each parent vertex in the whole's fill order
  std::vector<Block> blocks_;     // the current factorization, largest block first
  int block_analyses_ = 0;
  bool use_parent_ = false;  // the current factorization is in parent mode
};

}  // namespace cutflow
