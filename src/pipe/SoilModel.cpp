#include "pipe/SoilModel.h"

#include "format/CsvTable.h"
#include "format/Results.h"
#include "format/StateArchive.h"
#include "pipe/ColumnSoil.h"
#include "pipe/PlaneSoil.h"

#include <cstdlib>
#include <fstream>
#include <stdexcept>

#include <fmt/format.h>

namespace liquepipe
{

std::unique_ptr<SoilModel> make_soil_model(const SoilParameters& soil,
                                           const meshing::TankGeometry& tank,
                                           const EnhancedBinghamParameters& rheology,
                                           double start_time)
{
  switch (soil.model)
  {
  case SoilModelKind::none:
    return std::make_unique<NoSoil>(rheology, tank.height);
  case SoilModelKind::column:
    return std::make_unique<ColumnSoil>(soil.consolidation, rheology, tank.height, start_time);
  case SoilModelKind::plane:
    return std::make_unique<PlaneSoil>(soil.consolidation, soil.plane, rheology, tank.height,
                                       tank.half, start_time);
  }
  throw std::invalid_argument("make_soil_model: unknown soil model");
}

void SoilModel::check_checkpoint(const io::StateArchive& archive) const
{
  // Each model's state is under its own keys (ColumnSoil: consolidation.,
  // PlaneSoil: plane.), none has any.
  const std::string written = archive.has("plane.pipe")            ? "plane"
                              : archive.has("consolidation.steps") ? "column"
                                                                   : "none";
  if (written != name())
    throw std::runtime_error(fmt::format(
        "checkpoint: written by a run with the re-consolidation model \"{}\", this scene has "
        "\"{}\" (consolidation.enabled, consolidation.model): restart with the run's own "
        "scene",
        written, name()));
}

std::unique_ptr<io::CsvTable> SoilOutputs::table(const std::string& name,
                                                 std::vector<std::string> columns) const
{
  auto table = std::make_unique<io::CsvTable>(comm, results->staged(name), std::move(columns));
  int rank;
  MPI_Comm_rank(comm, &rank);
  if (restart_time and rank == 0)
  {
    std::ifstream in(results->dir() / name);
    std::string line;
    std::getline(in, line); // header
    while (std::getline(in, line))
      if (std::strtod(line.c_str(), nullptr) <= *restart_time * (1 + 1e-10))
        table->write_line(line);
  }
  return table;
}

} // namespace liquepipe
