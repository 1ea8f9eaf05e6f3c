// liquepipe — maps.csv: nodal fields at an output time as table rows.
#pragma once

#include "common/dolfinx_fwd.h"

#include <memory>
#include <string>
#include <vector>

#include <mpi.h>

namespace liquepipe::io
{
class CsvTable;

/// @brief Rows (t, x, y, then the fields in order) of maps.csv at time `t`:
/// the owned nodes of P1 fields sharing one space, gathered on rank 0 (a
/// plane re-consolidation's u_e map, for the plots). Collective.
void write_nodal_map(MPI_Comm comm, CsvTable& table, double t,
                     const std::vector<std::shared_ptr<const dolfinx::fem::Function<double>>>& fields,
                     const std::vector<std::string>& names);

} // namespace liquepipe::io
