#include "flow/Verification.h"

#include <cmath>
#include <limits>
#include <optional>
#include <stdexcept>

#include <fmt/format.h>
#include <mpi.h>
#include <dolfinx/mesh/Mesh.h>

namespace liquepipe
{

ErrorEstimate estimate_error(const MeshValue& own, const MeshValue& finer,
                             const std::optional<MeshValue>& coarser, double assumed_rate,
                             double sharper, double sharpening)
{
  ErrorEstimate e;
  const double N0 = own.unknowns, N1 = finer.unknowns;
  const double d_fine = own.value - finer.value;
  double q = assumed_rate;
  if (coarser and coarser->unknowns < N0 and N0 < N1)
  {
    const double Nc = coarser->unknowns;
    const double d_coarse = coarser->value - own.value;
    // The ratio of the differences is monotone in q.
    auto ratio = [&](double r)
    { return (std::pow(Nc, -r) - std::pow(N0, -r)) / (std::pow(N0, -r) - std::pow(N1, -r)); };
    const double target = d_coarse / d_fine;
    double lo = 0.1, hi = 4.0;
    if (d_coarse * d_fine > 0 and target > ratio(lo) and target < ratio(hi))
    {
      for (int it = 0; it < 80; ++it)
      {
        const double mid = 0.5 * (lo + hi);
        (ratio(mid) < target ? lo : hi) = mid;
      }
      q = 0.5 * (lo + hi);
      e.rate_observed = true;
    }
  }
  e.rate = q;
  e.mesh_error = d_fine * std::pow(N0, -q) / (std::pow(N0, -q) - std::pow(N1, -q));
  e.regularization_error = (own.value - sharper) / (1 - 1 / sharpening);
  e.error = e.mesh_error + e.regularization_error;
  return e;
}

namespace
{
/// The other two meshes of a verification: the coarser and the finer.
std::array<MeshValue, 2> other_meshes(FlowSolver& flow, const meshing::Domain& domain,
                                      const MeshBuilder& build, const SequencedSolve& seq,
                                      const MeshSequenceParameters& sequence,
                                      const FlowParameters& parameters, const CaseSetup& setup,
                                      const std::function<double(const std::array<double, 2>&)>& force,
                                      const std::function<void(const std::string&)>& log)
{
  const bool adaptive = sequence.adapt_cycles > 0;
  const bool exact = flow.exact_yield();
  std::array<MeshValue, 2> out;
  for (int i = 0; i < 2; ++i)
  {
    if (adaptive and i == 0)
    {
      // The level before the final one; with exact yield its (regularised)
      // force is not this method's: no coarser mesh (unknowns 0), and the
      // rate is assumed.
      const MeshLevel& before = seq.levels.at(seq.levels.size() - 2);
      out[0] = exact ? MeshValue{std::numeric_limits<double>::quiet_NaN(), 0.0}
                     : MeshValue{force(before.reaction), double(before.unknowns)};
      continue;
    }
    meshing::Domain d;
    if (adaptive)
    {
      // The exact-yield methods have no indicator: the regularised solver
      // of the sequence's final mesh finds the finer mesh, as it found the
      // sequence's.
      FlowSolver& indicator = exact and seq.flow ? *seq.flow : flow;
      std::vector<double> eta = indicator.cell_error_indicator();
      std::int64_t cells = std::int64_t(eta.size());
      MPI_Allreduce(MPI_IN_PLACE, &cells, 1, MPI_INT64_T, MPI_SUM, domain.mesh->comm());
      SizeMap map = size_map(*domain.mesh, eta, 2 * cells, domain.pipe_centre,
                             domain.pipe_radius, sequence.sizes);
      d = build(1.0, &map);
    }
    else
      d = build(i == 0 ? std::sqrt(2.0) : 1 / std::sqrt(2.0), nullptr);
    std::unique_ptr<FlowSolver> solver;
    const MeshLevel level = solve_on(d, flow, parameters, setup, solver);
    out[i] = {force(level.reaction), double(level.unknowns)};
    if (!level.stats.converged)
      throw std::runtime_error("drag --verify: the solve on the "
                               + std::string(i == 0 ? "coarser" : "finer")
                               + " mesh did not converge: " + level.stats.message);
    log(fmt::format("verify: {} mesh, {} unknowns: F_drag = {:.6g} N/m ({} {} "
                    "iterations, {:.2f} s)",
                    i == 0 ? "coarser" : "finer", level.unknowns, out[i].value,
                    level.stats.newton_iterations, flow.iteration_name(), level.stats.seconds));
  }
  return out;
}
} // namespace

ForceVerification verify_force(FlowSolver& flow, const meshing::Domain& domain,
                               const MeshBuilder& build, const SequencedSolve& seq,
                               const MeshSequenceParameters& sequence,
                               const FlowParameters& parameters, const CaseSetup& setup,
                               double regularization,
                               const std::function<double(const std::array<double, 2>&)>& force,
                               const std::function<void(const std::string&)>& log)
{
  ForceVerification v;
  const MeshValue own{force(flow.pipe_force().reaction), double(flow.num_dofs())};
  const auto meshes = other_meshes(flow, domain, build, seq, sequence, parameters, setup, force, log);
  v.coarser = meshes[0];
  v.finer = meshes[1];
  const double assumed = sequence.adapt_cycles > 0 ? 1.7 : 0.65;
  const std::optional<MeshValue> coarser
      = v.coarser.unknowns > 0 ? std::optional<MeshValue>(v.coarser) : std::nullopt;
  if (flow.exact_yield())
  {
    // No regularisation to sharpen: the estimate is the mesh's alone.
    v.sharper_regularization = std::numeric_limits<double>::quiet_NaN();
    v.F_sharper = own.value;
    v.estimate = estimate_error(own, v.finer, coarser, assumed, own.value, verify_sharpening);
    return v;
  }
  // Sharper regularisation on this mesh, warm, then back.
  v.sharper_regularization = parameters.newton.regularization == Regularization::papanastasiou
                                 ? verify_sharpening * regularization
                                 : regularization / verify_sharpening;
  flow.checkpoint();
  flow.set_regularization_parameter(v.sharper_regularization);
  const FlowSolveStats st = flow.solve();
  if (!st.converged)
    throw std::runtime_error("drag --verify: the solve with the sharper regularisation did "
                             "not converge: " + st.message);
  v.F_sharper = force(flow.pipe_force().reaction);
  log(fmt::format("verify: regularisation {:.4g}: F_drag = {:.6g} N/m ({} Newton iterations, "
                  "{:.2f} s)",
                  v.sharper_regularization, v.F_sharper, st.newton_iterations, st.seconds));
  flow.restore_checkpoint();
  flow.set_regularization_parameter(regularization);
  v.estimate = estimate_error(own, v.finer, coarser, assumed, v.F_sharper, verify_sharpening);
  return v;
}

} // namespace liquepipe
