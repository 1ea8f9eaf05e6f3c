// liquepipe — verification of the 1D re-consolidation solver (paper Eqs. 10–14).
#include "reference.h"

#include <consolidation/Reconsolidation1D.h>
#include <scene/ConsolidationScene.h>
#include <scene/Scene.h>

#include "catch_dolfinx.h"
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

using namespace liquepipe;

namespace
{
const std::string demos = LIQUEPIPE_SOURCE_DIR "/demos/consolidation/";

ConsolidationParameters scene_parameters(const std::string& file)
{
  io::Scene scene = io::Scene::from_file(demos + file);
  return io::read_consolidation_parameters(scene);
}

double scene_end_time(const std::string& file)
{
  io::Scene scene = io::Scene::from_file(demos + file);
  auto p = io::read_consolidation_parameters(scene);
  return io::read_consolidation_output(scene, p).end_time;
}

/// L2 norm of (u_h - u_exact) over the layer for nodal values `u` at the
/// depths `z` (P1 interpolation), 5-point Gauss per cell.
double l2_error_terzaghi(const std::vector<double>& z, const std::vector<double>& u,
                         double Tv, double H, double gamma_b)
{
  static const double gx[5] = {-0.9061798459386640, -0.5384693101056831, 0.0,
                               0.5384693101056831, 0.9061798459386640};
  static const double gw[5] = {0.2369268850561891, 0.4786286704993665,
                               0.5688888888888889, 0.4786286704993665,
                               0.2369268850561891};
  double sum = 0;
  for (std::size_t i = 0; i + 1 < z.size(); ++i)
  {
    const double h = z[i + 1] - z[i];
    for (int q = 0; q < 5; ++q)
    {
      const double w = 0.5 * (gx[q] + 1);
      const double zq = z[i] + w * h;
      const double uh = (1 - w) * u[i] + w * u[i + 1];
      const double d = uh - reference::terzaghi_triangular(zq, Tv, H, gamma_b);
      sum += 0.5 * h * gw[q] * d * d;
    }
  }
  return std::sqrt(sum);
}

double consolidation_coefficient(const ConsolidationParameters& p)
{
  return p.permeability * p.oedometer_stiffness / p.unit_weight_water;
}
} // namespace

TEST_CASE("Linear consolidation matches Terzaghi's series solution",
          "[terzaghi]")
{
  // The demo scene as shipped (adaptive steps, 100 cells).
  const ConsolidationParameters p = scene_parameters("terzaghi_linear.toml");
  REQUIRE(p.permeability_law == PermeabilityLaw::constant);
  REQUIRE(p.stiffness_law == StiffnessLaw::constant);
  Reconsolidation1D solver(MPI_COMM_SELF, p);
  const double H = p.layer_thickness, gb = p.buoyant_unit_weight();
  const double cv = consolidation_coefficient(p);

  for (double Tv : {0.05, 0.1, 0.2, 0.5, 1.0})
  {
    solver.advance_to(Tv * H * H / cv);
    double max_err = 0;
    const auto& z = solver.node_depths();
    const auto& u = solver.nodal_excess_pore_pressure();
    for (std::size_t i = 0; i < z.size(); ++i)
      max_err = std::max(
          max_err, std::abs(u[i] - reference::terzaghi_triangular(z[i], Tv, H, gb)));
    const double U_exact = reference::terzaghi_triangular_degree(Tv);
    std::printf("Terzaghi Tv = %4.2f: max|u_e - exact| = %.3e gamma'H "
                "(tol 5e-3), U = %.5f exact %.5f (tol 0.005)\n",
                Tv, max_err / (gb * H), solver.degree_of_dissipation(), U_exact);
    CHECK(max_err <= 0.005 * gb * H);
    CHECK(std::abs(solver.degree_of_dissipation() - U_exact) <= 0.005);
  }
}

TEST_CASE("P1 converges at second order in space (Terzaghi, time error "
          "removed by Richardson extrapolation)",
          "[terzaghi][convergence]")
{
  ConsolidationParameters p = scene_parameters("terzaghi_linear.toml");
  const double H = p.layer_thickness, gb = p.buoyant_unit_weight();
  const double cv = consolidation_coefficient(p);
  const double Tv = 0.1, t = Tv * H * H / cv; // 98.1 s
  const double dt = t / 2000;

  // Fixed steps dt and dt/2; 2 u(dt/2) - u(dt) cancels the O(dt) error of
  // backward Euler, leaving the spatial error.
  auto run = [&](int cells, double step)
  {
    ConsolidationParameters q = p;
    q.cells = cells;
    q.initial_step = q.max_step = step;
    q.min_step = step / 10;
    q.step_growth = 1.0001;
    q.target_change = 0.49;  // neither step criterion may interfere:
    q.time_tolerance = 0.09; // the steps stay fixed
    Reconsolidation1D s(MPI_COMM_SELF, q);
    s.advance_to(t);
    return std::vector<double>(s.nodal_excess_pore_pressure());
  };

  std::vector<double> errors;
  const std::vector<int> meshes = {10, 20, 40, 80};
  for (int n : meshes)
  {
    auto u1 = run(n, dt), u2 = run(n, dt / 2);
    ConsolidationParameters q = p;
    q.cells = n;
    Reconsolidation1D holder(MPI_COMM_SELF, q); // provides nodes for the norm
    std::vector<double> extrapolated(u1.size());
    for (std::size_t i = 0; i < u1.size(); ++i)
      extrapolated[i] = 2 * u2[i] - u1[i];
    errors.push_back(l2_error_terzaghi(holder.node_depths(), extrapolated, Tv, H, gb)
                     / (gb * H * std::sqrt(H)));
  }
  for (std::size_t i = 0; i < errors.size(); ++i)
  {
    std::printf("cells %3d: relative L2 error %.4e", meshes[i], errors[i]);
    if (i > 0)
      std::printf("  order %.3f", std::log2(errors[i - 1] / errors[i]));
    std::printf("\n");
  }
  for (std::size_t i = 1; i < errors.size(); ++i)
    CHECK(std::log2(errors[i - 1] / errors[i]) >= 1.9);
}

TEST_CASE("Eq. (13): k(sigma'_v = 0, e = 0.868, C_T = 4e-4 m/s) = 1.68e-4 m/s",
          "[eq13]")
{
  ConsolidationParameters p = scene_parameters("horsten2016_sample2.toml");
  p.initial_void_ratio = 0.868; // e_max, as in the paper's text
  p.C_T = 4e-4;
  p.cells = 8;
  Reconsolidation1D solver(MPI_COMM_SELF, p);
  const ConsolidationProfile prof = solver.profile(); // t = 0: sigma'_v = 0
  for (std::size_t i = 0; i < prof.z.size(); ++i)
  {
    REQUIRE(prof.sigma_v_eff[i] == Approx(0.0).margin(1e-9));
    CHECK(prof.permeability[i] == Approx(1.68e-4).epsilon(0.01));
  }
  std::printf("Eq. (13): k0 = %.6e m/s (paper 1.68e-4, tol 1 %%)\n",
              prof.permeability[0]);
}

TEST_CASE("Nonlinear scenes: water balance, bounds, full dissipation",
          "[scenes]")
{
  for (const char* file : {"horsten2016_sample2.toml",
                           "adamidis2016_oa2eq2.toml", "towhata1999.toml"})
  {
    const ConsolidationParameters p = scene_parameters(file);
    const double t_end = scene_end_time(file);
    Reconsolidation1D solver(MPI_COMM_SELF, p);
    const double gb = p.buoyant_unit_weight();
    const double tol = 1e-9 * gb * p.layer_thickness;
    double worst_low = 0, worst_high = 0;
    int steps = 0;
    while (solver.time() < t_end)
    {
      solver.advance_one_step(t_end);
      ++steps;
      const auto& z = solver.node_depths();
      const auto& u = solver.nodal_excess_pore_pressure();
      for (std::size_t i = 0; i < z.size(); ++i)
      {
        // u_e(z, 0) = r_u gamma' z with r_u = 1 in these scenes
        worst_low = std::min(worst_low, u[i]);
        worst_high = std::max(worst_high, u[i] - gb * z[i]);
      }
    }
    const double balance = std::abs(solver.settlement() - solver.expelled_water())
                           / solver.expelled_water();
    std::printf("%s: %d steps, U = %.4f, settlement %.6e m, expelled %.6e m, "
                "balance error %.2e (tol 1e-3), min u_e %.2e Pa, max(u_e - "
                "u_e0) %.2e Pa, small-strain settlement differs by %.2f %%\n",
                file, steps, solver.degree_of_dissipation(), solver.settlement(),
                solver.expelled_water(), balance, worst_low, worst_high,
                100 * (solver.settlement_small_strain() / solver.settlement() - 1));
    CHECK(balance <= 1e-3);
    CHECK(worst_low >= -tol);
    CHECK(worst_high <= tol);
    CHECK(solver.degree_of_dissipation() >= 0.99);
  }
}

namespace
{
/// u_e sampled on a grid of depths and times [Pa].
std::vector<double> sample(ConsolidationParameters p, double t_end)
{
  Reconsolidation1D s(MPI_COMM_SELF, p);
  std::vector<double> out;
  const int nt = 20, nz = 24;
  for (int j = 1; j <= nt; ++j)
  {
    s.advance_to(t_end * j / nt * 0.5); // first half: the transient
    for (int i = 0; i <= nz; ++i)
      out.push_back(s.excess_pore_pressure(p.layer_thickness * i / nz));
  }
  return out;
}
double max_difference(const std::vector<double>& a, const std::vector<double>& b)
{
  double d = 0;
  for (std::size_t i = 0; i < a.size(); ++i)
    d = std::max(d, std::abs(a[i] - b[i]));
  return d;
}
} // namespace

TEST_CASE("Nonlinear scenes converge under mesh and time-step refinement",
          "[scenes][convergence]")
{
  // Error of the shipped resolution and of half of it against a reference
  // with 4x the cells and 1/4 of the time step (time_tolerance / 16: the
  // local error of backward Euler is O(dt^2)); the shipped resolution must be
  // within 1 % of gamma'H and closer than the coarse one.
  for (const char* file : {"horsten2016_sample2.toml",
                           "adamidis2016_oa2eq2.toml", "towhata1999.toml"})
  {
    const ConsolidationParameters p = scene_parameters(file);
    const double t_end = scene_end_time(file);
    auto refined = [&](double f)
    {
      ConsolidationParameters q = p;
      q.cells = int(std::lround(p.cells * f));
      q.target_change = std::min(0.49, p.target_change / f);
      q.time_tolerance = std::min(0.09, p.time_tolerance / (f * f));
      q.initial_step = p.initial_step / f;
      return q;
    };
    const auto ref = sample(refined(4), t_end);
    const double e_default = max_difference(sample(p, t_end), ref);
    const double e_coarse = max_difference(sample(refined(0.5), t_end), ref);
    const double scale = p.buoyant_unit_weight() * p.layer_thickness;
    std::printf("%s: max |u_e - u_ref| / gamma'H: half resolution %.3e, shipped "
                "%.3e (tol 1e-2), ratio %.2f\n",
                file, e_coarse / scale, e_default / scale, e_coarse / e_default);
    CHECK(e_default <= 0.01 * scale);
    CHECK(e_coarse > 1.5 * e_default);
  }
}
