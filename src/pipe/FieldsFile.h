// liquepipe — fields.xdmf of a coupled run (or of a pipeline's section): the
// flow, rheology and pore-pressure fields on the moving mesh at output times.
#pragma once

#include "pipe/PipeSoilInteraction.h"

#include <filesystem>
#include <memory>
#include <string>

#include <mpi.h>

namespace dolfinx::io
{
class XDMFFile;
}

namespace liquepipe
{

/// @brief The XDMF file of a coupled run: per output time the velocity,
/// pressure, cell fields (shear rate, effective viscosity, yielded), eta,
/// tau_y, p' and, with the plane re-consolidation, u_e (P2, as the
/// geometry). A moving or regenerated mesh gets a new mesh grid per output
/// time, each function attached to it (ParaView plays it with the right
/// geometry at every time); a mesh that has not changed since the last
/// output is written once. Close it, then io::merge_xdmf_time_series.
class FieldsFile
{
public:
  /// @param[in] meshes mesh grids an earlier part of the run wrote (a
  /// restart continues their numbering)
  FieldsFile(MPI_Comm comm, const std::filesystem::path& file, int meshes = 0);
  ~FieldsFile();
  /// @brief The fields of `sim` at time t [s]. Collective.
  void write(PipeSoilInteraction& sim, double t);
  /// Mesh grids written so far (with the earlier ones).
  int meshes() const { return _meshes; }
  void close();

private:
  std::unique_ptr<dolfinx::io::XDMFFile> _file;
  std::string _mesh_name;
  int _meshes = 0;
};

} // namespace liquepipe
