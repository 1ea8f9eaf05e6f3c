// liquepipe — regularised Bingham Stokes flow round a rigid pipe in a box
// of soil, in 3D (forms/bingham_stokes3d.py; issue 38): the 3D twin of
// BinghamStokes for a pipe of finite length, or spanning the box, moving in
// its cross-section plane.
#pragma once

#include "flow/BoxFlow.h"

#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace liquepipe
{

/// @brief Bingham flow round a rigid pipe in a box (Newton on the
/// regularised primal form with continuation in m).
///
/// Boundary conditions: no slip on the bottom and side walls, the end walls
/// as `end_walls`, a traction-free soil surface, the pipe's velocity (U_x,
/// U_y, 0) on its surface and end faces, u_z = 0 on the mid-length
/// symmetry plane and u_x = 0 on the vertical one.
class BinghamStokes3D : public BoxFlow
{
public:
  /// @param[in] domain the box (meshing::build_box)
  /// @param[in] parameters validated here
  /// @pre a pipe spanning the box needs end_walls = slip (a pipe sliding
  /// through a no-slip wall is refused)
  BinghamStokes3D(const meshing::BoxDomain& domain, const Flow3DParameters& parameters);
  ~BinghamStokes3D() override;

  /// @brief Newton with continuation in m; throws std::runtime_error if
  /// Newton fails at a stage after its retries.
  Flow3DStats solve() override;
  double dissipation() const override;

private:
  Flow3DStats solve_continuation();
  double newton_stage(double m, double rtol, Flow3DStats& stats);

  std::shared_ptr<dolfinx::fem::Constant<double>> _m;
  std::shared_ptr<const dolfinx::fem::Form<double>> _F, _J, _J_precond, _dissipation;
  std::unique_ptr<dolfinx::la::petsc::Matrix> _A, _P;
  bool _solved = false;            ///< the last solve converged (warm start)
  double _reference_residual = 0; ///< first residual of solve() (the linear atol's scale)
};

} // namespace liquepipe
