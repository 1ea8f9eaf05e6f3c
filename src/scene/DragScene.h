// liquepipe — a `drag` scene: steady flow around a pipe moving at prescribed
// speeds, or one speed with a sweep of Bingham numbers or regularisation
// values; read and checked before anything is meshed.
#pragma once

#include "flow/FlowSolver.h"
#include "flow/MeshAdaptation.h"
#include "scene/FlowScene.h"
#include "scene/Scene.h"

#include <array>
#include <string>
#include <vector>

namespace liquepipe::io
{

/// One steady solve: the pipe speed [m/s], the yield stress [Pa] and the
/// regularisation parameter (m [s] or ε [1/s]).
struct DragCase
{
  double speed = 0, yield_stress = 0, regularization = 0;
};

/// Everything a drag scene says.
struct DragSpec
{
  std::string name;
  DomainSpec domain;
  FlowParameters flow;
  FluidSpec fluid;
  std::array<double, 2> direction = {1, 0}; ///< unit vector of the motion
  MeshSequenceParameters sequence;
  std::vector<DragCase> cases;
  bool xdmf = true, plots = true;
};

/// @brief Read and check a drag scene ([domain], [fluid], [regularization],
/// [solver], [adaptivity], [drag], [output]); unknown keys are refused.
DragSpec read_drag(Scene& scene);

} // namespace liquepipe::io
