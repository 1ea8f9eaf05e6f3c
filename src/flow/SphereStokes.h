// liquepipe — Newtonian Stokes flow around a sphere in a spherical container
// (3D, P2/P1 on curved tetrahedra; forms/stokes3d.py): the first 3D flow
// solver and its verification case (issue 38).
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "common/dolfinx_fwd.h"
#include "flow/SaddlePointSolver.h"
#include "meshing/SphereShell.h"

namespace liquepipe
{

/// The drag on the sphere, by two estimates, and the size of the system.
struct SphereDrag
{
  double reaction;   ///< drag from the momentum residual [N] (the accurate one)
  double traction;   ///< drag from the traction integral over the sphere [N]
  std::int64_t unknowns; ///< velocity and pressure dofs (global)
  int krylov_iterations; ///< FGMRES iterations (1 for the direct solve)
};

/// @brief Stokes flow of a Newtonian fluid (viscosity mu) between a sphere
/// translating at speed U along x and a fixed concentric container, no-slip
/// on both; solved by MUMPS (L D L^T) or by FGMRES with the block
/// preconditioner of SaddlePointSolver. The pressure, defined up to a
/// constant, is fixed at one dof of the container.
class SphereStokes
{
public:
  /// @param[in] domain The shell mesh (curved order-2 tetrahedra) and tags
  /// @param[in] viscosity mu [Pa s]
  /// @param[in] linear the linear solver (PETSc options prefix "sphere_stokes_")
  SphereStokes(const meshing::SphereShellDomain& domain, double viscosity,
               const LinearSolverParameters& linear = {});
  ~SphereStokes();

  /// @brief Solve for the sphere moving at `speed` [m/s] along +x and
  /// return the drag on it (the force of the fluid along -x) [N].
  SphereDrag solve(double speed);

private:
  void create_bcs(double speed);

  meshing::SphereShellDomain _domain;
  std::shared_ptr<const dolfinx::fem::FunctionSpace> _W;
  std::shared_ptr<dolfinx::fem::Function<double>> _w, _rigid_mode;
  std::shared_ptr<const dolfinx::fem::Form<double>> _a, _L, _a_precond, _reaction, _traction;
  LinearSolverParameters _linear;
  std::vector<std::shared_ptr<const dolfinx::fem::DirichletBC<double>>> _bcs;
  std::shared_ptr<const dolfinx::fem::DirichletBC<double>> _unit_x;
};

/// @brief Exact Stokes drag [N] on a sphere of radius a translating at U in
/// a fixed concentric sphere of radius b, viscosity mu (Haberman & Sayre
/// 1958; Happel & Brenner 1965, section 4-21): F = 6 pi mu a U K with
/// K = (1 - l^5) / (1 - 9/4 l + 5/2 l^3 - 9/4 l^5 + l^6), l = a/b
/// (K = 124/17 = 7.294 at l = 1/2, 2.1049 at l = 1/4, 1 + 9/4 l as l -> 0).
double sphere_shell_drag(double viscosity, double speed, double a, double b);

} // namespace liquepipe
