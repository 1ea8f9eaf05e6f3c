#include "flow/StrainPoints.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <numeric>

#include <Eigen/Dense>

#include <dolfinx/common/IndexMap.h>
#include <dolfinx/fem/DofMap.h>
#include <dolfinx/fem/utils.h>
#include <dolfinx/fem/Expression.h>
#include <dolfinx/fem/Function.h>
#include <dolfinx/fem/FunctionSpace.h>
#include <dolfinx/la/Vector.h>
#include <dolfinx/mesh/Mesh.h>
#include <dolfinx/mesh/MeshTags.h>
#include <xtensor/xtensor.hpp>

namespace liquepipe
{

StrainPoints::StrainPoints(const dolfinx::mesh::Mesh& mesh) : _mesh(mesh)
{
  const int tdim = mesh.topology().dim();
  assert(tdim == 2 or tdim == 3);
  _n = tdim + 1;
  auto map = mesh.topology().index_map(tdim);
  _num_owned = map->size_local();
  _cells.resize(map->size_local() + map->num_ghosts());
  std::iota(_cells.begin(), _cells.end(), 0);
  // Vertex values of the linear function through the values at the points
  // X_q: f(v_j) = sum_q l_q(v_j) f_q, l_q the Lagrange basis on the points
  // (from the Vandermonde matrix [1 X]); basix's default degree-2 rule
  // (Xiao-Gimbutas), as the forms' quadrature_degree 2.
  const double a = (5 + 3 * std::sqrt(5.0)) / 20, b = (5 - std::sqrt(5.0)) / 20;
  const std::vector<std::vector<double>> X
      = tdim == 2 ? std::vector<std::vector<double>>{{1.0 / 6, 1.0 / 6},
                                                     {1.0 / 6, 2.0 / 3},
                                                     {2.0 / 3, 1.0 / 6}}
                  : std::vector<std::vector<double>>{{a, b, b}, {b, a, b}, {b, b, a}, {b, b, b}};
  Eigen::MatrixXd A(_n, _n);
  for (int q = 0; q < _n; ++q)
  {
    A(q, 0) = 1.0;
    for (int k = 0; k < tdim; ++k)
      A(q, k + 1) = X[q][k];
  }
  // The points are fixed: A is well conditioned. (Fixed-size inverses, as
  // the triangle's has always been computed: results stay bitwise.)
  const Eigen::MatrixXd inv = tdim == 2 ? Eigen::MatrixXd(Eigen::Matrix3d(A).inverse())
                                        : Eigen::MatrixXd(Eigen::Matrix4d(A).inverse());
  // DG1 nodes: the reference vertices 0, e_1, .., e_tdim.
  _to_vertex.assign(_n * _n, 0.0);
  for (int j = 0; j < _n; ++j)
    for (int q = 0; q < _n; ++q)
      _to_vertex[_n * j + q] = inv(0, q) + (j > 0 ? inv(j, q) : 0.0);
}

std::vector<double> StrainPoints::at_points(const dolfinx::fem::Expression<double>& e) const
{
  const std::size_t cols = _n * e.value_size();
  xt::xtensor<double, 2> values({_cells.size(), cols});
  e.eval(std::span<const std::int32_t>(_cells), values);
  return std::vector<double>(values.begin(), values.end());
}

void StrainPoints::to_dg1(const std::vector<double>& a, int k,
                          dolfinx::fem::Function<double>& f) const
{
  std::span<double> x = f.x()->mutable_array();
  auto dofs = f.function_space()->dofmap();
  for (std::int32_t c = 0; c < num_cells(); ++c)
  {
    auto nodes = dofs->cell_dofs(c);
    for (int j = 0; j < _n; ++j)
      for (int i = 0; i < k; ++i)
      {
        double v = 0;
        for (int q = 0; q < _n; ++q)
          v += _to_vertex[_n * j + q] * a[_n * k * c + k * q + i];
        x[k * nodes[j] + i] = v;
      }
  }
}

std::vector<std::int32_t>
StrainPoints::cells_on(const dolfinx::mesh::MeshTags<std::int32_t>& facets, int tag) const
{
  auto& topology = const_cast<dolfinx::mesh::Mesh&>(_mesh).topology_mutable();
  const int tdim = topology.dim();
  topology.create_connectivity(tdim - 1, tdim);
  auto f_to_c = topology.connectivity(tdim - 1, tdim);
  std::vector<std::int32_t> cells;
  for (auto f : facets.find(tag))
    for (auto c : f_to_c->links(f))
      cells.push_back(c);
  std::sort(cells.begin(), cells.end());
  cells.erase(std::unique(cells.begin(), cells.end()), cells.end());
  return cells;
}

} // namespace liquepipe
