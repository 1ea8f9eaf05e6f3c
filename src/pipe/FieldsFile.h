// liquepipe — fields.xdmf of a coupled run (or of a pipeline's section): the
// flow, rheology and pore-pressure fields on the moving mesh at output times.
#pragma once

#include "pipe/PipeSoilInteraction.h"

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <hdf5.h>
#include <mpi.h>

namespace dolfinx::io
{
class XDMFFile;
}
namespace dolfinx::fem
{
class DofMap;
}
namespace dolfinx::mesh
{
class Mesh;
}
namespace pugi
{
class xml_document;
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
///
/// The P2 fields are written as their nodal values (a P2 function's dofs
/// are its values at the nodes of the P2 geometry) into the same HDF5 file,
/// their XDMF attributes into a side file (`fields.xdmf.nodal`) that
/// io::merge_xdmf_time_series folds into the time grids: dolfinx 0.5.2's
/// `write_function` evaluates each field at every node by a non-affine
/// pull-back (a sizable share of a run, README.md, "Commands"). The mesh and the cell
/// fields are dolfinx's.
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
  /// Write f's nodal values at time t on the current mesh grid; false (and
  /// nothing written) if f is not a P2 field of the geometry's node layout.
  bool write_nodal(const dolfinx::fem::Function<double>& f, double t);
  /// Per function space of the mesh: the dof at each geometry node (owned
  /// nodes), empty if the layouts differ (checked by coordinates).
  const std::vector<std::int32_t>& dof_of_node(const dolfinx::fem::FunctionSpace& V);

  MPI_Comm _comm;
  std::filesystem::path _xdmf;
  std::unique_ptr<dolfinx::io::XDMFFile> _file;
  std::string _mesh_name;
  int _meshes = 0;
  hid_t _h5 = -1;          // dolfinx's handle on the HDF5 file of _file
  bool _no_handle = false; // not found: every field through dolfinx
  std::unique_ptr<pugi::xml_document> _nodal; // the side file's content
  struct NodeMap
  {
    std::shared_ptr<const dolfinx::fem::DofMap> dofmap;
    std::vector<std::int32_t> dofs;
  };
  std::vector<NodeMap> _node_maps;
  std::shared_ptr<const dolfinx::mesh::Mesh> _maps_mesh; // the mesh of _node_maps
};

} // namespace liquepipe
