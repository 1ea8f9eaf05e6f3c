#include "beam/Beam.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <span>
#include <stdexcept>

#include <Eigen/SparseCore>
#include <Eigen/SparseLU>
#include <fmt/format.h>

namespace liquepipe::beam {

namespace {
std::string where(const Support &s, std::size_t k) {
  return s.name.empty() ? fmt::format("support {}", k + 1) : s.name;
}

/// Hermite cubic shape functions on xi in [0, 1] for an element of length h
/// (unknowns w_a, w'_a, w_b, w'_b), their values and second derivatives in s.
void hermite(double xi, double h, double N[4], double N2[4]) {
  const double x2 = xi * xi, x3 = x2 * xi;
  N[0] = 1 - 3 * x2 + 2 * x3;
  N[1] = h * (xi - 2 * x2 + x3);
  N[2] = 3 * x2 - 2 * x3;
  N[3] = h * (-x2 + x3);
  N2[0] = (-6 + 12 * xi) / (h * h);
  N2[1] = (-4 + 6 * xi) / h;
  N2[2] = (6 - 12 * xi) / (h * h);
  N2[3] = (-2 + 6 * xi) / h;
}
} // namespace

const char *support_kind_name(SupportKind kind) {
  switch (kind) {
  case SupportKind::clamped:
    return "clamped";
  case SupportKind::pinned:
    return "pinned";
  case SupportKind::spring:
    return "spring";
  case SupportKind::free:
    break;
  }
  return "free";
}

void BeamParameters::validate() const {
  auto bad = [](const std::string &key, double v, const std::string &allowed) {
    throw std::invalid_argument(
        fmt::format("beam: {} = {:g}: must be {}", key, v, allowed));
  };
  if (!(length > 0) or !std::isfinite(length))
    bad("length", length, "> 0 [m]");
  if (!(bending_stiffness > 0) or !std::isfinite(bending_stiffness))
    bad("bending_stiffness", bending_stiffness, "> 0 [N m^2]");
  if (!(mass_per_length >= 0) or !std::isfinite(mass_per_length))
    bad("mass_per_length", mass_per_length, ">= 0 [kg/m]");
  if (!(outer_diameter > 0) or !std::isfinite(outer_diameter))
    bad("outer_diameter", outer_diameter, "> 0 [m]");
  if (elements_per_interval < 1 or elements_per_interval > 1000)
    bad("elements_per_interval", elements_per_interval, "in [1, 1000]");
  std::vector<double> held; // positions restrained in w
  bool rotation = false;
  for (std::size_t k = 0; k < supports.size(); ++k) {
    const Support &s = supports[k];
    if (!(s.position >= 0 and s.position <= length))
      throw std::invalid_argument(fmt::format(
          "beam: {}: position = {:g} m is outside the beam [0, {:g}] m",
          where(s, k), s.position, length));
    if (s.kind == SupportKind::spring and
        (!(s.stiffness >= 0) or !(s.rotational_stiffness >= 0) or
         !std::isfinite(s.stiffness) or !std::isfinite(s.rotational_stiffness)))
      throw std::invalid_argument(
          fmt::format("beam: {}: spring stiffness {:g} N/m, rotational {:g} N "
                      "m/rad: both must be >= 0",
                      where(s, k), s.stiffness, s.rotational_stiffness));
    if (s.kind == SupportKind::clamped or s.kind == SupportKind::pinned or
        (s.kind == SupportKind::spring and s.stiffness > 0))
      held.push_back(s.position);
    if (s.kind == SupportKind::clamped or
        (s.kind == SupportKind::spring and s.rotational_stiffness > 0))
      rotation = true;
  }
  for (std::size_t k = 0; k < foundations.size(); ++k) {
    const Foundation &f = foundations[k];
    const std::string name =
        f.name.empty() ? fmt::format("foundation {}", k + 1) : f.name;
    if (!(f.from >= 0 and f.to <= length and f.from < f.to))
      throw std::invalid_argument(fmt::format(
          "beam: {}: [{:g}, {:g}] m must be an interval inside [0, {:g}] m",
          name, f.from, f.to, length));
    if (!(f.stiffness >= 0) or !std::isfinite(f.stiffness))
      throw std::invalid_argument(fmt::format(
          "beam: {}: stiffness = {:g} N/m^2 must be >= 0", name, f.stiffness));
    if (f.stiffness > 0) // an interval holds deflection and rotation
      held.push_back(f.from), held.push_back(f.to);
  }
  const double a = std::isnan(load_start) ? 0.0 : load_start,
               b = std::isnan(load_end) ? length : load_end;
  if (!(a >= 0 and b <= length and a < b))
    throw std::invalid_argument(
        fmt::format("beam: the loaded interval [{:g}, {:g}] m must lie inside "
                    "[0, {:g}] m",
                    a, b, length));
  std::sort(held.begin(), held.end());
  const bool two_points =
      !held.empty() and held.back() - held.front() > 1e-12 * length;
  if (held.empty())
    throw std::invalid_argument(
        "beam: no support holds the beam's deflection (clamped, pinned, a "
        "spring with stiffness > 0 or a foundation): it would drift as a "
        "rigid body under any net load");
  if (!rotation and !two_points)
    throw std::invalid_argument(fmt::format(
        "beam: the supports hold the deflection only at s = {:g} m and no "
        "support resists "
        "rotation: the beam would turn about that point as a rigid body; add a "
        "second "
        "support, clamp it, or give a spring a rotational stiffness",
        held.front()));
}

namespace {
/// The loaded interval [a, b] of p (the whole beam by default) [m].
std::pair<double, double> loaded_interval(const BeamParameters &p) {
  return {std::isnan(p.load_start) ? 0.0 : p.load_start,
          std::isnan(p.load_end) ? p.length : p.load_end};
}

/// The largest element on [a, b]: 0.25/lambda on a foundation, lambda =
/// (k/4EI)^(1/4) its decay rate (cubic Hermite: the Hetenyi test's error
/// ~1e-6 at lambda h = 0.16); infinite elsewhere.
double max_element_size(const BeamParameters &p, double a, double b) {
  double h = std::numeric_limits<double>::infinity();
  for (const Foundation &f : p.foundations)
    if (f.stiffness > 0 and a < f.to and b > f.from)
      h = std::min(h, 0.25 / std::pow(f.stiffness / (4 * p.bending_stiffness), 0.25));
  return h;
}

/// Intervals between the points of interest (the ends, the stations, the
/// supports, the foundations' and the loaded interval's ends) and the
/// elements of each, counted in double: a count is bounded before it is
/// made (a stiff foundation asks for (b - a) / (0.25/lambda) elements,
/// beyond any int for k ~ 1e300).
struct Interval {
  double a, b, elements;
};
std::vector<Interval> intervals(const BeamParameters &p,
                                const std::vector<double> &stations) {
  const double L = p.length;
  const auto [load_a, load_b] = loaded_interval(p);
  std::vector<double> points = {0.0, L, load_a, load_b};
  points.insert(points.end(), stations.begin(), stations.end());
  for (const Support &s : p.supports)
    points.push_back(s.position);
  for (const Foundation &f : p.foundations)
    points.push_back(f.from), points.push_back(f.to);
  std::sort(points.begin(), points.end());
  const double tol = 1e-12 * L;
  points.erase(
      std::unique(points.begin(), points.end(),
                  [tol](double a, double b) { return std::abs(a - b) <= tol; }),
      points.end());
  std::vector<Interval> out;
  for (std::size_t k = 0; k + 1 < points.size(); ++k) {
    const double a = points[k], b = points[k + 1];
    out.push_back({a, b,
                   std::max(double(p.elements_per_interval),
                            std::ceil((b - a) / max_element_size(p, a, b) - 1e-9))});
  }
  return out;
}
} // namespace

BeamNodeCount count_beam_nodes(const BeamParameters &p,
                               const std::vector<double> &stations) {
  BeamNodeCount c;
  const std::vector<Interval> parts = intervals(p, stations);
  c.intervals = int(parts.size());
  c.nodes = 1;
  for (const Interval &i : parts) {
    c.nodes += i.elements;
    if (i.elements > p.elements_per_interval)
      c.foundation_nodes += i.elements, c.foundation_element = std::min(
                                            c.foundation_element, (i.b - i.a) / i.elements);
  }
  return c;
}

Beam::Beam(const BeamParameters &parameters, std::vector<double> stations)
    : _p(parameters), _stations(std::move(stations)) {
  _p.validate();
  const double L = _p.length;
  if (_stations.empty())
    throw std::invalid_argument(
        "beam: no stations (at least one section is needed)");
  for (std::size_t i = 0; i < _stations.size(); ++i) {
    if (!(_stations[i] >= 0 and _stations[i] <= L))
      throw std::invalid_argument(fmt::format(
          "beam: station {} at s = {:g} m is outside the beam [0, {:g}] m",
          i + 1, _stations[i], L));
    if (i > 0 and !(_stations[i] > _stations[i - 1]))
      throw std::invalid_argument(
          fmt::format("beam: stations must increase: station {} at s = {:g} m "
                      "follows {:g} m",
                      i + 1, _stations[i], _stations[i - 1]));
  }
  const auto [load_a, load_b] = loaded_interval(_p);
  if (_stations.front() < load_a or _stations.back() > load_b)
    throw std::invalid_argument(fmt::format(
        "beam: the stations must lie in the loaded interval [{:g}, {:g}] m",
        load_a, load_b));
  // Bounded before anything of that size is allocated.
  const BeamNodeCount count = count_beam_nodes(_p, _stations);
  if (!(count.nodes <= max_beam_nodes))
    throw std::invalid_argument(fmt::format(
        "beam: {:.0f} nodes ({} interval(s) between the points of interest at "
        "elements_per_interval = {}, {:.0f} nodes on foundations at elements of "
        "{:.3g} m = 0.25/lambda), more than the {:.0f} a beam may have",
        count.nodes, count.intervals, _p.elements_per_interval,
        count.foundation_nodes, count.foundation_element, max_beam_nodes));
  for (const Interval &i : intervals(_p, _stations)) {
    const int ne = int(i.elements);
    for (int e = 0; e < ne; ++e)
      _nodes.push_back(i.a + (i.b - i.a) * e / ne);
  }
  _nodes.push_back(L);
  assemble_operators();
  const int n = num_dofs();
  _x = _x1 = Eigen::VectorXd::Zero(n);
  _v = _v1 = Eigen::VectorXd::Zero(n);
  _force.assign(_stations.size(), 0.0);
}

int Beam::node_of(double s) const {
  auto it = std::min_element(_nodes.begin(), _nodes.end(), [s](double a, double b) {
    return std::abs(a - s) < std::abs(b - s);
  });
  return int(it - _nodes.begin());
}

void Beam::assemble_operators() {
  // Banded (the elements), and sparse: the station values and the load
  // operator reach two station intervals. Assembled from triplets, which
  // sum duplicates in insertion order: the element order of a dense
  // assembly, so the same values (exact zeros pruned, as sparseView did).
  using Triplet = Eigen::Triplet<double>;
  const int n = num_dofs();
  const int ne = int(_nodes.size()) - 1;
  const double EI = _p.bending_stiffness, m = _p.mass_per_length;
  std::vector<Triplet> k, mass;
  k.reserve(16 * std::size_t(ne) * (1 + _p.foundations.size()) + 2 * _p.supports.size());
  mass.reserve(16 * std::size_t(ne));
  auto add = [](std::vector<Triplet> &t, int e, double c, const Eigen::Matrix4d &A) {
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 4; ++j)
        t.emplace_back(2 * e + i, 2 * e + j, c * A(i, j));
  };
  for (int e = 0; e < ne; ++e) {
    const double h = _nodes[e + 1] - _nodes[e];
    Eigen::Matrix4d Ke, Me;
    Ke << 12, 6 * h, -12, 6 * h, 6 * h, 4 * h * h, -6 * h, 2 * h * h, -12,
        -6 * h, 12, -6 * h, 6 * h, 2 * h * h, -6 * h, 4 * h * h;
    Me << 156, 22 * h, 54, -13 * h, 22 * h, 4 * h * h, 13 * h, -3 * h * h, 54,
        13 * h, 156, -22 * h, -13 * h, -3 * h * h, -22 * h, 4 * h * h;
    add(k, e, EI / (h * h * h), Ke);
    add(mass, e, m * h / 420, Me);
    // A Winkler foundation: k int N^T N ds, the consistent mass's pattern.
    const double mid = 0.5 * (_nodes[e] + _nodes[e + 1]);
    for (const Foundation &f : _p.foundations)
      if (mid > f.from and mid < f.to)
        add(k, e, f.stiffness * h / 420, Me);
  }
  for (const Support &s : _p.supports) {
    const int a = node_of(s.position);
    switch (s.kind) {
    case SupportKind::clamped:
      _fixed.push_back(2 * a), _fixed.push_back(2 * a + 1);
      break;
    case SupportKind::pinned:
      _fixed.push_back(2 * a);
      break;
    case SupportKind::spring:
      k.emplace_back(2 * a, 2 * a, s.stiffness);
      k.emplace_back(2 * a + 1, 2 * a + 1, s.rotational_stiffness);
      break;
    case SupportKind::free:
      break;
    }
  }
  std::sort(_fixed.begin(), _fixed.end());
  _fixed.erase(std::unique(_fixed.begin(), _fixed.end()), _fixed.end());
  const auto nonzero = [](Eigen::Index, Eigen::Index, const double &v) { return v != 0; };
  _K.resize(n, n);
  _K.setFromTriplets(k.begin(), k.end());
  _K.prune(nonzero);
  _M.resize(n, n);
  _M.setFromTriplets(mass.begin(), mass.end());
  _M.prune(nonzero);
  assemble_loads();
}

void Beam::assemble_loads() {
  // Station values and the load operator: q(s) = sum_i q_i phi_i(s), phi_i
  // the linear hats over the stations, constant beyond the end stations;
  // f_j = int N_j q ds by 3-point Gauss (exact: cubic x linear).
  using Triplet = Eigen::Triplet<double>;
  const int n = num_dofs();
  const int ne = int(_nodes.size()) - 1;
  const int N = int(_stations.size());
  const auto [load_a, load_b] = loaded_interval(_p);
  std::vector<Triplet> st, load;
  for (int i = 0; i < N; ++i)
    st.emplace_back(i, 2 * node_of(_stations[i]), 1.0);
  // The (at most two) hats that are not zero at s, (index, value) pairs.
  auto hats = [&](double s, std::array<std::pair<int, double>, 2> &phi) {
    phi = {{{-1, 0.0}, {-1, 0.0}}};
    if (s < load_a or s > load_b)
      return;
    if (s <= _stations.front())
      phi[0] = {0, 1.0};
    else if (s >= _stations.back())
      phi[0] = {N - 1, 1.0};
    else {
      const int i =
          int(std::upper_bound(_stations.begin(), _stations.end(), s) -
              _stations.begin()) -
          1;
      const double r = (s - _stations[i]) / (_stations[i + 1] - _stations[i]);
      phi[0] = {i, 1 - r}, phi[1] = {i + 1, r};
    }
  };
  const double gx[3] = {0.5 - std::sqrt(0.15), 0.5, 0.5 + std::sqrt(0.15)};
  const double gw[3] = {5.0 / 18, 8.0 / 18, 5.0 / 18};
  std::array<std::pair<int, double>, 2> phi;
  load.reserve(24 * std::size_t(ne));
  for (int e = 0; e < ne; ++e) {
    const double h = _nodes[e + 1] - _nodes[e];
    for (int g = 0; g < 3; ++g) {
      double Nv[4], N2[4];
      hermite(gx[g], h, Nv, N2);
      hats(_nodes[e] + gx[g] * h, phi);
      for (int a = 0; a < 4; ++a)
        for (const auto &[i, value] : phi)
          if (i >= 0 and value != 0)
            load.emplace_back(2 * e + a, i, gw[g] * h * Nv[a] * value);
    }
  }
  const auto nonzero = [](Eigen::Index, Eigen::Index, const double &v) { return v != 0; };
  _S.resize(N, n);
  _S.setFromTriplets(st.begin(), st.end());
  _P.resize(n, N);
  _P.setFromTriplets(load.begin(), load.end());
  _P.prune(nonzero);
}

Eigen::VectorXd Beam::solve_constrained(const Eigen::SparseMatrix<double> &A,
                                        const Eigen::VectorXd &b) const {
  // The constrained unknowns: their rows and columns replaced by the
  // identity, their right-hand side 0.
  std::vector<char> fixed(b.size(), 0);
  for (int j : _fixed)
    fixed[j] = 1;
  Eigen::SparseMatrix<double> Ac = A;
  Ac.prune([&](Eigen::Index i, Eigen::Index j, double) {
    return !fixed[i] and !fixed[j];
  });
  for (int j : _fixed)
    Ac.coeffRef(j, j) = 1.0;
  Eigen::VectorXd bc = b;
  for (int j : _fixed)
    bc[j] = 0;
  Ac.makeCompressed();
  // The step's matrix has the same pattern at every iteration and step (K,
  // M and the structural product P T S): its column ordering and
  // elimination tree (analyzePattern) are kept and only the numbers are
  // factorised again (compute() is analyzePattern() then factorize(): the
  // same factors).
  const auto outer = std::span<const int>(Ac.outerIndexPtr(), Ac.outerSize() + 1);
  const auto inner = std::span<const int>(Ac.innerIndexPtr(), Ac.nonZeros());
  if (!_lu or !std::equal(outer.begin(), outer.end(), _lu_outer.begin(), _lu_outer.end())
      or !std::equal(inner.begin(), inner.end(), _lu_inner.begin(), _lu_inner.end())) {
    _lu = std::make_unique<Eigen::SparseLU<Eigen::SparseMatrix<double>>>();
    _lu->analyzePattern(Ac);
    _lu_outer.assign(outer.begin(), outer.end());
    _lu_inner.assign(inner.begin(), inner.end());
  }
  _lu->factorize(Ac);
  if (_lu->info() != Eigen::Success)
    throw std::runtime_error(
        "beam: the step's matrix is singular (a support missing, or the "
        "sections' tangent cancels the stiffness)");
  return _lu->solve(bc);
}

void Beam::solve_static(const std::vector<double> &load) {
  const Eigen::Map<const Eigen::VectorXd> q(load.data(),
                                            Eigen::Index(load.size()));
  if (q.size() != _S.rows())
    throw std::invalid_argument(
        "beam: solve_static: one load per station is needed");
  _x = solve_constrained(_K, _P * q);
}

std::vector<double> Beam::predicted_station_displacement(double dt) const {
  const Eigen::VectorXd w = _S * _x, v = _S * _v;
  Eigen::VectorXd p = w + dt * v;
  if (_steps >= 1 and _dt_last > 0)
    p += 0.5 * dt * dt * (v - _S * _v1) / _dt_last;
  return std::vector<double>(p.data(), p.data() + p.size());
}

void Beam::restore(const State &s) {
  _x = s.x;
  _x1 = s.x1;
  _v = s.v;
  _v1 = s.v1;
  _time = s.time;
  _dt_last = s.dt_last;
  _steps = s.steps;
  _force = s.force;
}

BeamStepStats Beam::step(double dt, const StationLaw &law,
                         const std::vector<double> &load, double tolerance,
                         double velocity_floor, int max_iterations) {
  if (!(dt > 0))
    throw std::invalid_argument(
        fmt::format("beam: step: dt = {:g} s must be > 0", dt));
  const int N = int(_S.rows());
  if (int(load.size()) != N)
    throw std::invalid_argument("beam: step: one load per station is needed");
  const Eigen::Map<const Eigen::VectorXd> q(load.data(), N);
  // BDF2 with a variable step (BDF1 for the first): y' = a0 y + a1 y_n + a2
  // y_n-1.
  double a0 = 1 / dt, a1 = -1 / dt, a2 = 0;
  if (_steps > 0) {
    const double w = dt / _dt_last;
    a0 = (1 + 2 * w) / (1 + w) / dt;
    a1 = -(1 + w) / dt;
    a2 = w * w / (1 + w) / dt;
  }
  const Eigen::VectorXd rv = a1 * _x + a2 * _x1;           // v = a0 x + rv
  const Eigen::VectorXd ra = a0 * rv + a1 * _v + a2 * _v1; // acc = a0^2 x + ra
  Eigen::VectorXd x = _x + dt * _v;                        // predictor
  BeamStepStats stats;
  StationResponse r;
  for (int it = 1; it <= max_iterations; ++it) {
    const Eigen::VectorXd v = a0 * x + rv;
    const Eigen::VectorXd vs = _S * v;
    r = law(std::vector<double>(vs.data(), vs.data() + N));
    if (int(r.force.size()) != N or int(r.tangent.size()) != N)
      throw std::runtime_error(
          "beam: the sections returned the wrong number of forces");
    const Eigen::Map<const Eigen::VectorXd> F(r.force.data(), N),
        T(r.tangent.data(), N);
    const Eigen::VectorXd R = _M * (a0 * a0 * x + ra) + _K * x - _P * (F + q);
    const Eigen::SparseMatrix<double> PTS = _P * T.asDiagonal() * _S;
    const Eigen::SparseMatrix<double> J = a0 * a0 * _M + _K - a0 * PTS;
    const Eigen::VectorXd dx = solve_constrained(J, -R);
    x += dx;
    // The station-velocity update against the velocity, floored by
    // velocity_floor and by the round-off of the displacements (1e-10 of
    // them: the stiffness of fine Hermite elements is ill-conditioned,
    // ~(L/h)^4, and the velocity of a slowing beam falls below what the
    // displacements resolve).
    const double dv = (a0 * (_S * dx)).cwiseAbs().maxCoeff();
    const double scale =
        std::max({(_S * (a0 * x + rv)).cwiseAbs().maxCoeff(), velocity_floor,
                  1e-10 * a0 * (_S * x).cwiseAbs().maxCoeff()});
    stats.iterations = it;
    stats.residual = dv / scale;
    if (!std::isfinite(stats.residual))
      break;
    if (stats.residual <= tolerance) {
      stats.converged = true;
      break;
    }
  }
  _force = r.force;
  _x1 = _x;
  _x = x;
  _v1 = _v;
  _v = a0 * x + rv;
  _time += dt;
  _dt_last = dt;
  ++_steps;
  return stats;
}

std::vector<double> Beam::station_displacement() const {
  const Eigen::VectorXd w = _S * _x;
  return {w.data(), w.data() + w.size()};
}

std::vector<double> Beam::station_velocity() const {
  const Eigen::VectorXd v = _S * _v;
  return {v.data(), v.data() + v.size()};
}

std::pair<int, double> Beam::locate(double s) const {
  const int ne = int(_nodes.size()) - 1;
  int e =
      int(std::upper_bound(_nodes.begin(), _nodes.end(), s) - _nodes.begin()) -
      1;
  e = std::clamp(e, 0, ne - 1);
  const double h = _nodes[e + 1] - _nodes[e];
  return {e, std::clamp((s - _nodes[e]) / h, 0.0, 1.0)};
}

Beam::Profile Beam::profile(const std::vector<double> &s) const {
  Profile p;
  const double tol = 1e-12 * _p.length;
  auto at = [&](int e, double xi, double &w, double &k) {
    const double h = _nodes[e + 1] - _nodes[e];
    double N[4], N2[4];
    hermite(xi, h, N, N2);
    w = k = 0;
    for (int a = 0; a < 4; ++a)
      w += N[a] * _x[2 * e + a], k += N2[a] * _x[2 * e + a];
  };
  const int ne = int(_nodes.size()) - 1;
  for (double si : s) {
    auto [e, xi] = locate(si);
    double w, k;
    at(e, xi, w, k);
    // At an interior node: the mean of the two elements' curvatures.
    const int node = xi >= 1 - 1e-14 ? e + 1 : (xi <= 1e-14 ? e : -1);
    if (node > 0 and node < ne and std::abs(_nodes[node] - si) <= tol) {
      double w0, k0, w1, k1;
      at(node - 1, 1.0, w0, k0);
      at(node, 0.0, w1, k1);
      k = 0.5 * (k0 + k1);
    }
    p.displacement.push_back(w);
    p.curvature.push_back(k);
    p.moment.push_back(_p.bending_stiffness * k);
    p.strain.push_back(0.5 * _p.outer_diameter * k);
  }
  return p;
}

double simply_supported_dashpot_deflection(double L, double EI, double c,
                                           double q, double s, double t,
                                           int terms) {
  double w = 0;
  for (int n = 1; n <= terms; n += 2) {
    const double k = n * M_PI / L, k4 = k * k * k * k;
    w += 4 * q / (n * M_PI * EI * k4) * (1 - std::exp(-EI * k4 * t / c)) *
         std::sin(k * s);
  }
  return w;
}

} // namespace liquepipe::beam
