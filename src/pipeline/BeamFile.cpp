#include "pipeline/BeamFile.h"

#include "format/XdmfTimeSeries.h"

#include <algorithm>
#include <cmath>

#include <basix/finite-element.h>
#include <dolfinx/fem/CoordinateElement.h>
#include <dolfinx/fem/Function.h>
#include <dolfinx/fem/FunctionSpace.h>
#include <dolfinx/fem/utils.h>
#include <dolfinx/graph/AdjacencyList.h>
#include <dolfinx/io/XDMFFile.h>
#include <dolfinx/mesh/Mesh.h>

namespace liquepipe::pipeline
{

BeamFile::BeamFile(MPI_Comm comm, const std::filesystem::path& file, const beam::Beam& beam)
    : _comm(comm), _path(file)
{
  int rank;
  MPI_Comm_rank(comm, &rank);
  _writer = rank == 0;
  if (!_writer)
    return;
  const std::vector<double>& s = beam.nodes();
  const std::size_t n = s.size();
  std::vector<double> x(2 * n, 0.0);
  for (std::size_t i = 0; i < n; ++i)
    x[2 * i] = s[i];
  std::vector<std::int64_t> cells;
  std::vector<std::int32_t> offsets = {0};
  for (std::size_t i = 0; i + 1 < n; ++i)
  {
    cells.push_back(std::int64_t(i));
    cells.push_back(std::int64_t(i + 1));
    offsets.push_back(std::int32_t(cells.size()));
  }
  const dolfinx::graph::AdjacencyList<std::int64_t> topology(std::move(cells),
                                                             std::move(offsets));
  auto mesh = std::make_shared<dolfinx::mesh::Mesh>(dolfinx::mesh::create_mesh(
      MPI_COMM_SELF, topology,
      dolfinx::fem::CoordinateElement(dolfinx::mesh::CellType::interval, 1), x, {n, 2},
      dolfinx::mesh::GhostMode::none));
  mesh->name = "beam";
  const basix::FiniteElement p1
      = basix::create_element(basix::element::family::P, basix::cell::type::interval, 1,
                              basix::element::lagrange_variant::gll_warped, false);
  auto V = std::make_shared<dolfinx::fem::FunctionSpace>(
      dolfinx::fem::create_functionspace(mesh, p1, 1));
  auto V2 = std::make_shared<dolfinx::fem::FunctionSpace>(
      dolfinx::fem::create_functionspace(mesh, p1, 2));
  auto make = [](std::shared_ptr<dolfinx::fem::FunctionSpace> space, const char* name)
  {
    auto f = std::make_shared<dolfinx::fem::Function<double>>(space);
    f->name = name;
    return f;
  };
  _w = make(V, "w");
  _moment = make(V, "moment");
  _curvature = make(V, "curvature");
  _strain = make(V, "strain");
  _deflection = make(V2, "deflection");
  _file = std::make_unique<dolfinx::io::XDMFFile>(MPI_COMM_SELF, file, "w");
  _file->write_mesh(*mesh);
}

BeamFile::~BeamFile() = default;

void BeamFile::write(const beam::Beam& beam, double t)
{
  if (!_writer)
    return;
  // Each P1 function from the beam's profile at its dofs' points (the
  // beam's nodes: exact there).
  auto fill = [&](dolfinx::fem::Function<double>& f, int which, int bs)
  {
    f.interpolate(
        [&](const xt::xtensor<double, 2>& X) -> xt::xarray<double>
        {
          const std::size_t m = X.shape(1);
          std::vector<double> s(m);
          for (std::size_t k = 0; k < m; ++k)
            s[k] = X(0, k);
          const auto p = beam.profile(s);
          const std::vector<double>& v = which == 0   ? p.displacement
                                         : which == 1 ? p.moment
                                         : which == 2 ? p.curvature
                                                      : p.strain;
          if (bs == 1)
          {
            xt::xarray<double> r = xt::zeros<double>({m});
            for (std::size_t k = 0; k < m; ++k)
              r(k) = v[k];
            return r;
          }
          xt::xarray<double> r = xt::zeros<double>({std::size_t(2), m});
          for (std::size_t k = 0; k < m; ++k)
            r(1, k) = v[k];
          return r;
        });
  };
  fill(*_w, 0, 1);
  fill(*_moment, 1, 1);
  fill(*_curvature, 2, 1);
  fill(*_strain, 3, 1);
  fill(*_deflection, 0, 2);
  const std::string xpath = "/Xdmf/Domain/Grid[@Name='beam']";
  for (auto& f : {_w, _moment, _curvature, _strain, _deflection})
    _file->write_function(*f, t, xpath);
}

void BeamFile::close()
{
  if (_writer and _file)
  {
    _file->close();
    _file.reset();
    io::merge_xdmf_time_series(MPI_COMM_SELF, _path);
  }
  MPI_Barrier(_comm);
}

} // namespace liquepipe::pipeline
