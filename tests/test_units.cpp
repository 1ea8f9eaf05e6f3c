// liquepipe — the unit tier: small pieces checked against known values, each
// in well under a second (ctest -L unit).
#include <calibration/Statistics.h>
#include <common/Reproducibility.h>
#include <common/petsc_check.h>
#include <consolidation/Reconsolidation1D.h>
#include <flow/MeshAdaptation.h>
#include <io/Results.h>
#include <meshing/PipeMeshes.h>

#include "catch_dolfinx.h"

#include <charconv>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include <dolfinx/common/IndexMap.h>
#include <dolfinx/mesh/Mesh.h>
#include <dolfinx/mesh/Topology.h>

using namespace liquepipe;

TEST_CASE("Quantiles of the normal and Student-t distributions (Boost.Math) "
          "match tabulated values",
          "[quantiles]")
{
  // Abramowitz & Stegun 26.2 / 26.7; the last row is the 99.99 % two-sided
  // quantile at 3 degrees of freedom that an approximation missed by 12 %.
  CHECK(calibration::normal_quantile(0.5) == Approx(0.0).margin(1e-15));
  CHECK(calibration::normal_quantile(0.975) == Approx(1.959963984540054).epsilon(1e-13));
  CHECK(calibration::normal_quantile(0.025) == Approx(-1.959963984540054).epsilon(1e-13));
  CHECK(calibration::normal_quantile(0.99995) == Approx(3.89059188641312).epsilon(1e-12));
  CHECK(calibration::student_t_quantile(0.975, 1) == Approx(12.70620473617471).epsilon(1e-12));
  CHECK(calibration::student_t_quantile(0.975, 3) == Approx(3.182446305283707).epsilon(1e-12));
  CHECK(calibration::student_t_quantile(0.975, 10) == Approx(2.228138851986274).epsilon(1e-12));
  CHECK(calibration::student_t_quantile(0.99995, 3) == Approx(28.000130010935).epsilon(1e-10));
  // Large nu: the normal quantile.
  CHECK(calibration::student_t_quantile(0.975, 1e9) == Approx(1.959963984540054).epsilon(1e-8));
}

TEST_CASE("CSV tables hold the shortest text that reads back as the same double",
          "[csv]")
{
  const std::filesystem::path file
      = std::filesystem::temp_directory_path() / "liquepipe_unit_table.csv";
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  const std::vector<double> values = {0.1, 1.0 / 3.0, 1e-300, -0.0, 5e-324, 123456789.123456789,
                                      2.0 / 3.0 * 1e22, 1.0, 0.020835123456789, nan, inf, -inf};
  {
    io::CsvWriter table(MPI_COMM_SELF, file, {"a", "b", "c", "d", "e", "f", "g", "h", "i", "j",
                                             "k", "l"});
    table.row(values);
  }
  std::ifstream in(file);
  std::string header, line;
  std::getline(in, header);
  std::getline(in, line);
  CHECK(header == "a,b,c,d,e,f,g,h,i,j,k,l");
  std::vector<std::string> cells;
  std::stringstream row(line);
  for (std::string c; std::getline(row, c, ',');)
    cells.push_back(c);
  REQUIRE(cells.size() == values.size());
  CHECK(cells[0] == "0.1");
  CHECK(cells[7] == "1");
  for (std::size_t i = 0; i < values.size(); ++i)
  {
    const double back = std::strtod(cells[i].c_str(), nullptr);
    if (std::isnan(values[i]))
      CHECK(std::isnan(back));
    else
    {
      // bit for bit, the sign of zero included
      CHECK(std::signbit(back) == std::signbit(values[i]));
      CHECK(back == values[i]);
    }
  }
  std::filesystem::remove(file);
}

TEST_CASE("Signals: SIGINT is caught and reported; --stop-after raises SIGTERM "
          "after the N-th unit of work",
          "[signals]")
{
  io::catch_interrupts();
  REQUIRE(io::stop_requested(MPI_COMM_SELF) == 0);
  std::raise(SIGINT);
  CHECK(io::stop_requested(MPI_COMM_SELF) == SIGINT);
  CHECK(io::signal_name(SIGINT) == "SIGINT");
  io::stop_after(3);
  io::work_unit_done();
  io::work_unit_done();
  CHECK(io::stop_requested(MPI_COMM_SELF) == SIGINT); // not yet
  io::work_unit_done();                                // the third: SIGTERM
  CHECK(io::stop_requested(MPI_COMM_SELF) == SIGTERM);
  CHECK(io::signal_name(SIGTERM) == "SIGTERM");
}

TEST_CASE("A failing PETSc call throws, naming the call and PETSc's reason",
          "[petsc]")
{
  petsc_check(PetscPushErrorHandler(PetscReturnErrorHandler, nullptr), "PetscPushErrorHandler");
  std::string message;
  try
  {
    // An option name must begin with '-'.
    petsc_check(PetscOptionsSetValue(nullptr, "no_dash", "1"), "PetscOptionsSetValue");
  }
  catch (const std::runtime_error& e)
  {
    message = e.what();
  }
  petsc_check(PetscPopErrorHandler(), "PetscPopErrorHandler");
  INFO(message);
  CHECK(message.find("PetscOptionsSetValue") != std::string::npos);
  CHECK(message.find("test_units.cpp") != std::string::npos);
  CHECK_NOTHROW(petsc_check(0, "nothing"));
}

TEST_CASE("Library threads: pinned to one BLAS thread by default; a bad "
          "LIQUEPIPE_BLAS_THREADS is refused by name",
          "[threads]")
{
  unsetenv("LIQUEPIPE_BLAS_THREADS");
  const int n = pin_library_threads();
  CHECK((n == 1 or n == 0)); // 0: no OpenBLAS behind libblas.so.3
  setenv("LIQUEPIPE_BLAS_THREADS", "two", 1);
  std::string message;
  try
  {
    pin_library_threads();
  }
  catch (const std::runtime_error& e)
  {
    message = e.what();
  }
  unsetenv("LIQUEPIPE_BLAS_THREADS");
  CHECK(message.find("LIQUEPIPE_BLAS_THREADS") != std::string::npos);
  CHECK(message.find("'two'") != std::string::npos);
  CHECK(pin_library_threads() == n);
}

TEST_CASE("Eqs. (13) and (14) at every node of a re-consolidating layer",
          "[laws]")
{
  ConsolidationParameters p; // Table 2, set 1
  p.cells = 20;
  Reconsolidation1D solver(MPI_COMM_SELF, p);
  solver.advance_to(20.0);
  const ConsolidationProfile prof = solver.profile();
  REQUIRE(prof.z.size() == 21);
  double max_stress = 0;
  for (std::size_t i = 0; i < prof.z.size(); ++i)
  {
    const double s = prof.sigma_v_eff[i], e = prof.void_ratio[i];
    max_stress = std::max(max_stress, s);
    // Eq. (14): E_oed = chi sigma_ref (max(sigma'_v, floor)/sigma_ref)^alpha
    const double E = p.chi * p.reference_stress
                     * std::pow(std::max(s, p.sigma_v_eff_floor) / p.reference_stress, p.alpha);
    CHECK(prof.oedometer_stiffness[i] == Approx(E).epsilon(1e-12));
    // Eq. (13): k = C_T e^3/(1 + e) [1 + 0.2 exp(-100 sigma'_v [kPa])]
    const double k = p.C_T * e * e * e / (1 + e) * (1 + 0.2 * std::exp(-100 * std::max(s, 0.0) / 1e3));
    CHECK(prof.permeability[i] == Approx(k).epsilon(1e-12));
  }
  CHECK(max_stress > 100); // the laws were checked away from the floor too [Pa]
}

TEST_CASE("Size map: sizes on the ladder 2^(k/4), the count within its band, "
          "the same map from a perturbed indicator",
          "[size_map]")
{
  meshing::TankGeometry g;
  g.width = 4;
  g.height = 2;
  g.pipe_x = 2;
  g.pipe_y = 1;
  g.pipe_diameter = 0.2;
  g.pipe_segments = 24;
  g.far_size = 0.4;
  const meshing::Domain d = meshing::build_tank(MPI_COMM_SELF, g);
  const auto& x = d.mesh->geometry().x();
  const auto& dofmap = d.mesh->geometry().dofmap();
  const std::int32_t n = d.mesh->topology().index_map(2)->size_local();
  // A smooth indicator peaked at the pipe.
  std::vector<double> eta(n);
  for (std::int32_t c = 0; c < n; ++c)
  {
    auto nodes = dofmap.links(c);
    const double cx = (x[3 * nodes[0]] + x[3 * nodes[1]] + x[3 * nodes[2]]) / 3;
    const double cy = (x[3 * nodes[0] + 1] + x[3 * nodes[1] + 1] + x[3 * nodes[2] + 1]) / 3;
    eta[c] = std::exp(-std::hypot(cx - 2, cy - 1) / 0.3);
  }
  SizeMapParameters sp;
  sp.max_size = 0.4;
  const std::int64_t target = 3 * n;
  const SizeMap a = size_map(*d.mesh, eta, target, d.pipe_centre, d.pipe_radius, sp);
  sp.indicator_perturbation = 1e-10;
  sp.perturbation_seed = 7;
  const SizeMap b = size_map(*d.mesh, eta, target, d.pipe_centre, d.pipe_radius, sp);
  REQUIRE(a.triangles->size() == 12 * std::size_t(n));
  CHECK(*a.triangles == *b.triangles); // bit for bit
  CHECK(a.predicted_cells == b.predicted_cells);
  CHECK(std::abs(double(a.predicted_cells) / double(target) - 1) <= 0.03);
  int on_ladder = 0, sizes = 0;
  for (std::size_t k = 0; k < a.triangles->size(); k += 12)
    for (int v = 9; v < 12; ++v)
    {
      const double h = (*a.triangles)[k + v];
      ++sizes;
      const double rung = 4 * std::log2(h);
      if (std::abs(rung - std::round(rung)) <= 1e-9 or h == sp.max_size)
        ++on_ladder;
    }
  CHECK(on_ladder == sizes);
  // The gradation limit (before the ladder rounds the sizes): along every
  // edge of the old mesh the size changes by at most 0.7 per metre.
  sp.indicator_perturbation = 0;
  sp.steps_per_octave = 0;
  const SizeMap c = size_map(*d.mesh, eta, target, d.pipe_centre, d.pipe_radius, sp);
  double worst = 0;
  for (std::size_t k = 0; k < c.triangles->size(); k += 12)
    for (int v = 0; v < 3; ++v)
    {
      const int w = (v + 1) % 3;
      const double* t = c.triangles->data() + k;
      worst = std::max(worst, std::abs(t[9 + v] - t[9 + w])
                                  / std::hypot(t[v] - t[w], t[3 + v] - t[3 + w]));
    }
  std::printf("size map: %lld cells predicted for %lld asked; largest size gradient %.4f "
              "(limit %.2f)\n", (long long)a.predicted_cells, (long long)target, worst,
              sp.gradation);
  CHECK(worst <= sp.gradation * (1 + 1e-12));
  CHECK(worst >= 0.5 * sp.gradation); // the limit is active on this map
}
