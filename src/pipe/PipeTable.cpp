#include "pipe/PipeTable.h"

#include <utility>

namespace liquepipe
{

const std::vector<std::string>& pipe_table_columns()
{
  static const std::vector<std::string> columns
      = {"t", "w_x", "w_y", "v_x", "v_y", "F_fluid_x", "F_fluid_y", "F_struct_x",
         "F_struct_y", "p_eff_pipe", "tau_y_pipe", "eta_pipe", "newton_iterations",
         "dt", "coupling_iterations", "rejected", "remeshed", "mesh_quality",
         "error_estimate", "arrested", "wall_time", "F_drag", "remesh_reason",
         "remesh_jump", "u_e_pipe_top", "mesh", "travel", "u_e_pipe_invert",
         "u_e_pipe_springline_left", "u_e_pipe_springline_right"};
  return columns;
}

const std::vector<std::string>& pipe_curve_columns()
{
  static const std::vector<std::string> columns
      = {"w_x", "w_y", "v_x", "v_y", "F_fluid_x", "F_fluid_y", "F_struct_x", "F_struct_y",
         "F_drag", "p_eff_pipe", "tau_y_pipe", "eta_pipe", "u_e_pipe_top", "travel",
         "u_e_pipe_invert", "u_e_pipe_springline_left", "u_e_pipe_springline_right"};
  return columns;
}

std::string pipe_column_unit(const std::string& q)
{
  if (q == "w_x" or q == "w_y" or q == "travel" or q == "error_estimate")
    return "m";
  if (q == "v_x" or q == "v_y")
    return "m/s";
  if (q.rfind("F_", 0) == 0)
    return "N/m";
  if (q == "eta_pipe")
    return "Pa s";
  if (q == "t" or q == "dt" or q == "wall_time")
    return "s";
  if (q == "p_eff_pipe" or q == "tau_y_pipe" or q.rfind("u_e_pipe", 0) == 0)
    return "Pa";
  return "";
}

io::CsvTable::Row pipe_table_row(const io::CsvTable& table, const StepRecord& r)
{
  const std::pair<const char*, double> cells[]
      = {{"t", r.t}, {"w_x", r.w[0]}, {"w_y", r.w[1]}, {"v_x", r.v[0]}, {"v_y", r.v[1]},
         {"F_fluid_x", r.F_fluid[0]}, {"F_fluid_y", r.F_fluid[1]}, {"F_struct_x", r.F_struct[0]},
         {"F_struct_y", r.F_struct[1]}, {"p_eff_pipe", r.p_eff_pipe}, {"tau_y_pipe", r.tau_y_pipe},
         {"eta_pipe", r.eta_pipe}, {"newton_iterations", double(r.newton_iterations)},
         {"dt", r.dt}, {"coupling_iterations", double(r.coupling_iterations)},
         {"rejected", double(r.rejected)}, {"remeshed", double(r.remeshed)},
         {"mesh_quality", r.mesh_quality}, {"error_estimate", r.error_estimate},
         {"arrested", double(r.arrested)}, {"wall_time", r.wall_time}, {"F_drag", r.F_drag},
         {"remesh_reason", double(int(r.remesh_reason))}, {"remesh_jump", r.remesh_jump},
         {"u_e_pipe_top", r.u_e_pipe_top}, {"mesh", double(r.mesh)}, {"travel", r.travel},
         {"u_e_pipe_invert", r.u_e_pipe_invert},
         {"u_e_pipe_springline_left", r.u_e_pipe_springline[0]},
         {"u_e_pipe_springline_right", r.u_e_pipe_springline[1]}};
  io::CsvTable::Row row = table.row();
  for (const auto& [column, value] : cells)
    row.set(column, value);
  return row;
}

} // namespace liquepipe
