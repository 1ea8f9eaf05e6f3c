#include "pipe/FieldsFile.h"

#include <dolfinx/fem/Function.h>
#include <dolfinx/io/XDMFFile.h>
#include <dolfinx/mesh/Mesh.h>

namespace liquepipe
{

FieldsFile::FieldsFile(MPI_Comm comm, const std::filesystem::path& file, int meshes)
    : _file(std::make_unique<dolfinx::io::XDMFFile>(comm, file, "w")), _meshes(meshes)
{
}

FieldsFile::~FieldsFile() = default;

void FieldsFile::write(PipeSoilInteraction& sim, double t)
{
  sim.prepare_output();
  auto mesh = sim.flow().mesh();
  if (sim.mesh_changed() or _mesh_name.empty())
  {
    _mesh_name = "mesh_" + std::to_string(_meshes++);
    mesh->name = _mesh_name;
    _file->write_mesh(*mesh);
  }
  const std::string xpath = "/Xdmf/Domain/Grid[@Name='" + _mesh_name + "']";
  const auto fields = sim.flow().output_fields();
  for (auto& f : fields)
    _file->write_function(*f, t, xpath);
  dolfinx::fem::Function<double> p(fields[1]->function_space()); // P2, as the geometry
  p.interpolate(*sim.p_eff_field());
  p.name = "p_eff";
  _file->write_function(p, t, xpath);
  // The plane re-consolidation's fields (P1 on the vertices), as P2 too.
  if (auto* plane = sim.plane_consolidation())
    for (auto& f : plane->solver().output_fields())
    {
      if (f->name == "p_eff")
        continue;
      dolfinx::fem::Function<double> g(fields[1]->function_space());
      g.interpolate(*f);
      g.name = f->name == "u" ? "u_e" : f->name;
      _file->write_function(g, t, xpath);
    }
}

void FieldsFile::close()
{
  if (_file)
    _file->close();
}

} // namespace liquepipe
