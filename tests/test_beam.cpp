// liquepipe — the pipeline's beam (issue 23): Hermite cubic Euler–Bernoulli
// elements against the textbook statics, and the strip model (stations
// with linear dashpots, loads interpolated between them) against the sine
// series of a beam on a uniform viscous foundation (the linear
// oracle, with the dashpot c given instead of taken from a drag solve).
#include <beam/Beam.h>

#include <catch2/catch.hpp>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <sys/resource.h>

using namespace liquepipe::beam;

namespace {
BeamParameters pipe_beam(std::vector<Support> supports) {
  // A field pipeline: steel, D = 0.5 m, wall 12.7 mm: I = pi/64 (D^4 - d^4).
  BeamParameters p;
  p.length = 60.0;
  const double D = 0.5, d = D - 2 * 0.0127;
  p.bending_stiffness = 210e9 * M_PI / 64 * (std::pow(D, 4) - std::pow(d, 4));
  p.outer_diameter = D;
  p.supports = std::move(supports);
  return p;
}

std::vector<double> strips(double L, int N) {
  std::vector<double> s(N);
  for (int i = 0; i < N; ++i)
    s[i] = (i + 0.5) * L / N;
  return s;
}
} // namespace

TEST_CASE(
    "Beam statics: cantilever and simply supported beam under a uniform load",
    "[beam][statics]") {
  const double q = 150.0; // [N/m]
  {
    BeamParameters p =
        pipe_beam({{SupportKind::clamped, 0.0}, {SupportKind::free, 60.0}});
    Beam b(p, strips(p.length, 5));
    b.solve_static(std::vector<double>(5, q));
    const double L = p.length, EI = p.bending_stiffness;
    const auto pr = b.profile({0.0, 0.5 * L, L});
    // Tip q L^4 / (8 EI); mid-length 17 q L^4 / (384 EI) (the paper's
    // reduction of Horsten's cantilevers to a spring); root moment q L^2 / 2.
    const double tip = q * std::pow(L, 4) / (8 * EI),
                 mid = 17 * q * std::pow(L, 4) / (384 * EI);
    std::printf("cantilever: tip %.9g m (exact %.9g), mid %.9g m (exact %.9g), "
                "root moment "
                "%.6g N m (exact %.6g)\n",
                pr.displacement[2], tip, pr.displacement[1], mid, pr.moment[0],
                q * L * L / 2);
    CHECK(std::abs(pr.displacement[2] / tip - 1) < 1e-10);
    CHECK(std::abs(pr.displacement[1] / mid - 1) < 1e-10);
    // w'' is linear in each element, the moment quadratic: 4 elements per
    // station interval leave 0.5 % at the clamp (measured 0.36 %).
    CHECK(std::abs(pr.moment[0] / (q * L * L / 2) - 1) < 5e-3);
  }
  {
    BeamParameters p =
        pipe_beam({{SupportKind::pinned, 0.0}, {SupportKind::pinned, 60.0}});
    Beam b(p, strips(p.length, 8));
    b.solve_static(std::vector<double>(8, q));
    const double L = p.length, EI = p.bending_stiffness;
    const auto pr = b.profile({0.5 * L});
    const double mid = 5 * q * std::pow(L, 4) / (384 * EI);
    std::printf("simply supported: mid %.9g m (exact %.9g), moment %.6g N m "
                "(exact %.6g), wall "
                "strain %.4g\n",
                pr.displacement[0], mid, pr.moment[0], -q * L * L / 8,
                pr.strain[0]);
    CHECK(std::abs(pr.displacement[0] / mid - 1) < 1e-10);
    // (w'' < 0 under an upward load at mid-span: M = EI w'' = -q L^2 / 8)
    CHECK(std::abs(pr.moment[0] / (-q * L * L / 8) - 1) < 5e-3);
    CHECK(std::abs(pr.strain[0] - 0.25 * pr.moment[0] / p.bending_stiffness) <
          1e-15);
  }
}

TEST_CASE(
    "Strip model against the sine series of a beam on a viscous foundation",
    "[beam][oracle]") {
  // EI w'''' + c w_t = q on simple supports, from rest: the sections are
  // linear dashpots F_i = -c v_i at the strip centres, loads linear between
  // stations; BDF2 with tau_1 / 400 steps. Mode 1 relaxes with tau_1 =
  // c / (EI k_1^4).
  BeamParameters p =
      pipe_beam({{SupportKind::pinned, 0.0}, {SupportKind::pinned, 60.0}});
  const double L = p.length, EI = p.bending_stiffness, q = 150.0,
               c = 2.0e5; // c [N s/m^2]
  const double k1 = M_PI / L, tau1 = c / (EI * std::pow(k1, 4));
  const StationLaw dashpot = [c](const std::vector<double> &v) {
    StationResponse r;
    for (double vi : v)
      r.force.push_back(-c * vi), r.tangent.push_back(-c);
    return r;
  };
  std::vector<double> errors;
  for (int N : {8, 16, 32}) {
    Beam b(p, strips(L, N));
    const std::vector<double> load(N, q);
    const int steps = 400;
    double worst = 0;
    int iterations = 0;
    for (int k = 1; k <= 3 * steps; ++k) {
      const BeamStepStats st = b.step(tau1 / steps, dashpot, load);
      REQUIRE(st.converged);
      iterations = std::max(iterations, st.iterations);
      if (k == steps or k == 3 * steps) {
        const double w = b.profile({0.5 * L}).displacement[0];
        const double exact =
            simply_supported_dashpot_deflection(L, EI, c, q, 0.5 * L, b.time());
        const double e = std::abs(w / exact - 1);
        std::printf("%2d sections: t = %.0f tau_1: mid-span w %.6g m, series "
                    "%.6g m (%+.3f %%)\n",
                    N, b.time() / tau1, w, exact, 100 * (w / exact - 1));
        worst = std::max(worst, e);
      }
    }
    CHECK(iterations <= 2); // linear sections: one Newton step and its check
    errors.push_back(worst);
  }
  CHECK(errors[0] < 0.01);
  CHECK(errors[2] < 0.01);
  // The error falls as sections are added (second order: 4x per halving).
  CHECK(errors[1] < 0.5 * errors[0]);
  CHECK(errors[2] < 0.5 * errors[1]);
}

TEST_CASE("Beam input refused with the item named", "[beam][input]") {
  auto message = [](const BeamParameters &p, const std::vector<double> &s) {
    try {
      Beam b(p, s);
    } catch (const std::invalid_argument &e) {
      return std::string(e.what());
    }
    return std::string();
  };
  auto has = [](const std::string &m, const std::string &part) {
    INFO(m);
    return m.find(part) != std::string::npos;
  };
  const BeamParameters pinned =
      pipe_beam({{SupportKind::pinned, 0.0}, {SupportKind::pinned, 60.0}});
  CHECK(has(message(pinned, {10.0, 70.0}), "station 2 at s = 70 m is outside"));
  CHECK(has(message(pinned, {10.0, 50.0, 40.0}),
            "stations must increase: station 3"));
  CHECK(has(message(pipe_beam({}), {50.0}),
            "no support holds the beam's deflection"));
  CHECK(has(message(pipe_beam({{SupportKind::pinned, 30.0}}), {50.0}),
            "no support resists rotation"));
  CHECK(has(
      message(pipe_beam({{SupportKind::free, 0.0}, {SupportKind::free, 60.0}}),
              {50.0}),
      "no support holds"));
  Support spring{SupportKind::spring, 60.0, -5.0, 0.0, "supports.right"};
  CHECK(has(message(pipe_beam({{SupportKind::clamped, 0.0}, spring}), {50.0}),
            "supports.right: spring stiffness -5"));
  BeamParameters bad = pinned;
  bad.bending_stiffness = 0;
  CHECK(has(message(bad, {50.0}), "bending_stiffness = 0: must be > 0"));
  // A clamp alone, or one pin with a rotational spring, is enough.
  CHECK(message(pipe_beam({{SupportKind::clamped, 0.0}}), {50.0}).empty());
  CHECK(message(pipe_beam({{SupportKind::spring, 0.0, 1e6, 1e7}}), {50.0})
            .empty());
}

TEST_CASE("A beam on an elastic foundation under a load on part of it "
          "(Hetenyi 1946)",
          "[beam][foundation]") {
  using namespace liquepipe::beam;
  const double EI = 1.2e8, k = 1e6, q = 2000; // a 0.5 m steel pipe, stiff soil
  // Foundation and load over the whole free-free beam: w = q/k exactly.
  {
    BeamParameters p;
    p.length = 50;
    p.bending_stiffness = EI;
    p.outer_diameter = 0.5;
    p.supports = {{SupportKind::free, 0, 0, 0, "a"},
                  {SupportKind::free, 50, 0, 0, "b"}};
    p.foundations = {{0, 50, k, "soil"}};
    Beam b(p, {10, 25, 40});
    b.solve_static({q, q, q});
    for (double w : b.station_displacement())
      CHECK(std::abs(w / (q / k) - 1) < 1e-10);
  }
  // A load q on |s - s0| < c of a long beam on the foundation: at s0,
  // w = q/k (1 - exp(-lambda c) cos(lambda c)), lambda = (k/4EI)^(1/4)
  // (Hetenyi, Beams on Elastic Foundation, 1946). One station at s0: the
  // load is constant over the loaded interval, zero beyond.
  const double lambda = std::pow(k / (4 * EI), 0.25), L = 300, s0 = 150;
  for (double c : {5.0, 10.0, 20.0}) {
    BeamParameters p;
    p.length = L;
    p.bending_stiffness = EI;
    p.outer_diameter = 0.5;
    p.elements_per_interval = 200; // lambda h <= 0.16 in the outer intervals
    p.supports = {{SupportKind::free, 0, 0, 0, "a"},
                  {SupportKind::free, L, 0, 0, "b"}};
    p.foundations = {{0, L, k, "soil"}};
    p.load_start = s0 - c;
    p.load_end = s0 + c;
    Beam b(p, {s0});
    b.solve_static({q});
    const double exact =
        q / k * (1 - std::exp(-lambda * c) * std::cos(lambda * c));
    const double w = b.station_displacement()[0];
    std::printf("loaded length 2c = %g m: w(s0) = %.8g m, Hetenyi %.8g m: "
                "%+.2e\n",
                2 * c, w, exact, w / exact - 1);
    CHECK(std::abs(w / exact - 1) < 1e-5);
    // Far from the load the beam is straight and at rest.
    CHECK(std::abs(b.profile({5.0}).displacement[0]) < 1e-9 * exact);
  }
}

TEST_CASE("A stiff foundation refines the beam into thousands of nodes: sparse "
          "matrices, and a node count bounded before it is allocated",
          "[beam][large]") {
  // field_zone.toml's beam (issue 36, item 8): 160 m of a 0.5 m steel pipe,
  // free ends, a 40 m zone loaded by 8 stations, the rest on a Winkler
  // foundation. At k = 1e14 N/m^2 the rule h <= 0.25/lambda makes ~10^4
  // nodes; the dense assembly held two (2n)^2 matrices: 6.7 GB.
  BeamParameters p;
  p.length = 160;
  p.bending_stiffness = 1.213e8;
  p.outer_diameter = 0.5;
  p.supports = {{SupportKind::free, 0, 0, 0, "left"}, {SupportKind::free, 160, 0, 0, "right"}};
  p.load_start = 60;
  p.load_end = 100;
  const std::vector<double> stations = {62.5, 67.5, 72.5, 77.5, 82.5, 87.5, 92.5, 97.5};
  auto peak_rss = []() {
    rusage u{};
    getrusage(RUSAGE_SELF, &u);
    return double(u.ru_maxrss) * 1024; // [bytes] (Linux: kB)
  };
  const double k = 1e14, q = 1000;
  p.foundations = {{0, 60, k, "zone.foundation_stiffness on [0, zone.from]"},
                   {100, 160, k, "zone.foundation_stiffness on [zone.to, beam.length]"}};
  const BeamNodeCount count = count_beam_nodes(p, stations);
  const double before = peak_rss();
  Beam b(p, stations);
  b.solve_static(std::vector<double>(stations.size(), q));
  const double grown = peak_rss() - before;
  const double dense = 2.0 * 8 * std::pow(2.0 * double(b.nodes().size()), 2);
  std::printf("k = %g N/m^2: %zu nodes (counted %.0f, %.0f on the foundations, elements of "
              "%.3g m); peak memory +%.1f MB (dense matrices: %.0f MB)\n",
              k, b.nodes().size(), count.nodes, count.foundation_nodes,
              count.foundation_element, grown / 1e6, dense / 1e6);
  CHECK(double(b.nodes().size()) == count.nodes);
  CHECK(b.nodes().size() > 10000);
  CHECK(grown < 200e6);
  // Nearly rigid outside the zone: the zone is about a clamped-clamped beam
  // of 40 m, w(80 m) = q L^4 / (384 EI), lengthened by ~1/lambda at each
  // end (lambda = 21/m here: +1 %).
  const double clamped = q * std::pow(40.0, 4) / (384 * p.bending_stiffness);
  const double w = b.profile({80.0}).displacement[0];
  std::printf("  w(80 m) = %.6g m, clamped-clamped %.6g m: %+.2e\n", w, clamped,
              w / clamped - 1);
  CHECK(w / clamped - 1 > 0);
  CHECK(w / clamped - 1 < 0.03);
  // 1e19 asks for ~1.8e5 nodes, 1e300 for more than an int counts:
  // refused before any is made, naming the counts and the bound.
  for (double stiff : {1e19, 1e300}) {
    for (auto &f : p.foundations)
      f.stiffness = stiff;
    const double before_refusal = peak_rss();
    CHECK(count_beam_nodes(p, stations).nodes > max_beam_nodes);
    CHECK_THROWS_WITH(Beam(p, stations), Catch::Contains("nodes") &&
                                             Catch::Contains("more than the 100000") &&
                                             Catch::Contains("0.25/lambda"));
    CHECK(peak_rss() - before_refusal < 50e6);
  }
}
