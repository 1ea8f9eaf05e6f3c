// liquepipe — meshes that put the unknowns where the error is: target
// element sizes from the flow's a posteriori error indicator (a gmsh
// background mesh), and drag solves on a sequence of meshes (coarse or
// adapted ones first), each started from the solution on the one before.
#pragma once

#include "common/dolfinx_fwd.h"
#include "flow/FlowSolver.h"

#include <array>
#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <span>
#include <string>
#include <vector>

namespace liquepipe
{

/// @brief How target sizes follow the error indicator.
struct SizeMapParameters
{
  /// Assumed local behaviour eta_K^2 ~ h_K^exponent of a cell's indicator
  /// under refinement (1 for a cell cut by a slip layer, 6 in smooth P2 flow;
  /// 2 chosen on the plastic-limit drag, demos/drag/README.md).
  double exponent = 2;
  double max_refinement = 4; ///< a cell's size shrinks at most this much per cycle
  double max_coarsening = 4; ///< and grows at most this much
  double min_size = 0;       ///< [m]
  double max_size = std::numeric_limits<double>::infinity(); ///< [m]
  /// Target sizes are rounded to the ladder 2^(k/steps_per_octave) and the
  /// equidistribution level theta to 2^(j/(4 steps_per_octave)), so that a
  /// perturbation in the last digits of the indicator (another BLAS kernel,
  /// another rank count) gives the same sizes, and gmsh the same mesh,
  /// except in the rare case that a value lies within that perturbation of
  /// a rung. The cell count then meets the target within a band of about
  /// +-1.5 % instead of exactly. 0: sizes and theta as computed (the
  /// behaviour before; a 1e-12 change could give another mesh).
  int steps_per_octave = 4;
  /// Target sizes grow by at most this much per unit length (h_v <= h_w +
  /// gradation |x_v - x_w| along the old mesh's edges); 0: no limit.
  double gradation = 0.7;
  /// For robustness measurements only: multiply each cell's indicator by
  /// (1 + indicator_perturbation u), u in [-1, 1) a hash of the cell's
  /// vertex numbers and `perturbation_seed` (partition independent).
  double indicator_perturbation = 0;
  std::uint64_t perturbation_seed = 0;
};

/// @brief Target sizes for the next mesh (gmsh "ST" list data on rank 0).
struct SizeMap
{
  /// Per old triangle: x1 x2 x3 y1 y2 y3 z1 z2 z3 h1 h2 h3 (rank 0; empty on
  /// the others). Vertex sizes are the minimum over the adjacent cells.
  std::shared_ptr<const std::vector<double>> triangles;
  double pipe_size = 0;           ///< smallest target size on the pipe [m] (all ranks)
  std::int64_t predicted_cells = 0; ///< cells the map asks for (all ranks)
  double indicator_sum = 0;       ///< sum of eta_K^2 on the old mesh [W/m]
};

/// @brief Equidistribute the indicator: h_new = h_K (theta/eta_K^2)^(1/exponent),
/// clamped per cycle and to [min_size, max_size], with theta chosen so that
/// the predicted cell count sum (h_K/h_new)^2 meets `target_cells` (within
/// the band of the size ladder, SizeMapParameters::steps_per_octave).
/// Collective (data gathered to rank 0, where gmsh runs). The triangles are
/// put in the order of their vertices' input numbers before anything is
/// summed, so the map does not depend on the partition beyond the
/// indicator's own round-off, which the ladder absorbs.
/// @param[in] mesh The mesh the indicator lives on
/// @param[in] indicator eta_K^2 per owned cell (FlowSolver::cell_error_indicator)
/// @param[in] pipe_centre, pipe_radius To find the pipe boundary's vertices
SizeMap size_map(const dolfinx::mesh::Mesh& mesh, std::span<const double> indicator,
                 std::int64_t target_cells, std::array<double, 2> pipe_centre,
                 double pipe_radius, const SizeMapParameters& parameters);

/// @brief The mesh sequence of a drag solve.
struct MeshSequenceParameters
{
  /// Uniform mesh sequencing: first solve on meshes 2^k, ..., 2 times
  /// coarser (pipe edges / 2^k, far size x 2^k), each an initial guess for
  /// the next.
  int coarse_levels = 0;
  /// Adaptive cycles: after the solve on the scene's mesh, remesh this many
  /// times from the error indicator, each mesh started from the last.
  int adapt_cycles = 0;
  /// Unknowns of the last adaptive mesh (0: twice the previous per cycle);
  /// the cycles grow geometrically to it.
  std::int64_t target_unknowns = 0;
  /// Of the adaptive cycles, this many last ones remesh at the target size
  /// (re-placing the unknowns from a solution on a mesh of that size).
  int repeat_final = 0;
  /// An adaptive mesh whose cell count is off its cycle's target by more
  /// than this fraction is made again (up to 3 meshes per cycle) with the
  /// request corrected by the count gmsh made.
  double count_tolerance = 0.05;
  /// Newton tolerance of every solve but the last (the last uses the
  /// flow's newton.rtol).
  double intermediate_rtol = 1e-4;
  SizeMapParameters sizes;

  bool active() const { return coarse_levels > 0 or adapt_cycles > 0; }
  /// @brief Throws std::invalid_argument naming the field.
  void validate() const;
  std::string describe() const;
};

/// A mesh of the sequence: `size_factor` scales the scene's mesh sizes
/// (pipe edges / f, far size x f), or `map` (non-null) gives adaptive sizes.
using MeshBuilder
    = std::function<meshing::Domain(double size_factor, const SizeMap* map)>;
/// Sets a new solver's rheology, pipe velocity and regularisation (a case).
using CaseSetup = std::function<void(FlowSolver&)>;

/// One solve of a sequence.
struct MeshLevel
{
  std::string kind;           ///< "coarse", "adapted" or "final"
  std::int64_t unknowns = 0;
  std::int64_t cells = 0;
  FlowSolveStats stats;
  double mesh_seconds = 0;    ///< gmsh + distribution
  double transfer_seconds = 0; ///< initial guess from the previous level
  double indicator_sum = 0;   ///< sum eta_K^2 of this level's solution (adaptive)
  std::array<double, 2> reaction = {0, 0}; ///< pipe force of the level's solution [N/m]
};

/// The result of solve_sequence: the final solver and the levels.
struct SequencedSolve
{
  std::unique_ptr<FlowSolver> flow;    ///< on the final mesh (the regularised solver)
  meshing::Domain domain;              ///< the final mesh
  std::vector<MeshLevel> levels;       ///< in order; the last is the final mesh
  bool converged = false;              ///< the final solve converged
  /// Newton iterations over all levels.
  int total_iterations() const;
};

/// @brief Solve one drag case on a mesh sequence (collective). A level
/// that fails to converge still hands its state on (the final level
/// decides); the final level is solved to the flow's newton.rtol.
/// @param[in] start The first mesh of an adaptive sequence / the
/// scene's mesh (built by the caller; reused)
/// @param[in] on_level Called after each level's solve (progress lines)
/// @param[in] solve_final false: the final mesh is made but not solved
/// (its level has kind "final", its mesh time, cells and unknowns, no
/// solve; `flow` is the last solved level's solver): for a caller that
/// solves it by another method from rest (exact yield)
SequencedSolve solve_sequence(const MeshBuilder& build, const meshing::Domain& start,
                              const FlowParameters& flow,
                              const MeshSequenceParameters& sequence,
                              const CaseSetup& setup,
                              const std::function<void(const MeshLevel&)>& on_level = {},
                              bool solve_final = true);

/// @brief One more solve started from `from` on a new mesh (collective),
/// to newton.rtol: the refined or coarsened mesh of a verification.
MeshLevel solve_on(const meshing::Domain& domain, const FlowSolver& from,
                   const FlowParameters& flow, const CaseSetup& setup,
                   std::unique_ptr<FlowSolver>& solver);

} // namespace liquepipe
