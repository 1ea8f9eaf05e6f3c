// liquepipe — the error estimate behind `run --verify` and `drag --verify`:
// one method for both.
#pragma once

#include "flow/FlowSolver.h"
#include "flow/MeshAdaptation.h"

#include <cstdint>
#include <functional>
#include <optional>
#include <string>

namespace liquepipe
{

/// A result on a mesh: its value (a force, a displacement) and the mesh's
/// unknowns.
struct MeshValue
{
  double value = 0;
  double unknowns = 0;
};

/// The estimated error of a result, split into its parts.
struct ErrorEstimate
{
  double rate = 0;             ///< the mesh error ~ unknowns^-rate
  bool rate_observed = false;  ///< false: assumed (two meshes, or three not monotone)
  double mesh_error = 0;       ///< Q - Q(infinitely many unknowns)
  double regularization_error = 0; ///< Q - Q(exact yield)
  double error = 0;            ///< their sum: Q - Q_converged (estimated)
};

/// @brief The error of a result Q of the regularised Bingham flow, by
/// Richardson extrapolation, in the unknowns N and in the regularisation.
///
/// Mesh: Q(N) = Q∞ + C N^-q through the result and a finer mesh (and a
/// coarser one if given). With three meshes whose values are monotone, q is
/// the rate they show (the ratio of the two differences fixes it; searched
/// in [0.1, 4]); otherwise q = `assumed_rate`. Then Q - Q∞ = (Q - Q_f)
/// N^-q / (N^-q - N_f^-q).
///
/// Regularisation: the error falls like 1/m (Papanastasiou) or like ε, so a
/// solve `sharpening` times sharper on the same mesh gives Q - Q_exact =
/// (Q - Q_sharper) / (1 - 1/sharpening).
///
/// The two parts add (each is the leading term of its own expansion).
/// @param[in] own the result and its unknowns
/// @param[in] finer the same problem on a finer mesh
/// @param[in] coarser optionally, on a coarser mesh
/// @param[in] assumed_rate q when the meshes cannot show it
/// @param[in] sharper the result with the regularisation `sharpening` times sharper
ErrorEstimate estimate_error(const MeshValue& own, const MeshValue& finer,
                             const std::optional<MeshValue>& coarser, double assumed_rate,
                             double sharper, double sharpening);

/// drag --verify sharpens the regularisation by this factor (3: a warm Newton
/// solve takes it in one step; 10 needed continuation: 138 iterations on the
/// plastic limit against 12).
constexpr double verify_sharpening = 3;

/// What `drag --verify` measured for one force.
struct ForceVerification
{
  MeshValue coarser, finer;
  double sharper_regularization = 0, F_sharper = 0;
  ErrorEstimate estimate;
};

/// @brief `drag --verify` for the force of `flow` (collective): the same case
/// on a coarser and a finer mesh and with a 3x sharper regularisation, then
/// estimate_error() with the rate the meshes show. Uniform meshes: the
/// scene's sizes x sqrt 2 and / sqrt 2 (assumed rate 0.65 in the unknowns,
/// as on the plastic limit, demos/drag/README.md). Adaptive sequences: the level
/// before the final one, and one more adaptive cycle at twice the final
/// unknowns (assumed rate 1.7). Exact-yield methods: no sharper
/// regularisation (the estimate is the mesh's; F_sharper = the force,
/// sharper_regularization NaN); on an adaptive sequence the finer mesh comes
/// from the regularised solver's indicator and there is no coarser one
/// (coarser.unknowns = 0: the rate is assumed).
/// @param[in] force the scalar measured (the drag along the motion) from a reaction
/// @param[in] log progress lines
ForceVerification verify_force(FlowSolver& flow, const meshing::Domain& domain,
                               const MeshBuilder& build, const SequencedSolve& sequenced,
                               const MeshSequenceParameters& sequence,
                               const FlowParameters& parameters, const CaseSetup& setup,
                               double regularization,
                               const std::function<double(const std::array<double, 2>&)>& force,
                               const std::function<void(const std::string&)>& log);

} // namespace liquepipe
