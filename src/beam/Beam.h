// liquepipe — the pipeline as an Euler–Bernoulli beam along its axis
// (issue 23): Hermite cubic elements, supports, and the implicit time step
// of a beam loaded by soil sections at stations along it. SI units.
#pragma once

#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Dense>
#include <Eigen/SparseCore>
#include <Eigen/SparseLU>

namespace liquepipe::beam {

/// How the beam is held at a point: `clamped` (w = 0, w' = 0), `pinned`
/// (w = 0), `spring` (a translational spring k [N/m] and a rotational one
/// k_r [N m/rad], either may be 0) or `free`.
enum class SupportKind { clamped, pinned, spring, free };

/// The scene's name of a support kind ("clamped", "pinned", "spring", "free").
const char *support_kind_name(SupportKind kind);

/// @brief A support of the beam at s = `position`.
struct Support {
  SupportKind kind = SupportKind::free;
  double position = 0;             ///< s [m], in [0, L]
  double stiffness = 0;            ///< k [N/m] (spring)
  double rotational_stiffness = 0; ///< k_r [N m/rad] (spring)
  std::string name;                ///< for messages ("supports.left", ...)
};

/// @brief An elastic (Winkler) foundation on s in [from, to]: a restoring
/// force -k w per unit length, k [N/m^2] (soil that did not liquefy: e.g.
/// the uplift spring of a pipeline code, peak resistance over the
/// displacement that mobilises it).
struct Foundation {
  double from = 0, to = 0; ///< [m]
  double stiffness = 0;    ///< k [N/m^2]
  std::string name;        ///< for messages
};

/// @brief The beam: length, bending stiffness, mass, supports, the FE mesh.
struct BeamParameters {
  double length = 0;            ///< L [m]
  double bending_stiffness = 0; ///< EI [N m^2]
  double mass_per_length = 0;   ///< m [kg/m] (0: quasi-static)
  double outer_diameter =
      0; ///< D [m]: the wall strain is D/2 times the curvature
  int elements_per_interval =
      4; ///< Hermite elements between consecutive nodes of interest
  std::vector<Support> supports;
  std::vector<Foundation> foundations;
  /// The stations' loads act on [load_start, load_end] only [m] (linear
  /// between stations, constant from the end stations to these bounds, 0
  /// outside: a liquefied zone between stretches that did not liquefy).
  /// NaN: the whole beam.
  double load_start = std::numeric_limits<double>::quiet_NaN();
  double load_end = std::numeric_limits<double>::quiet_NaN();

  /// @brief Refuses a beam that cannot be solved, naming the item and what is
  /// allowed: non-positive L, EI or D, negative m, a support or a
  /// foundation outside [0, L], a negative spring, a loaded interval outside
  /// [0, L], and supports and foundations that leave a rigid-body motion
  /// free (a translation or a rotation of the whole beam).
  /// @throws std::invalid_argument
  void validate() const;
};

/// The most nodes a beam may have (2 unknowns each): its banded matrices
/// and their solve at 1e5 nodes take milliseconds, but every output time
/// writes every node (profile.csv, beam.xdmf), and a finer beam resolves
/// nothing a pipeline needs (decay lengths of L/25 000; the Hermite
/// elements reach 1e-6 at lambda h = 0.16).
constexpr double max_beam_nodes = 1e5;

/// @brief How many FE nodes a beam of these parameters and stations has,
/// counted before any is made (Beam refuses more than max_beam_nodes).
struct BeamNodeCount {
  double nodes = 0;            ///< all of them
  int intervals = 0;           ///< between the points of interest
  double foundation_nodes = 0; ///< in intervals refined for a foundation
  /// the smallest element there [m] (0.25/lambda; infinite if none)
  double foundation_element = std::numeric_limits<double>::infinity();
};
/// @pre p valid (BeamParameters::validate), stations increasing in [0, L]
BeamNodeCount count_beam_nodes(const BeamParameters &p,
                               const std::vector<double> &stations);

/// @brief What the soil sections return for the station velocities v_i:
/// the force per unit length F_i [N/m] on the pipe (along w) and its
/// tangent dF_i/dv_i [N s/m^2].
struct StationResponse {
  std::vector<double> force;
  std::vector<double> tangent;
};

/// The soil's response to the station velocities (one call per coupling
/// iteration).
using StationLaw =
    std::function<StationResponse(const std::vector<double> &velocity)>;

/// @brief What one implicit step did.
struct BeamStepStats {
  int iterations = 0;  ///< coupling (Newton) iterations
  double residual = 0; ///< the last velocity update / the velocity scale
  bool converged = false;
};

/// @brief An Euler–Bernoulli beam on s in [0, L] with Hermite cubic
/// elements (w and w' at every node), loaded by forces per unit length
/// given at N stations s_1 < ... < s_N and interpolated linearly between
/// them (constant from the first station to s = 0 and from the last to
/// s = L, or to the bounds of the loaded interval, zero beyond). Nodes are
/// placed at the stations, the supports, the foundations' and the loaded
/// interval's ends and the beam's ends, with `elements_per_interval`
/// elements between consecutive ones (more on a foundation: at most
/// 0.25/lambda long, lambda = (k/4EI)^(1/4) its decay rate), at most
/// max_beam_nodes in all. The matrices are sparse (banded: Hermite
/// elements couple neighbouring nodes only).
///
/// The step solves, with BDF2 in time (BDF1 for the first step),
///   M w_tt + K w = P (F(S w_t) + q),
/// K the bending stiffness with the support springs, M the consistent mass,
/// S the values at the stations, P the load operator of station loads and
/// q a given load per length at the stations (net buoyancy, say); the
/// soil's F(v) is linearised with its tangent and iterated to the tolerance
/// (Newton on the interface).
class Beam {
public:
  /// @pre stations strictly increasing, inside [0, L] and inside the
  /// loaded interval
  /// @throws std::invalid_argument naming what is wrong (also more than
  /// max_beam_nodes nodes, before they are allocated)
  Beam(const BeamParameters &parameters, std::vector<double> stations);

  /// Number of unknowns (2 per node).
  int num_dofs() const { return int(_nodes.size()) * 2; }
  /// The FE nodes [m].
  const std::vector<double> &nodes() const { return _nodes; }
  const std::vector<double> &stations() const { return _stations; }

  /// @brief One implicit step of size dt [s] (collective in nothing: the
  /// beam is small and solved redundantly by every caller).
  /// @param[in] dt the step [s]
  /// @param[in] law the sections' force and tangent for station velocities
  /// @param[in] load q at the stations [N/m] (added to the sections' forces)
  /// @param[in] tolerance the iterations stop when the station-velocity
  ///   update is below tolerance x max(|v|, velocity_floor, the round-off
  ///   of the displacements: 1e-10 |w| / dt)
  /// @param[in] velocity_floor [m/s]
  /// @param[in] max_iterations
  BeamStepStats step(double dt, const StationLaw &law,
                     const std::vector<double> &load, double tolerance = 1e-6,
                     double velocity_floor = 1e-12, int max_iterations = 30);

  /// @brief w at the stations predicted for t + dt by a Taylor step from the
  /// last two velocities (w + dt v + dt^2/2 a; no acceleration before the
  /// second step), as RigidPipe::predicted_displacement predicts a pipe:
  /// where the sections' meshes go during the step, and the reference of
  /// the step's error estimate.
  std::vector<double> predicted_station_displacement(double dt) const;
  /// Order of the next step (1: backward Euler for the first, then 2).
  int order() const { return _steps > 0 ? 2 : 1; }
  /// Steps taken.
  int steps() const { return _steps; }

  /// Everything a step changes (to take a step back).
  struct State {
    Eigen::VectorXd x, x1, v, v1;
    double time = 0, dt_last = 0;
    int steps = 0;
    std::vector<double> force;
  };
  State state_copy() const { return {_x, _x1, _v, _v1, _time, _dt_last, _steps, _force}; }
  void restore(const State &s);

  /// @brief The static deflection under station loads q (no sections).
  void solve_static(const std::vector<double> &load);

  double time() const { return _time; }
  /// w at the stations [m].
  std::vector<double> station_displacement() const;
  /// w_t at the stations [m/s] (the last step's BDF derivative).
  std::vector<double> station_velocity() const;
  /// The forces per unit length the sections returned in the last step [N/m].
  const std::vector<double> &station_force() const { return _force; }
  /// @brief w, the curvature w'' [1/m], the bending moment EI w'' [N m] and
  /// the axial wall strain D/2 w'' at the points s (w'' from the element
  /// containing s; at a node, the mean of its two elements).
  struct Profile {
    std::vector<double> displacement, curvature, moment, strain;
  };
  Profile profile(const std::vector<double> &s) const;
  /// The nodal unknowns (w_0, w'_0, w_1, w'_1, ...).
  const Eigen::VectorXd &state() const { return _x; }

private:
  BeamParameters _p;
  std::vector<double> _stations, _nodes;
  Eigen::SparseMatrix<double> _K, _M, _S,
      _P;                  // stiffness, mass, station values, load operator
  std::vector<int> _fixed; // constrained unknowns (w = 0 or w' = 0)
  Eigen::VectorXd _x, _x1;      // w at t_n, t_{n-1}
  Eigen::VectorXd _v, _v1;      // w_t at t_n, t_{n-1}
  double _time = 0, _dt_last = 0;
  int _steps = 0;
  std::vector<double> _force;

  /// The element containing s and the local coordinate xi in [0, 1].
  std::pair<int, double> locate(double s) const;
  /// The node nearest to s.
  int node_of(double s) const;
  /// K (with the foundations and support springs), M and the constrained
  /// unknowns; then assemble_loads.
  void assemble_operators();
  /// S (values at the stations) and P (the load operator).
  void assemble_loads();
  /// Solve A x = b with the constrained rows and columns removed.
  Eigen::VectorXd solve_constrained(const Eigen::SparseMatrix<double> &A,
                                    const Eigen::VectorXd &b) const;
  /// The LU of the last pattern solved (its ordering kept while the
  /// pattern, compared index by index, stays the same).
  mutable std::unique_ptr<Eigen::SparseLU<Eigen::SparseMatrix<double>>> _lu;
  mutable std::vector<int> _lu_outer, _lu_inner;
};

/// @brief The exact mid-span deflection of a simply supported beam with a
/// uniform viscous foundation c [N s/m^2] under a uniform load q [N/m]
/// switched on at t = 0 from rest: EI w'''' + c w_t = q, the sine series
/// w = sum over odd n of 4 q/(n pi EI k_n^4) (1 - exp(-EI k_n^4 t / c))
/// sin(k_n s), k_n = n pi / L (the linear oracle).
double simply_supported_dashpot_deflection(double L, double EI, double c,
                                           double q, double s, double t,
                                           int terms = 2001);

} // namespace liquepipe::beam
