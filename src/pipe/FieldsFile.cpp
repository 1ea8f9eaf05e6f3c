#include "pipe/FieldsFile.h"
#include "common/GeometryNodes.h"
#include "format/XdmfTimeSeries.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <boost/lexical_cast.hpp>
#include <dolfinx/common/IndexMap.h>
#include <dolfinx/common/MPI.h>
#include <dolfinx/fem/DofMap.h>
#include <dolfinx/fem/FiniteElement.h>
#include <dolfinx/fem/Function.h>
#include <dolfinx/fem/FunctionSpace.h>
#include <dolfinx/io/HDF5Interface.h>
#include <dolfinx/io/XDMFFile.h>
#include <dolfinx/io/xdmf_utils.h>
#include <dolfinx/mesh/Mesh.h>
#include <pugixml.hpp>

namespace liquepipe
{

FieldsFile::FieldsFile(MPI_Comm comm, const std::filesystem::path& file, int meshes)
    : _comm(comm), _xdmf(file),
      _file(std::make_unique<dolfinx::io::XDMFFile>(comm, file, "w")), _meshes(meshes),
      _nodal(std::make_unique<pugi::xml_document>())
{
  _nodal->append_child("Nodal");
}

FieldsFile::~FieldsFile() = default;

const std::vector<std::int32_t>& FieldsFile::dof_of_node(const dolfinx::fem::FunctionSpace& V)
{
  for (const NodeMap& m : _node_maps)
    if (m.dofmap == V.dofmap())
      return m.dofs;
  NodeMap m{V.dofmap(), {}};
  const dolfinx::mesh::Mesh& mesh = *V.mesh();
  const std::int32_t n_owned = mesh.geometry().index_map()->size_local();
  // The P2 space and the P2 coordinate map share each cell's local node
  // layout; checked by coordinates (a different element or ordering fails).
  const GeometryNodeDofs at_nodes = dofs_at_geometry_nodes(V);
  double extent = 0;
  for (double x : mesh.geometry().x())
    extent = std::max(extent, std::abs(x));
  const bool same = V.element()->value_shape().size() <= 1 and V.element()->value_size() <= 2
                    and !at_nodes.dofs.empty()
                    and at_nodes.mismatch <= 1e-12 * std::max(extent, 1.0);
  int ok = same, all = 0;
  MPI_Allreduce(&ok, &all, 1, MPI_INT, MPI_MIN, _comm);
  if (all)
    m.dofs.assign(at_nodes.dofs.begin(), at_nodes.dofs.begin() + n_owned);
  _node_maps.push_back(std::move(m));
  return _node_maps.back().dofs;
}

bool FieldsFile::write_nodal(const dolfinx::fem::Function<double>& f, double t)
{
  if (_no_handle)
    return false;
  const auto V = f.function_space();
  const std::vector<std::int32_t>& dofs = dof_of_node(*V);
  if (dofs.empty())
    return false;
  const dolfinx::mesh::Mesh& mesh = *V->mesh();
  const int bs = V->dofmap()->bs();
  const int rank = V->element()->value_shape().size();
  const int width = rank == 0 ? 1 : 3; // 2D vectors as 3D, as dolfinx writes them
  std::span<const double> x = f.x()->array();
  std::vector<double> values(dofs.size() * width, 0.0);
  for (std::size_t n = 0; n < dofs.size(); ++n)
    for (int j = 0; j < bs; ++j)
      values[n * width + j] = x[dofs[n] * bs + j];

  const bool mpi_io = dolfinx::MPI::size(_comm) > 1;
  if (_h5 < 0)
  {
    // dolfinx's own handle on the HDF5 file, found among the open files (a
    // second H5Fopen of a file open for MPI-IO reads a superblock not yet
    // on disk). Not found (on any rank): dolfinx's write_function instead.
    std::filesystem::path h5 = _xdmf;
    h5.replace_extension(".h5");
    const ssize_t n = H5Fget_obj_count(H5F_OBJ_ALL, H5F_OBJ_FILE);
    std::vector<hid_t> ids(std::max<ssize_t>(n, 0));
    const ssize_t got = n > 0 ? H5Fget_obj_ids(H5F_OBJ_ALL, H5F_OBJ_FILE, n, ids.data()) : 0;
    hid_t found = -1;
    std::error_code ec;
    for (ssize_t i = 0; i < got and found < 0; ++i)
    {
      const ssize_t len = H5Fget_name(ids[i], nullptr, 0);
      std::string name(std::max<ssize_t>(len, 0), '\0');
      if (len > 0 and H5Fget_name(ids[i], name.data(), len + 1) == len
          and std::filesystem::equivalent(name, h5, ec))
        found = ids[i];
    }
    int ok = found >= 0, all = 0;
    MPI_Allreduce(&ok, &all, 1, MPI_INT, MPI_MIN, _comm);
    if (!all)
    {
      _node_maps.clear();
      _no_handle = true;
      return false;
    }
    _h5 = found;
  }
  // dolfinx's dataset names, so the HDF5 file reads as before.
  std::string t_str = boost::lexical_cast<std::string>(t);
  std::replace(t_str.begin(), t_str.end(), '.', '_');
  const std::string dataset = "/Function/" + f.name + "/" + t_str;

  pugi::xml_node root = _nodal->child("Nodal");
  pugi::xml_node grid = root.last_child();
  const std::string time = boost::lexical_cast<std::string>(t);
  if (!grid or _mesh_name != grid.attribute("Mesh").as_string()
      or time != grid.attribute("Time").as_string())
  {
    grid = root.append_child("Grid");
    grid.append_attribute("Mesh") = _mesh_name.c_str();
    grid.append_attribute("Time") = time.c_str();
  }
  pugi::xml_node attribute = grid.append_child("Attribute");
  attribute.append_attribute("Name") = f.name.c_str();
  attribute.append_attribute("AttributeType") = rank == 0 ? "Scalar" : "Vector";
  attribute.append_attribute("Center") = "Node";
  const std::int64_t offset = mesh.geometry().index_map()->local_range()[0];
  dolfinx::io::xdmf_utils::add_data_item(
      attribute, _h5, dataset, values, offset,
      {mesh.geometry().index_map()->size_global(), width}, "", mpi_io);
  return true;
}

void FieldsFile::write(PipeSoilInteraction& sim, double t)
{
  sim.prepare_output();
  auto mesh = sim.flow().mesh();
  if (mesh != _maps_mesh)
  {
    _node_maps.clear(); // a regenerated mesh: its own spaces
    _maps_mesh = mesh;
  }
  if (sim.mesh_changed() or _mesh_name.empty())
  {
    _mesh_name = "mesh_" + std::to_string(_meshes++);
    mesh->name = _mesh_name;
    _file->write_mesh(*mesh);
  }
  const std::string xpath = "/Xdmf/Domain/Grid[@Name='" + _mesh_name + "']";
  auto write = [&](const dolfinx::fem::Function<double>& f)
  {
    if (!write_nodal(f, t))
      _file->write_function(f, t, xpath);
  };
  const auto fields = sim.flow().output_fields();
  for (auto& f : fields)
    write(*f);
  dolfinx::fem::Function<double> p(fields[1]->function_space()); // P2, as the geometry
  p.interpolate(*sim.p_eff_field());
  p.name = "p_eff";
  write(p);
  // The soil model's own fields (the plane model's, P1 on the vertices), as
  // P2 too.
  for (auto& [name, f] : sim.soil().output_fields())
  {
    dolfinx::fem::Function<double> g(fields[1]->function_space());
    g.interpolate(*f);
    g.name = name;
    write(g);
  }
  // The side file after every output: a run stopped hard still has it.
  if (_h5 >= 0)
  {
    dolfinx::io::HDF5Interface::flush_file(_h5);
    if (dolfinx::MPI::rank(_comm) == 0)
    {
      const std::filesystem::path side = io::nodal_side_file(_xdmf);
      const std::filesystem::path tmp = side.string() + ".tmp";
      if (!_nodal->save_file(tmp.c_str(), "  "))
        throw std::runtime_error("cannot write '" + tmp.string() + "'");
      std::filesystem::rename(tmp, side);
    }
  }
}

void FieldsFile::close()
{
  _h5 = -1; // dolfinx's handle: closed with its file
  if (_file)
    _file->close();
}

} // namespace liquepipe
