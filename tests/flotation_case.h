// liquepipe — the coarse pipe-3 set-up shared by the flotation tests
// (test_flotation.cpp, test_exact_yield.cpp).
#pragma once

#include <pipe/PipeSoilInteraction.h>

#include <array>
#include <memory>
#include <optional>

namespace liquepipe::testing
{
/// Pipe 3 in the half Horsten tank on a coarse mesh, constant rheology
/// (no consolidation), zero mass unless changed.
struct Case
{
  meshing::TankGeometry tank;
  FlowParameters flow;
  EnhancedBinghamParameters rheology;
  RigidPipeParameters pipe;
  MeshMotionParameters motion;
  InteractionParameters run;
  Case()
  {
    tank.width = 4.0;
    tank.height = 1.2;
    tank.pipe_x = 2.0;
    tank.pipe_y = 0.5;
    tank.pipe_diameter = 0.2;
    tank.half = true;
    tank.pipe_segments = 48;
    tank.far_size = 0.15;
    tank.grading_distance = 0.4;
    flow.density = 1875.6;
    flow.newton.regularization_parameter = 1e5;
    rheology.yield_stress_liquefied = 0;
    rheology.viscosity_liquefied = 2200;
    rheology.yield_stress_gain = 0;
    rheology.viscosity_gain = 0;
    pipe.outer_diameter = 0.2;
    pipe.wall_area = 0.017;
    pipe.mass_factor = 0;
  }
  std::unique_ptr<PipeSoilInteraction> make() const
  {
    PipeSoilParameters p;
    p.tank = tank;
    p.flow = flow;
    p.rheology = rheology;
    p.pipe = pipe;
    p.motion = motion;
    p.interaction = run;
    return std::make_unique<PipeSoilInteraction>(MPI_COMM_WORLD, p);
  }
};

/// Upward drag resistance of the fluid at upward pipe speed U from a steady
/// solve at the current position: buoyancy(U = 0) - F_fluid(U).
double steady_drag(PipeSoilInteraction& sim, double U, double F_rest)
{
  return F_rest - sim.steady_force({0, U}).reaction[1];
}
} // namespace liquepipe::testing
