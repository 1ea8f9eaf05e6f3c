// liquepipe — verification of the coupled pipe / Bingham flow / mesh motion
// (paper Eq. 9 with Eqs. 1-8): analytic Newtonian relaxation, the yield
// threshold, inertia, the staggered scheme's instability and remeshing.
#include <consolidation/ConsolidationHistory.h>
#include <pipe/PipeSoilInteraction.h>

#include "catch_dolfinx.h"
#include "flotation_case.h"
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <vector>

using namespace liquepipe;
using liquepipe::testing::Case;
using liquepipe::testing::steady_drag;

namespace
{
struct Trajectory
{
  std::vector<double> t, w, v;
  double at(double time) const // linear interpolation of w
  {
    if (time <= 0)
      return 0;
    auto it = std::lower_bound(t.begin(), t.end(), time);
    if (it == t.end())
      return w.back();
    const std::size_t i = it - t.begin();
    const double t0 = i ? t[i - 1] : 0, w0 = i ? w[i - 1] : 0;
    return w0 + (w[i] - w0) * (time - t0) / (t[i] - t0);
  }
};

Trajectory run(PipeSoilInteraction& sim)
{
  Trajectory tr;
  while (!sim.finished())
  {
    StepRecord r = sim.step();
    tr.t.push_back(r.t);
    tr.w.push_back(r.w[1]);
    tr.v.push_back(r.v[1]);
  }
  return tr;
}

} // namespace

TEST_CASE("Newtonian fluid, spring, no mass: exponential relaxation "
          "w = w_eq (1 - exp(-K t/c)) within 1 %",
          "[flotation][newtonian]")
{
  Case c;
  // Net upward force 419.6 N/m: K = 1.4e5 N/m^2 gives w_eq = 3.0 mm = 0.015 D.
  c.pipe.stiffness = 1.4e5;
  auto probe = c.make();
  const double F_rest = probe->steady_force({0, 0}).reaction[1];
  const double U = 1e-3;
  const double drag_coefficient = steady_drag(*probe, U, F_rest) / U; // c [N s/m^2]
  const double w_eq = (F_rest + c.pipe.weight()[1]) / c.pipe.stiffness;
  const double tau = drag_coefficient / c.pipe.stiffness;
  std::printf("Newtonian: F_rest = %.4f N/m (Archimedes %.4f), c = %.5g N s/m2, "
              "w_eq = %.4g m = %.4f D, c/K = %.4g s\n",
              F_rest, probe->buoyancy()[1], drag_coefficient, w_eq, w_eq / 0.2, tau);
  REQUIRE(w_eq <= 0.02 * 0.2);
  probe.reset();

  c.run.end_time = 5 * tau;
  c.run.initial_step = 1e-3 * tau;
  c.run.displacement_tolerance = 1e-4 * w_eq;
  auto sim = c.make();
  Trajectory tr = run(*sim);
  double worst = 0;
  for (std::size_t i = 0; i < tr.t.size(); ++i)
  {
    const double exact = w_eq * (1 - std::exp(-tr.t[i] / tau));
    worst = std::max(worst, std::abs(tr.w[i] - exact) / w_eq);
  }
  std::printf("Newtonian: %zu steps to 5 c/K, max |w - w_exact|/w_eq = %.3e "
              "(tolerance 1e-2), w(5c/K)/w_eq = %.5f (exact %.5f)\n",
              tr.t.size(), worst, tr.w.back() / w_eq, 1 - std::exp(-5.0));
  CHECK(worst < 1e-2);
}

TEST_CASE("Bingham fluid, no spring: below the yield resistance the pipe only "
          "creeps; above it rises at the steady drag curve's speed",
          "[flotation][yield]")
{
  Case c;
  c.pipe.stiffness = 0;
  c.rheology.viscosity_liquefied = 20;   // Bi = tau_y D/(eta U) >> 1
  const double m = c.flow.newton.regularization_parameter;
  // The yield resistance F_y = lim drag(U -> 0+) of the Bingham fluid, read
  // from the steady drag at a speed slow enough for viscous drag to be
  // negligible yet with m U/D = 50 (plastic regime, see demos/drag/README).
  const double U_plastic = 50 * 0.2 / m;
  const double tau_probe = 100;
  c.rheology.yield_stress_liquefied = tau_probe;
  auto probe = c.make();
  const double F_rest = probe->steady_force({0, 0}).reaction[1];
  const double k = steady_drag(*probe, U_plastic, F_rest) / (tau_probe * 0.2);
  probe.reset();
  const double net = F_rest + c.pipe.weight()[1]; // buoyancy - weight [N/m]
  std::printf("yield: F_y/(tau_y D) = %.4f at m U/D = 50; net buoyancy %.3f N/m\n", k,
              net);

  SECTION("20 % below: creep bounded, and vanishing like 1/m")
  {
    // Net buoyancy = 0.8 F_y.
    c.rheology.yield_stress_liquefied = net / (0.8 * k * 0.2);
    const double tau_y = c.rheology.yield_stress_liquefied;
    c.run.end_time = 1.0;
    // The regularisation artefact: where it is not yielded the Papanastasiou
    // fluid is a Newtonian one of viscosity eta + tau_y m, so the pipe creeps
    // at about net / (c_N (eta + tau_y m)), c_N the Newtonian drag
    // coefficient per unit viscosity; the partly yielded zone around the
    // pipe makes it a few times faster. Documented bound (demos/flotation/
    // README.md): v_creep < 5 net / (c_N (eta + tau_y m)), i.e. ~1e-5 m/s at
    // m = 1e5 s, and v_creep ~ 1/m.
    Case n = c;
    n.rheology.yield_stress_liquefied = 0;
    n.rheology.viscosity_liquefied = 1;
    auto newtonian = n.make();
    const double F0 = newtonian->steady_force({0, 0}).reaction[1];
    const double c_N = steady_drag(*newtonian, 1e-3, F0) / 1e-3;
    newtonian.reset();
    std::vector<double> creep;
    for (double m_run : {m, 10 * m})
    {
      c.flow.newton.regularization_parameter = m_run;
      auto sim = c.make();
      Trajectory tr = run(*sim);
      const double v_max = *std::max_element(tr.v.begin(), tr.v.end());
      const double bound
          = net / (c_N * (c.rheology.viscosity_liquefied + tau_y * m_run));
      std::printf("yield, 0.8 F_y: tau_y = %.3f Pa, m = %.0e s: max creep speed "
                  "%.3e m/s = %.3f x net/(c_N (eta + tau_y m)) (bound 5); w(1 s) = "
                  "%.3e m\n",
                  tau_y, m_run, v_max, v_max / bound, tr.w.back());
      CHECK(v_max > 0);
      CHECK(v_max < 5 * bound);
      creep.push_back(v_max);
    }
    std::printf("yield, 0.8 F_y: creep(m)/creep(10 m) = %.3f (expected ~10, "
                "accepted 7..13)\n", creep[0] / creep[1]);
    CHECK(creep[0] / creep[1] > 7);
    CHECK(creep[0] / creep[1] < 13);
  }
  SECTION("20 % above: steady rise at the drag curve's speed within 2 %")
  {
    c.rheology.yield_stress_liquefied = net / (1.2 * k * 0.2);
    c.run.end_time = 0.2;
    c.run.initial_step = 0.01;
    auto sim = c.make();
    const double F0 = sim->steady_force({0, 0}).reaction[1];
    // Invert the steady drag curve: drag(U) = net by the secant method.
    double U0 = 1e-4, U1 = 1e-3;
    double f0 = steady_drag(*sim, U0, F0) - net, f1 = steady_drag(*sim, U1, F0) - net;
    for (int i = 0; i < 30 and std::abs(f1) > 1e-9 * net; ++i)
    {
      const double U2 = std::max(U1 - f1 * (U1 - U0) / (f1 - f0), 1e-9);
      U0 = U1, f0 = f1;
      U1 = U2;
      f1 = steady_drag(*sim, U1, F0) - net;
    }
    sim.reset();
    sim = c.make();
    StepRecord r = sim->step(); // quasi-static: the first step is already steady
    std::printf("yield, 1.2 F_y: tau_y = %.3f Pa, drag-curve speed %.6e m/s, "
                "coupled %.6e m/s (relative difference %.2e, tolerance 2e-2)\n",
                c.rheology.yield_stress_liquefied, U1, r.v[1], r.v[1] / U1 - 1);
    CHECK(std::abs(r.v[1] / U1 - 1) < 2e-2);
  }
}

TEST_CASE("Inertia: 0 to 10x the HDPE mass gives the same trajectory (implicit "
          "coupling); the staggered scheme diverges for the light pipe",
          "[flotation][mass]")
{
  Case c;
  c.pipe.stiffness = 19337; // pipe 3 scene: no-soil equilibrium 21.7 mm
  c.run.end_time = 2.0;
  c.run.displacement_tolerance = 2e-6; // time error well below the mass effect
  std::vector<Trajectory> trajectories;
  for (double factor : {0.0, 1.0, 10.0})
  {
    c.pipe.mass_factor = factor;
    auto sim = c.make();
    trajectories.push_back(run(*sim));
  }
  // Inertia delays the start physically by about M/c (8 ms for 10x HDPE
  // here) and changes the relaxation rate by about M K/c^2 (0.8 %): a lag of
  // about v0 M/c in w, 0.9 % of the displacement reached for 10x HDPE while
  // the pipe is fast. So: 1x HDPE within 0.5 % over the whole trajectory;
  // 10x within 0.5 % once the pipe has slowed down (w(2 s)), and within its
  // physical inertial lag (1 %) while it is fast.
  const Trajectory& ref = trajectories[0];
  const double w_max = *std::max_element(ref.w.begin(), ref.w.end());
  std::vector<double> worst, final_difference;
  for (std::size_t k = 1; k < trajectories.size(); ++k)
  {
    double d = 0;
    for (double t : ref.t)
      d = std::max(d, std::abs(trajectories[k].at(t) - ref.at(t)) / w_max);
    worst.push_back(d);
    final_difference.push_back(std::abs(trajectories[k].w.back() / ref.w.back() - 1));
  }
  const double lag10 = ref.v.front() * 10 * c.pipe.mass() / 19827.0;
  std::printf("mass: w(2 s) = %.6e, %.6e, %.6e m for 0, 1, 10 x HDPE; max over t of "
              "|w_M - w_0|/max w_0 = %.3e (1x, tolerance 5e-3), %.3e (10x, tolerance "
              "1e-2; inertial lag estimate v0 M/c / max w = %.3e); at 2 s: %.3e, %.3e "
              "(tolerance 5e-3)\n",
              trajectories[0].w.back(), trajectories[1].w.back(),
              trajectories[2].w.back(), worst[0], worst[1], lag10 / w_max,
              final_difference[0], final_difference[1]);
  CHECK(worst[0] < 5e-3);
  CHECK(worst[1] < 1e-2);
  CHECK(final_difference[0] < 5e-3);
  CHECK(final_difference[1] < 5e-3);

  // The staggered Dirichlet-Neumann scheme at the default first step.
  c.pipe.mass_factor = 1.0;
  c.run.coupling = CouplingScheme::staggered;
  c.run.fixed_step = InteractionParameters{}.initial_step;
  {
    auto sim = c.make();
    bool diverged = false;
    try
    {
      sim->step();
    }
    catch (const CouplingDivergence& e)
    {
      diverged = true;
      std::printf("staggered, HDPE mass, step %.3g s: %s\n", c.run.fixed_step, e.what());
    }
    CHECK(diverged);
  }
  // ... and converges once M/dt exceeds the drag coefficient (dt = 1e-4 s).
  c.run.fixed_step = 1e-4;
  c.run.end_time = 5e-4;
  {
    auto staggered = c.make();
    Trajectory s = run(*staggered);
    c.run.coupling = CouplingScheme::implicit;
    auto implicit = c.make();
    Trajectory i = run(*implicit);
    std::printf("staggered at dt = 1e-4 s: w = %.9e m, implicit %.9e m\n", s.w.back(),
                i.w.back());
    CHECK(std::abs(s.w.back() / i.w.back() - 1) < 1e-5);
  }
}

TEST_CASE("Mesh motion: the ALE run and a run remeshed every few steps agree "
          "within 1 %",
          "[flotation][remesh]")
{
  Case c;
  c.pipe.stiffness = 19337;
  c.rheology.yield_stress_liquefied = 5; // a little plasticity
  c.run.end_time = 3.0;
  auto ale = c.make();
  Trajectory a = run(*ale);
  c.run.mesh_policy.remesh_every = 3;
  auto remeshed = c.make();
  Trajectory r = run(*remeshed);
  double worst = 0;
  for (double t = 0.1; t <= 3.0 + 1e-12; t += 0.1)
    worst = std::max(worst, std::abs(r.at(t) - a.at(t)) / a.at(t));
  std::printf("remesh: %d meshes; w(3 s) = %.6e (ALE, %d mesh) vs %.6e m; max "
              "relative difference %.3e (tolerance 1e-2)\n",
              remeshed->meshes(), a.w.back(), ale->meshes(), r.w.back(), worst);
  CHECK(remeshed->meshes() > 3);
  CHECK(ale->meshes() == 1);
  CHECK(worst < 1e-2);
}

TEST_CASE("ConsolidationHistory: p'(z, t) between the solver's steps matches a "
          "solver advanced to t",
          "[flotation][history]")
{
  ConsolidationParameters p; // Table 2 set 1
  p.sigma_v_eff_floor = 200;
  ConsolidationHistory history(MPI_COMM_SELF, p, 0.0);
  double worst = 0;
  double reached = 0, step = 1e-3;
  for (double t : {0.5, 0.87, 2.0, 3.3, 7.0, 15.0, 30.0})
  {
    // Driven like a coupled run: many small, growing steps, past t (t is
    // then read between stored states).
    while (reached < t + 1.0)
    {
      reached += step;
      step *= 1.3;
      history.advance_to(reached);
    }
    Reconsolidation1D direct(MPI_COMM_SELF, p);
    direct.advance_to(t);
    for (double z : {0.1, 0.41, 0.7, 1.1})
    {
      const double a = history.mean_effective_stress(z, t);
      const double b = direct.mean_effective_stress(z);
      worst = std::max(worst, std::abs(a - b));
    }
  }
  std::printf("history: max |p'_history - p'_direct| = %.3e Pa (tolerance 1 Pa, "
              "gamma' H = %.0f Pa)\n", worst, p.buoyant_unit_weight() * p.layer_thickness);
  CHECK(worst < 1.0);
}

TEST_CASE("ConsolidationHistory: a start far beyond the re-consolidation is held, "
          "not stepped; one still consolidating after its step budget is refused",
          "[flotation][history]")
{
  ConsolidationParameters p; // Table 2 set 1: fully re-consolidated after ~10^3 s
  p.sigma_v_eff_floor = 200;
  Reconsolidation1D final_state(MPI_COMM_SELF, p);
  final_state.advance_to(1e4);
  REQUIRE(final_state.fully_reconsolidated());
  // (before: 1e12 s stepped for hours at max_step = 10 s; 1e5 s then failed
  // reading t = 0.003 s, "not reached yet": the round-off of start + t)
  for (double start : {1e5, 1e12})
  {
    ConsolidationHistory history(MPI_COMM_SELF, p, start);
    for (double t : {1e-3, 3e-3, 0.5, 30.0})
      history.advance_to(t);
    double worst = 0;
    for (double z : {0.1, 0.41, 0.7, 1.1})
      worst = std::max(worst, std::abs(history.mean_effective_stress(z, 3e-3)
                                       - final_state.mean_effective_stress(z)));
    // (both fully re-consolidated: max |u_e| <= 1e-6 of its start, gamma' H)
    const double tolerance = 2e-6 * p.buoyant_unit_weight() * p.layer_thickness;
    std::printf("start %.0e s: %d steps after the start, max |p' - p'_final| = %.3e Pa "
                "at t = 3 ms (tolerance %.3e Pa)\n",
                start, history.steps(), worst, tolerance);
    CHECK(history.steps() == 0);
    CHECK(worst < tolerance);
  }
  // A layer 10^6 times less permeable: still consolidating at 5e5 s.
  p.C_T *= 1e-6;
  CHECK_THROWS_AS(ConsolidationHistory(MPI_COMM_SELF, p, 1e12), ConsolidationError);
}


TEST_CASE("Full tank with both pipe velocity components free reproduces the "
          "half tank (mirror symmetry), with no sideways motion",
          "[flotation][full_tank]")
{
  Case c;
  c.pipe.stiffness = 19337;
  c.rheology.yield_stress_liquefied = 5;
  c.run.end_time = 1.0;
  auto half = c.make();
  Trajectory h = run(*half);
  c.tank.half = false;
  auto full = c.make();
  double max_wx = 0;
  Trajectory f;
  while (!full->finished())
  {
    StepRecord r = full->step();
    f.t.push_back(r.t);
    f.w.push_back(r.w[1]);
    f.v.push_back(r.v[1]);
    max_wx = std::max(max_wx, std::abs(r.w[0]));
  }
  double worst = 0;
  for (double t = 0.1; t <= 1.0 + 1e-12; t += 0.1)
    worst = std::max(worst, std::abs(f.at(t) - h.at(t)) / h.at(t));
  std::printf("full tank: w(1 s) = %.6e m (half tank %.6e m), max relative "
              "difference %.3e (tolerance 1e-2), max |w_x| = %.2e m (tolerance "
              "1e-4 w_y: the unstructured mesh is not exactly symmetric)\n",
              f.w.back(), h.w.back(), worst, max_wx);
  CHECK(worst < 1e-2);
  CHECK(max_wx < 1e-4 * f.w.back());
}
