// liquepipe — the flexible pipeline (issue 23): 2D sections on a beam
// against the sine series of a beam on a viscous foundation, and identical
// sections on a rigid beam against one `run` section.
#include "flotation_case.h"

#include <beam/Beam.h>
#include <calibration/ModelRuns.h>
#include <pipeline/Pipeline.h>
#include <scene/RunScene.h>

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>

using namespace liquepipe;

namespace
{
/// A Newtonian section (tau_y = 0, eta = 2200 Pa s, no consolidation) on a
/// coarse mesh: its fluid force is buoyancy - c v, a linear dashpot. The
/// pipe is made heavy enough that the net buoyancy is only 20 N/m: the
/// problem is linear in q, and so the deflection (< 1 mm) leaves the
/// geometry, and so c, nearly unchanged (the mesh follows the pipe; a fixed
/// mesh is for constant depth only).
testing::Case newtonian_section()
{
  testing::Case c;
  c.tank.pipe_segments = 16;
  c.tank.far_size = 0.3;
  const double g = 9.81, B = c.flow.density * g * M_PI * 0.25 * 0.2 * 0.2;
  c.pipe.density = (B - 20.0) / (g * c.pipe.wall_area);
  return c;
}

/// Mid-span deflection of the strip model with n sections at t1 and t2.
std::array<double, 2> strip_model(int n, double L, double EI, double t1,
                                  double t2, int& steps, double& iterations)
{
  calibration::RankGroups g(MPI_COMM_WORLD, 1);
  const testing::Case c = newtonian_section();
  beam::BeamParameters b;
  b.length = L;
  b.bending_stiffness = EI;
  b.mass_per_length = 0; // the oracle has no inertia
  b.outer_diameter = 0.2;
  b.supports = {{beam::SupportKind::pinned, 0.0, 0, 0, "left"},
                {beam::SupportKind::pinned, L, 0, 0, "right"}};
  std::vector<double> stations;
  for (int i = 0; i < n; ++i)
    stations.push_back((i + 0.5) * L / n);
  std::vector<double> weight(n, c.pipe.weight()[1]);
  pipeline::PipelineParameters p;
  p.end_time = t1;
  p.initial_step = 1e-3 * t1;
  p.max_step = 0.05 * t1;
  p.displacement_tolerance = 2e-7;
  pipeline::Pipeline line(g, b, stations, weight, p,
                          [&](std::size_t, MPI_Comm) { return c.make(); });
  std::array<double, 2> w{};
  while (!line.finished())
    line.step();
  w[0] = line.beam().profile({0.5 * L}).displacement[0];
  line.set_end_time(t2);
  while (!line.finished())
    line.step();
  w[1] = line.beam().profile({0.5 * L}).displacement[0];
  steps = line.steps();
  iterations = double(line.total_coupling_iterations()) / line.steps();
  return w;
}
} // namespace

TEST_CASE("A pipeline of Newtonian sections on simple supports follows the dashpot sine "
          "series (issue 23's linear oracle)",
          "[pipeline][oracle]")
{
  // c from a steady solve of the section (the issue: "c from a steady drag
  // solve of that section"): F = buoyancy - c v.
  // Two speeds give c and the discrete buoyancy B_h (it differs from
  // Archimedes' by the O(h^3) of P1 pressures on curved cells: 0.01 % of B
  // is 3 % of this q).
  const testing::Case section = newtonian_section();
  auto sim = section.make();
  const double U = 1e-3;
  const double F1 = sim->steady_force({0, U}).reaction[1];
  const double F3 = sim->steady_force({0, 3 * U}).reaction[1];
  const double F5 = sim->steady_force({0, 5 * U}).reaction[1];
  const double c = (F1 - F3) / (2 * U), B_h = F1 + c * U;
  CHECK(std::abs((F3 - F5) / (2 * U) / c - 1) < 1e-8); // linear: a dashpot
  const double q = section.pipe.weight()[1] + B_h;
  const double L = 3.0, EI = 25300; // pipe 3: Table 1's L and E I
  const double k1 = M_PI / L, tau1 = c / (EI * std::pow(k1, 4));
  std::printf("section dashpot c = %.6g N s/m^2 (steady solves at %g, %g m/s), discrete "
              "buoyancy %.8g N/m (Archimedes %.8g), q = %.6g N/m, tau_1 = %.6g s\n",
              c, U, 3 * U, B_h, sim->buoyancy()[1], q, tau1);

  const std::vector<int> counts = std::getenv("LIQUEPIPE_FULL") ? std::vector<int>{8, 16, 32} : std::vector<int>{4, 8};
  std::vector<std::array<double, 2>> err;
  for (int n : counts)
  {
    int steps;
    double its;
    const auto w = strip_model(n, L, EI, tau1, 3 * tau1, steps, its);
    std::array<double, 2> e;
    for (int k = 0; k < 2; ++k)
    {
      const double t = (k == 0 ? 1 : 3) * tau1;
      const double exact = beam::simply_supported_dashpot_deflection(L, EI, c, q, 0.5 * L, t);
      e[k] = w[k] / exact - 1;
      std::printf("%2d sections: w(L/2, %g tau_1) = %.8g m, series %.8g m: %+.4f %% (%d steps, "
                  "%.2f coupling iterations per step)\n",
                  n, t / tau1, w[k], exact, 100 * e[k], steps, its);
    }
    err.push_back(e);
  }
  for (std::size_t j = 0; j < counts.size(); ++j)
    for (int k = 0; k < 2; ++k)
    {
      if (counts[j] >= 8)
        CHECK(std::abs(err[j][k]) < 0.01);
      if (j > 0)
        CHECK(std::abs(err[j][k]) < 0.7 * std::abs(err[j - 1][k])); // falls as stations are added
    }
}

TEST_CASE("Identical sections on a beam too stiff to bend equal one run section with the "
          "supports' springs (issue 23's consistency check)",
          "[pipeline][consistency]")
{
  // The reduced pipe-3 flotation (Bingham, re-consolidating, ALE): one
  // `run` section with K = sum of the support springs / L, against 4 such
  // sections on a beam with EI so large that it bends by ~1e-7 of its
  // translation (more would lose the springs to the round-off of the
  // stiffness matrix). Fixed steps: both take the same ones.
  io::Scene scene = io::Scene::from_file(std::string(LIQUEPIPE_SOURCE_DIR)
                                         + "/tests/scenes/flotation_mpi.toml");
  io::read_scene_name(scene);
  io::RunSpec r = io::read_run(scene);
  const double L = 3.0, K = 7055.0, k = 0.5 * K * L; // Table 1's spring, one half per end
  r.pipe.stiffness = K;
  r.interaction.fixed_step = 0.05;
  r.interaction.end_time = 1.0;
  auto make = [&](MPI_Comm comm)
  {
    return std::make_unique<PipeSoilInteraction>(comm, r);
  };
  auto single = make(MPI_COMM_WORLD);
  std::vector<double> w_run;
  while (!single->finished())
    w_run.push_back(single->step().w[1]);

  calibration::RankGroups g(MPI_COMM_WORLD, 1);
  beam::BeamParameters b;
  b.length = L;
  b.bending_stiffness = 1e11;
  b.mass_per_length = r.pipe.inertial_mass();
  b.outer_diameter = r.pipe.outer_diameter;
  b.elements_per_interval = 1;
  b.supports = {{beam::SupportKind::spring, 0.0, k, 0, "left"},
                {beam::SupportKind::spring, L, k, 0, "right"}};
  CHECK(std::abs(pipeline::rigid_translation_stiffness(b) - K) < 1e-12 * K);
  const std::vector<double> stations = {0.375, 1.125, 1.875, 2.625};
  pipeline::PipelineParameters p;
  p.end_time = r.interaction.end_time;
  p.fixed_step = r.interaction.fixed_step;
  p.initial_step = p.fixed_step;
  pipeline::Pipeline line(g, b, stations, std::vector<double>(4, r.pipe.weight()[1]), p,
                          [&](std::size_t, MPI_Comm comm) { return make(comm); });
  std::vector<double> w_line, spread;
  while (!line.finished())
  {
    const auto s = line.step();
    w_line.push_back(s.w[0]);
    spread.push_back(*std::max_element(s.w.begin(), s.w.end())
                     - *std::min_element(s.w.begin(), s.w.end()));
  }
  REQUIRE(w_line.size() == w_run.size());
  double worst = 0, bend = 0;
  for (std::size_t n = 0; n < w_run.size(); ++n)
  {
    worst = std::max(worst, std::abs(w_line[n] - w_run[n]) / std::abs(w_run.back()));
    bend = std::max(bend, spread[n] / std::abs(w_run.back()));
  }
  std::printf("run: w(%g s) = %.10g m in %zu steps; pipeline of 4 sections: %.10g m; largest "
              "difference over the steps %.3g of w(end); bending %.3g of w(end); %.2f coupling "
              "iterations per step\n",
              r.interaction.end_time, w_run.back(), w_run.size(), w_line.back(), worst, bend,
              double(line.total_coupling_iterations()) / line.steps());
  CHECK(bend < 1e-6);
  CHECK(worst < 1e-6);
}
