#pragma once
/// \file one_sided_patch.h
/// \brief One-sided patches (paper Sec. 7.2, Fig. 14, bandages): the distortion is measured on
/// side 0 (the patch, φ < 0) only, the outside is free, and an area term pulls the patch's area
/// A towards a target A_t:
///
///     E_area = W · (A/A_t − 1)²,    dE_area/dA = 2W (A/A_t − 1) / A_t,
///
/// with A, A_t in the flow's unit-area units (fractions of the surface area), so W is
/// dimensionless like the length weight. The shape derivative: moving the cut with normal speed
/// w along the patch's outward normal changes A at the rate ∮ w ds, so the term adds the
/// constant dE_area/dA to the velocity σ of every cut vertex (side 0 gives up area where σ > 0,
/// cut_flow.cpp). Without a target (A_t = 0) there is no area term, and the one-sided distortion
/// alone shrinks the patch.
///
/// The step caps that constant so a step's uniform move reaches A_t at most (MultiRegionFlow::step()):
/// uncapped, the patch zig-zags around its target. At equilibrium the inside's distortion
/// pressure P balances the term short of A_t by about P·A_t/(2W) (relative), hence W = 30 by
/// default: measured 0.6% short on a unit-sphere cap (target 1.5, 60 steps; W = 10: 1.6%, 100
/// steps) and 0.7% on male_body_f10000 (target 0.1, Hencky; W = 100 gives 0.3% but 1.3% on the
/// sphere).

#include "cutflow/cut/extract_cut_mesh.h"

#include <vector>

namespace cutflow {

struct OneSidedOptions {
  bool enabled = false;
  double target_area = 0;   ///< A_t, unit-area units; 0: no area term
  double area_weight = 30;  ///< W (see the file comment)
};

/// \brief Area of the faces of side `side` (per-face areas of cut.tm given).
double side_area(const CutMesh& cut, const Eigen::VectorXd& face_area, int side = 0);
/// \brief E_area and dE_area/dA at area A (0 without a target).
double area_energy(const OneSidedOptions& o, double A);
double area_gradient(const OneSidedOptions& o, double A);

/// \brief Topology of the faces of one side: connected components (through shared edges) and
/// Euler characteristic V − E + F of that sub-mesh; a disk has one component and χ = 1.
struct PatchTopology {
  int faces = 0;
  int components = 0;
  int euler_characteristic = 0;
  bool is_disk() const { return components == 1 && euler_characteristic == 1; }
};
PatchTopology side_topology(const CutMesh& cut, int side = 0);

/// \brief The faces of side `side` only, as a cut mesh of their own: the parent vertices they
/// use (in order) then every crossing (all lie on the side's rim), faces remapped, face_side 0.
/// crossing_edges keep the side's end (mapped) and −1 for an end outside it.
/// \param old_vertex receives, per new vertex, its index in `cut`
CutMesh restrict_to_side(const CutMesh& cut, int side, std::vector<int>* old_vertex = nullptr);

}  // namespace cutflow
