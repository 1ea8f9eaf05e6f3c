#include "format/NodalMap.h"

#include "format/CsvTable.h"

#include <cassert>

#include <dolfinx/common/IndexMap.h>
#include <dolfinx/fem/Function.h>
#include <dolfinx/fem/FunctionSpace.h>

namespace liquepipe::io
{

void write_nodal_map(MPI_Comm comm, CsvTable& table, double t,
                     const std::vector<std::shared_ptr<const dolfinx::fem::Function<double>>>& fields,
                     const std::vector<std::string>& names)
{
  assert(fields.size() == names.size() and !fields.empty());
  auto V = fields[0]->function_space();
  const std::int32_t n = V->dofmap()->index_map->size_local();
  const std::vector<double> X = V->tabulate_dof_coordinates(false);
  const std::size_t width = 2 + fields.size();
  std::vector<double> mine;
  for (std::int32_t i = 0; i < n; ++i)
  {
    mine.insert(mine.end(), {X[3 * i], X[3 * i + 1]});
    for (auto& f : fields)
      mine.push_back(f->x()->array()[i]);
  }
  int nranks, count = int(mine.size());
  MPI_Comm_size(comm, &nranks);
  std::vector<int> counts(nranks), displs(nranks, 0);
  MPI_Gather(&count, 1, MPI_INT, counts.data(), 1, MPI_INT, 0, comm);
  for (int r = 1; r < nranks; ++r)
    displs[r] = displs[r - 1] + counts[r - 1];
  std::vector<double> all(displs.back() + counts.back());
  MPI_Gatherv(mine.data(), count, MPI_DOUBLE, all.data(), counts.data(), displs.data(),
              MPI_DOUBLE, 0, comm);
  for (std::size_t i = 0; i + width - 1 < all.size(); i += width)
  {
    auto row = table.row().set("t", t).set("x", all[i]).set("y", all[i + 1]);
    for (std::size_t k = 0; k < names.size(); ++k)
      row.set(names[k], all[i + 2 + k]);
    table.write(row);
  }
}

} // namespace liquepipe::io
