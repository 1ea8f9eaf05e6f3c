// liquepipe — the unit tier: small pieces checked against known values, each
// in well under a second (ctest -L unit).
#include <calibration/LeastSquares.h>
#include <calibration/Statistics.h>
#include <common/Reproducibility.h>
#include <common/petsc_check.h>
#include <consolidation/Reconsolidation1D.h>
#include <flow/MeshAdaptation.h>
#include <flow/Verification.h>
#include <format/CsvTable.h>
#include <format/Results.h>
#include <format/Summary.h>
#include <meshing/PipeMeshes.h>

#include "catch_dolfinx.h"

#include <charconv>
#include <cmath>
#include <csignal>
#include <sys/wait.h>
#include <unistd.h>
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
  const std::vector<std::string> names = {"a", "b", "c", "d", "e", "f", "g", "h", "i", "j",
                                          "k", "l"};
  {
    io::CsvTable table(MPI_COMM_SELF, file, names);
    auto row = table.row();
    for (std::size_t i = 0; i < names.size(); ++i)
      row.set(names[i], values[i]);
    table.write(row);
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
  // Repeated at once (within the 2 s window): the same request, the process
  // lives on (issue 36: timeout's SIGTERM to the process and its group).
  std::raise(SIGTERM);
  std::raise(SIGINT);
  CHECK(io::stop_requested(MPI_COMM_SELF) == SIGINT);
  io::forget_interrupt();
  io::stop_after(3);
  io::work_unit_done();
  io::work_unit_done();
  CHECK(io::stop_requested(MPI_COMM_SELF) == 0); // not yet
  io::work_unit_done();                                // the third: SIGTERM
  CHECK(io::stop_requested(MPI_COMM_SELF) == SIGTERM);
  CHECK(io::signal_name(SIGTERM) == "SIGTERM");
}

TEST_CASE("Signals: one after the repeat window ends the process with the signal's "
          "default action",
          "[signals]")
{
  // In a child process, with a window of 0 s: the second SIGTERM is past it.
  const pid_t child = fork();
  REQUIRE(child >= 0);
  if (child == 0)
  {
    io::catch_interrupts(0.0);
    std::raise(SIGTERM); // caught: a clean stop would follow
    std::raise(SIGTERM); // after the window: the default action
    _exit(0);            // (not reached)
  }
  int status = 0;
  REQUIRE(waitpid(child, &status, 0) == child);
  CHECK(WIFSIGNALED(status));
  CHECK(WTERMSIG(status) == SIGTERM);
  io::catch_interrupts(); // (this process: the default window again)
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

TEST_CASE("CSV text cells with quotes, commas, backslashes and line breaks "
          "read back as written",
          "[csv_text]")
{
  const std::filesystem::path file
      = std::filesystem::temp_directory_path() / "liquepipe_unit_text.csv";
  const std::vector<std::string> names = {"pipe \"3\", reduced", "C:\\scenes\\pipe3",
                                          "two\nlines", "plain", ""};
  {
    io::CsvTable table(MPI_COMM_SELF, file, {"scene", "w"});
    for (std::size_t i = 0; i < names.size(); ++i)
    {
      auto row = table.row();
      row.set_text("scene", names[i]).set("w", double(i) + 0.5);
      table.write(row);
    }
  }
  CHECK(io::csv_cell("pipe \"3\", reduced") == "\"pipe \"\"3\"\", reduced\"");
  CHECK(io::csv_cell("C:\\scenes\\pipe3") == "C:\\scenes\\pipe3"); // no escapes in CSV
  const io::CsvData data = io::CsvData::read(file);
  REQUIRE(data.rows() == names.size());
  for (std::size_t i = 0; i < names.size(); ++i)
  {
    CHECK(data.text(i, data.column("scene")) == names[i]);
    CHECK(data.number(i, data.column("w")) == double(i) + 0.5);
  }
  CHECK(data.line(3) == 6); // the record after the two-line one (lines 4-5)
  std::filesystem::remove(file);
}

TEST_CASE("summary.toml: strings escaped, numbers exact, dotted keys nested",
          "[summary]")
{
  const std::string name = "pipe \"3\"\\reduced\nsecond line\ttab";
  const double nan = std::numeric_limits<double>::quiet_NaN();
  io::Summary s;
  s.set("scene", name)
      .set("pipe.final_displacement", 0.020835123456789)
      .set("pipe.third", 1.0 / 3.0)
      .set("pipe.tiny", 5e-324)
      .set("pipe.steps", 32)
      .set("pipe.not_measured", nan)
      .set("names", std::vector<std::string>{"a,b", "c\"d"});
  const toml::table back = toml::parse(s.text({"a comment"}));
  CHECK(back["scene"].value<std::string>() == name);
  CHECK(back["pipe"]["final_displacement"].value<double>() == 0.020835123456789);
  CHECK(back["pipe"]["third"].value<double>() == 1.0 / 3.0);
  CHECK(back["pipe"]["tiny"].value<double>() == 5e-324);
  CHECK(back["pipe"]["steps"].value<std::int64_t>() == 32);
  CHECK(std::isnan(back["pipe"]["not_measured"].value<double>().value_or(0)));
  CHECK(back["names"][1].value<std::string>() == "c\"d");
}

namespace
{
/// r_i = y_i - a exp(-b t_i) with y from (a, b) = (2, 0.7): a least-squares
/// model whose minimum is known exactly (zero residual).
calibration::LeastSquaresModel exponential_model(int& evaluations)
{
  calibration::LeastSquaresModel m;
  m.evaluate = [&evaluations](const std::vector<calibration::Point>& points)
  {
    std::vector<calibration::Residual> out;
    for (const auto& p : points)
    {
      ++evaluations;
      calibration::Residual r;
      r.r.resize(12);
      for (int i = 0; i < 12; ++i)
      {
        const double t = 0.25 * i;
        r.r[i] = 2 * std::exp(-0.7 * t) - p.x[0] * std::exp(-p.x[1] * t);
      }
      r.ok = true;
      out.push_back(r);
    }
    return out;
  };
  return m;
}
} // namespace

TEST_CASE("Bounded Levenberg-Marquardt finds a known minimum, and stops at a bound",
          "[least_squares]")
{
  calibration::LeastSquaresOptions o;
  o.difference_step = 1e-6;
  o.tolerance = 1e-8;
  o.max_evaluations = 200;
  int evaluations = 0;
  const auto model = exponential_model(evaluations);
  const Eigen::Vector2d lower(0.1, 0.1), upper(5, 5);
  const auto free = calibration::bounded_levenberg_marquardt(model, Eigen::Vector2d(1, 2),
                                                             lower, upper, o);
  std::printf("LM: status %s after %d iterations, %d evaluations: a = %.10f, b = %.10f\n",
              free.status.c_str(), free.iterations, evaluations, free.x[0], free.x[1]);
  CHECK(free.status == "converged");
  CHECK(free.x[0] == Approx(2).epsilon(1e-6));
  CHECK(free.x[1] == Approx(0.7).epsilon(1e-6));
  CHECK(free.cost < 1e-12 * free.cost_start);
  REQUIRE(free.has_jacobian);
  // The Jacobian at the fit against ∂r/∂a = -exp(-bt), ∂r/∂b = a t exp(-bt)
  // (forward differences: error ~ h).
  for (int i = 0; i < 12; ++i)
  {
    const double t = 0.25 * i;
    CHECK(free.jacobian(i, 0) == Approx(-std::exp(-0.7 * t)).margin(1e-5));
    CHECK(free.jacobian(i, 1) == Approx(2 * t * std::exp(-0.7 * t)).margin(1e-5));
  }
  // b held below its true value by the upper bound 0.5: the fit sits on the
  // bound, a refitted for b = 0.5 (the 1D least-squares minimum in a).
  const Eigen::Vector2d upper_b(5, 0.5);
  const auto held = calibration::bounded_levenberg_marquardt(model, Eigen::Vector2d(1, 0.2),
                                                             lower, upper_b, o);
  CHECK(held.x[1] == 0.5);
  double num = 0, den = 0;
  for (int i = 0; i < 12; ++i)
  {
    const double t = 0.25 * i, g = std::exp(-0.5 * t);
    num += 2 * std::exp(-0.7 * t) * g, den += g * g;
  }
  // The method stops when a step would lower the misfit by less than 1e-6
  // of it: the misfit is met to that, a (quadratic about its minimum) to
  // about sqrt(1e-6) of its spread.
  const double a_best = num / den;
  double best = 0;
  for (int i = 0; i < 12; ++i)
  {
    const double t = 0.25 * i;
    best += 0.5 * std::pow(2 * std::exp(-0.7 * t) - a_best * std::exp(-0.5 * t), 2);
  }
  std::printf("LM at a bound: a = %.8f (best %.8f), misfit %.10e (best %.10e)\n", held.x[0],
              a_best, held.cost, best);
  CHECK(held.status == "converged");
  CHECK(held.cost >= best * (1 - 1e-12));
  CHECK(held.cost <= best * (1 + 2e-6));
  CHECK(held.x[0] == Approx(a_best).epsilon(1e-3));
}

TEST_CASE("Covariance from the SVD of an ill-conditioned Jacobian",
          "[covariance]")
{
  // J = U Σ Vᵀ with known factors: singular values 1 and 1e-6 (cond(J) =
  // 1e6, cond(JᵀJ) = 1e12), so (JᵀJ)^-1 = V Σ^-2 Vᵀ exactly. Forming JᵀJ
  // loses about 12 of 16 digits; the SVD of J keeps about 10.
  const double c = std::cos(0.6), s = std::sin(0.6);
  Eigen::MatrixXd U(3, 2);
  U << 1 / std::sqrt(3.0), 1 / std::sqrt(2.0), 1 / std::sqrt(3.0), -1 / std::sqrt(2.0),
      1 / std::sqrt(3.0), 0;
  Eigen::Matrix2d V;
  V << c, -s, s, c;
  const Eigen::Vector2d sigma(1, 1e-6);
  const Eigen::MatrixXd J = U * sigma.asDiagonal() * V.transpose();
  const Eigen::Matrix2d exact = V * sigma.array().pow(-2).matrix().asDiagonal() * V.transpose();
  const calibration::NormalInverse ni = calibration::normal_inverse(J);
  const Eigen::MatrixXd naive = (J.transpose() * J).ldlt().solve(Eigen::Matrix2d::Identity());
  const double err_svd = (ni.inverse - exact).norm() / exact.norm();
  const double err_naive = (naive - exact).norm() / exact.norm();
  std::printf("covariance: relative error %.2e by the SVD of J, %.2e through JᵀJ; "
              "condition %.3e\n", err_svd, err_naive, ni.condition);
  CHECK(err_svd <= 1e-8);
  CHECK_FALSE(ni.unbounded[0]);
  CHECK_FALSE(ni.unbounded[1]);
  CHECK(ni.condition > 1e11);
  // A column that is a multiple of another: no information on the direction
  // between them, both variances unbounded.
  Eigen::MatrixXd K(3, 2);
  K << 1, 2, 0.5, 1, 0.25, 0.5;
  const calibration::NormalInverse nk = calibration::normal_inverse(K);
  CHECK(nk.unbounded[0]);
  CHECK(nk.unbounded[1]);
}

TEST_CASE("Identifiability: the curve's change for 10 % of a parameter does not depend on "
          "its bounds, also at a fitted value of 0",
          "[identifiability]")
{
  // Two parameters, J = ∂r/∂p known: (JᵀJ)⁻¹ by the SVD (see [covariance]).
  // The first fitted at 0 (a start time, say), the second at 2.5.
  Eigen::MatrixXd J(4, 2);
  J << 1.0, 0.2, 0.5, -0.1, 0.25, 0.3, 0.1, 0.05;
  const Eigen::MatrixXd C = (J.transpose() * J).inverse();
  calibration::FitData f;
  f.value = {0.0, 2.5};
  f.cost = 0.5;
  f.points = 4;
  f.sigma = 1.0;
  f.resolution = 1e-3;
  f.unit = "m";
  f.typical = {3.0, 0.0}; // the first's typical magnitude: 3 (its units)
  auto with_bounds = [&](double lower0, double upper0)
  {
    calibration::FitData g = f;
    g.lower = {lower0, 0.0};
    g.upper = {upper0, 10.0};
    return calibration::fit_statistics(J, g);
  };
  // 0.1 max(|p|, typical) / sqrt(m (JᵀJ)⁻¹_ii): demos/studies/README.md.
  const double expect0 = 0.1 * 3.0 / std::sqrt(4 * C(0, 0));
  const double expect1 = 0.1 * 2.5 / std::sqrt(4 * C(1, 1));
  for (auto [lo, hi] : {std::pair{0.0, 1.0}, std::pair{0.0, 1e12}, std::pair{-5.0, 5.0}})
  {
    const calibration::FitStatistics st = with_bounds(lo, hi);
    INFO("bounds [" << lo << ", " << hi << "]: " << st.change_10_percent[0] << ", "
                    << st.change_10_percent[1]);
    CHECK(st.change_10_percent[0] == Approx(expect0).epsilon(1e-10));
    CHECK(st.change_10_percent[1] == Approx(expect1).epsilon(1e-10));
    // The ±50 % criterion on the same scale: se_0 = sqrt(C_00) against 0.5 x 3.
    CHECK(st.poorly_determined[0].empty() == (st.quantile * std::sqrt(C(0, 0)) <= 1.5));
  }
  // A typical magnitude below |p| changes nothing: 10 % of |p|.
  f.typical = {3.0, 1.0};
  CHECK(with_bounds(0, 1).change_10_percent[1] == Approx(expect1).epsilon(1e-10));
  // A value of 0 without one cannot be judged: NaN and the reason, not a
  // number made from the bounds.
  f.typical = {};
  const calibration::FitStatistics none = with_bounds(0, 1e12);
  CHECK(std::isnan(none.change_10_percent[0]));
  CHECK_THAT(none.poorly_determined[0], Catch::Contains("typical"));
  CHECK(none.change_10_percent[1] == Approx(expect1).epsilon(1e-10));
}

TEST_CASE("Error estimate: Richardson in the unknowns and in the regularisation "
          "on synthetic results",
          "[estimator]")
{
  // Q(N, m) = 1 + 0.5 N^-0.8 + 0.01 (m0/m): the mesh rate 0.8, the
  // regularisation error 0.01 at m0 and 0.01/3 three times sharper.
  auto Q = [](double N, double sharpen) { return 1 + 0.5 * std::pow(N, -0.8) + 0.01 / sharpen; };
  const MeshValue coarse{Q(1000, 1), 1000}, own{Q(2500, 1), 2500}, fine{Q(6000, 1), 6000};
  const ErrorEstimate e = estimate_error(own, fine, coarse, 0.65, Q(2500, 3), 3);
  CHECK(e.rate_observed);
  CHECK(e.rate == Approx(0.8).epsilon(1e-10));
  CHECK(e.mesh_error == Approx(0.5 * std::pow(2500, -0.8)).epsilon(1e-8));
  CHECK(e.regularization_error == Approx(0.01).epsilon(1e-10));
  CHECK(e.error == Approx(Q(2500, 1) - 1).epsilon(1e-8));
  // Values that are not monotone: the rate cannot be seen, the assumed one is used.
  const MeshValue wiggle{own.value - 1e-3, 1000};
  const ErrorEstimate a = estimate_error(own, fine, wiggle, 0.65, Q(2500, 3), 3);
  CHECK_FALSE(a.rate_observed);
  CHECK(a.rate == 0.65);
  // Two meshes only: the assumed rate.
  const ErrorEstimate b = estimate_error(own, fine, std::nullopt, 0.8, Q(2500, 3), 3);
  CHECK_FALSE(b.rate_observed);
  CHECK(b.mesh_error == Approx(0.5 * std::pow(2500, -0.8)).epsilon(1e-10));
}
