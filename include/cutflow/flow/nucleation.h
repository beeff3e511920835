#pragma once
/// \file nucleation.h
/// \brief Nucleation of new cuts from the topological derivative (beyond the paper: its Sec. 8
/// notes that the flow only moves the cut components it has and never adds one).
///
/// A new cut is a small geodesic disk B_r around the vertex x₀ of largest |u| of a patch (one
/// component of one region), made a new region: its rim is a new closed cut, on which u = 0.
///
/// **The criterion (topological derivative of a Dirichlet hole).** Let g solve L g = δ_{x₀} on
/// the current cut mesh (the Yamabe operator with its Dirichlet set: one back-substitution with
/// the flow's factorization), so that in the smooth limit g ≈ (1/2π) log(R/ρ) near x₀ (R the
/// patch's conformal radius at x₀). Pinning u to 0 on ∂B_r changes u by δu ≈ −ū w_r, with
/// ū the mean of u on ∂B_r and w_r = min(g/ḡ_r, 1) the disk's capacity potential (ḡ_r the mean
/// of g on ∂B_r). For the Dirichlet energy this lowers E_D by ū²·cap(B_r), cap = 1/ḡ_r ≈
/// 2π/log(R/r) (the energy of w_r), while the rim adds α_L |∂B_r| ≈ α_L 2πr (+ ∫η ds with a
/// seam penalty) to E_total:
///
///     ΔE_total(r) ≈ −ū²/ḡ_r + α_L·|∂B_r|.
///
/// The gain falls only logarithmically as r → 0 while the cost is linear in r, so in the smooth
/// setting a small enough disk always pays (where u ≠ 0); on the mesh r is at least min_radius
/// mean edge lengths, which is what makes the test non-trivial. For every energy (Hencky,
/// rescaled Dirichlet too) the prediction evaluates the energy of the predicted scale factor
/// u − ū w_r on the current cut mesh (for Dirichlet this is −ū²/ḡ_r to first order); r is
/// chosen on a ladder from min_radius to max_radius mean edge lengths (and the disk's clearance
/// from the cut and the mesh boundary) as the one of lowest predicted ΔE_total. The radius where
/// d/dr of the model vanishes, r log²(R/r) = ū²/α_L (Dirichlet), is where the flow holds the
/// disk: smaller disks grow, larger ones shrink, so the ladder's best r is also near the flow's
/// equilibrium.
///
/// A candidate with predicted ΔE_total < 0 is then tried the way the flow evaluates a trial
/// (extraction and Yamabe solve of the nucleated φ) and kept only if the measured E_total is
/// lower than the current one (MultiRegionFlow::run(); CutFlowOptions::nucleation).

#include "cutflow/cut/extract_multi_cut_mesh.h"
#include "cutflow/flow/distortion_energy.h"
#include "cutflow/redistance/redistance.h"
#include "cutflow/solve/dirichlet_solver.h"
#include "cutflow/solve/multi_yamabe.h"

#include <vector>

namespace cutflow {

struct NucleationOptions {
  /// Trial evaluations at most per run() (each is one extraction and one Yamabe factorization;
  /// a candidate is only tried when its predicted ΔE_total < 0). 0: off.
  int max_tries = 0;
  /// A check (the prediction: fast marching around a few maxima and one back-substitution
  /// each) at most every `interval` iterations (see stagnation).
  int interval = 10;
  double min_radius = 2.0;  ///< smallest disk radius, mean edge lengths
  double max_radius = 8.0;  ///< largest disk radius, mean edge lengths
  int candidates = 3;       ///< patches predicted per check (largest ū², Hencky ū²·area first)
  /// > 0: a check only where the flow stagnates: the lowest E_total of the last `interval`
  /// records is at most this fraction (relative) below the lowest before them (and then at
  /// most every `interval` iterations). 0: every `interval` iterations from the first on.
  /// Default 1%: measured (Hencky, α_L 0.01, 300 iterations) from one small cap on spot,
  /// E_total 0.116 without nucleation, 0.184 seeding from the first iteration (the disks
  /// preempt the cap's growth into a long low-distortion strip), 0.0743 at 1%; from normals:8
  /// 0.0649 / 0.0670 / 0.0649; hand from a cap 0.0442 / 0.0557 / 0.0442.
  double stagnation = 0.01;
};

/// \brief One predicted nucleation (normalized, unit-area units).
struct NucleationCandidate {
  int vertex = -1;        ///< parent vertex x₀: the largest |u| of its patch
  int region = -1;        ///< the patch's region
  double u = 0;           ///< u(x₀)
  double u_rim = 0;       ///< ū: mean u on the rim ∂B_r
  double radius = 0;      ///< r
  double rim_length = 0;  ///< |∂B_r| (the level set d = r of the distance from x₀)
  double green_rim = 0;   ///< ḡ_r: mean of g = L⁻¹δ_{x₀} on the rim (1/cap)
  /// −ū²/ḡ_r: the Dirichlet topological derivative's gain (the model; any energy)
  double predicted_dirichlet_change = 0;
  double predicted_distortion_change = 0;  ///< E_distortion(u − ū w_r) − E_distortion(u)
  double added_length_cost = 0;            ///< α_L |∂B_r| + ∫_{∂B_r} η ds
  double predicted_change = 0;             ///< ΔE_total: the two above summed
};

/// \brief The patches' nucleation predictions on the current cut, lowest predicted ΔE_total
/// first (the flow tries the first only if its predicted ΔE_total < 0); patches without room for
/// a disk of min_radius (its rim at least 1.5 mean edge lengths from every other region and from
/// the mesh boundary) have none.
/// \param tm the parent mesh (unit area); \param redistancer fast marching on tm
/// \param yamabe and \param solver the Yamabe solve of `cut` and its factorization
/// \param a_cut the rescaled energy's weight per cut-mesh vertex (empty otherwise)
/// \param eta seam penalty per parent vertex (empty: none)
std::vector<NucleationCandidate> nucleation_candidates(
    const TriangleMesh& tm, const Redistancer& redistancer, const MultiCutMesh& cut,
    const MultiYamabeResult& yamabe, const DirichletSolver& solver, DistortionEnergy energy,
    const Eigen::VectorXd& a_cut, double length_weight, const Eigen::VectorXd& eta,
    double mean_edge, const NucleationOptions& options);

/// \brief φ with a disk region {d < radius} (d the distance from the candidate's vertex) in
/// column `column` (a column of an empty region, or φ.cols() to append one); the host region is
/// raised above it inside. Not projected or redistanced (the flow does both).
Eigen::MatrixXd nucleated_level_sets(const Eigen::MatrixXd& phi, const Eigen::VectorXd& distance,
                                     double radius, int host, int column);

/// \brief One nucleation trial of MultiRegionFlow::run() (nucleation_log()).
struct NucleationTry {
  int record = 0;  ///< the record index the trial was evaluated as (kept or not)
  NucleationCandidate candidate;
  double E_before = 0;  ///< E_total of the state it started from
  double E_after = 0;   ///< E_total measured after extraction and the Yamabe solve
  double E_distortion_before = 0, E_distortion_after = 0;
  double length_before = 0, length_after = 0;  ///< ℓ/√A
  bool kept = false;                           ///< E_after < E_before
};

}  // namespace cutflow
