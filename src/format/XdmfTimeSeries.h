// liquepipe — one ParaView dataset per output time in dolfinx's XDMF files.
#pragma once

#include <filesystem>

#include <mpi.h>

namespace liquepipe::io
{

/// Output times of an earlier run that a restarted run's file starts with.
struct XdmfEarlierSteps
{
  std::filesystem::path file; ///< the earlier run's fields.xdmf (one grid per time)
  double until = 0;           ///< its grids with Time <= until are kept [s]
  std::string h5_from, h5_to; ///< its HDF5 file name, and the name it has now
};

/// @brief Rewrite an XDMF file written by dolfinx (one temporal collection
/// per function, each grid referring to a mesh grid) into one temporal
/// collection of grids, one per output time, each holding the mesh of that
/// time (topology and geometry, P2 geometry kept) and every function written
/// at that time as an attribute (point data for Lagrange fields, cell data
/// for DG0 ones).
///
/// dolfinx 0.5.2 writes each function as its own grid on its own reference
/// to the mesh, which ParaView shows as one block per field drawn over each
/// other. The HDF5 datasets are not touched: only the XML is rewritten (on
/// rank 0, to a temporary file renamed over the original, so the file is
/// never half-written). A file with no temporal collection is left as it
/// is; a file that cannot be rewritten is left as dolfinx wrote it, with a
/// warning (results are never lost to this step). Collective.
/// @param[in] comm The communicator the file was written on
/// @param[in] xdmf The closed XDMF file
/// @param[in] earlier if given, the grids of an earlier run (restart) come
/// first, their HDF5 references renamed
/// @return The number of time grids written, -1 on failure (on every rank)
/// The side file beside `xdmf` with XDMF attributes of fields written
/// outside dolfinx (pipe/FieldsFile: the P2 fields as nodal values);
/// merge_xdmf_time_series folds it into the time grids and removes it.
std::filesystem::path nodal_side_file(const std::filesystem::path& xdmf);

int merge_xdmf_time_series(MPI_Comm comm, const std::filesystem::path& xdmf,
                           const XdmfEarlierSteps* earlier = nullptr);

} // namespace liquepipe::io
