// liquepipe — a laterally uniform soil column as a 2D mesh: one column of
// quadrilaterals whose rows are a 1D mesh's nodes (the plane consolidation
// of a uniform layer, cell for cell the column model's).
#pragma once

#include "meshing/PipeMeshes.h"

#include <vector>

#include <mpi.h>

namespace liquepipe::meshing
{

/// @brief [0, width] x [0, H] in one column of quadrilaterals (no pipe), the
/// rows at y = H - depths[i]; tags bottom, side_wall (both sides) and
/// free_surface (BoundaryTag). Collective.
/// @param[in] depths the row depths below the surface, 0 .. H ascending [m]
/// @pre depths.size() >= 2, depths.front() == 0
Domain build_column_strip(MPI_Comm comm, double width, const std::vector<double>& depths);

} // namespace liquepipe::meshing
