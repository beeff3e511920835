#pragma once
/// \file init_spec.h
/// \brief The `--init` grammar, parsed in one place for both flows.
///
///     ""                     the default (a plane through the centroid; one per component)
///     plane:NX,NY,NZ,D       the plane n·x = D                       (two regions)
///     plane-per-component    the default plane of each component     (two regions)
///     normals:K              K clusters of vertex normals            (N regions)
///     meancurv:K             K bands of mean curvature               (N regions)
///     random:K[,SEED]        K random Voronoi cells                  (N regions)
///     patch:X,Y,Z,R          a geodesic disk of radius R about the vertex nearest X,Y,Z
///     labels:FILE            one label per vertex or per face        (N regions)

#include <string>
#include <vector>

namespace cutflow {

struct InitSpec {
  enum class Kind {
    Default,
    Plane,
    PlanePerComponent,
    Normals,
    MeanCurvature,
    Random,
    Patch,
    Labels
  };
  Kind kind = Kind::Default;
  std::string text;             ///< as given, for messages
  std::vector<double> numbers;  ///< Plane: NX,NY,NZ,D; Patch: X,Y,Z,R
  int regions = 0;              ///< Normals, MeanCurvature, Random: K (2..256)
  unsigned seed = 0;            ///< Random
  std::string file;             ///< Labels

  /// \brief True when the spec starts the N-region flow (region labels, not a plane).
  bool multi_region() const;
  /// \brief How errors name the spec: "labels file PATH" or "--init SPEC".
  std::string name() const;
};

/// \brief Parses and checks everything that does not need the mesh (syntax, counts, ranges).
/// \throws ArgumentError naming the spec, with the supported forms for an unknown kind.
InitSpec parse_init_spec(const std::string& text);

}  // namespace cutflow
