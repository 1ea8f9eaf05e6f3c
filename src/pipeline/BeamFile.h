// liquepipe — the pipeline's beam in ParaView: beam.xdmf, a line mesh along
// the pipe axis with the uplift, bending moment, curvature and wall strain at
// every output time.
#pragma once

#include "beam/Beam.h"

#include <filesystem>
#include <memory>

#include <mpi.h>

namespace dolfinx::fem
{
template <typename T>
class Function;
}
namespace dolfinx::io
{
class XDMFFile;
}

namespace liquepipe::pipeline
{

/// @brief beam.xdmf: the beam's FE nodes as a line mesh at (s, 0) [m], P1
/// fields w [m], moment [N m], curvature [1/m], strain [-] and the vector
/// `deflection` = (0, w) (ParaView: Warp By Vector shows the bent pipe).
/// Written by rank 0 of `comm` alone (the beam is the same on every rank);
/// close() merges the grids into one per output time. Collective.
class BeamFile
{
public:
  BeamFile(MPI_Comm comm, const std::filesystem::path& file, const beam::Beam& beam);
  ~BeamFile();
  /// @brief The beam's state at time t [s].
  void write(const beam::Beam& beam, double t);
  /// @brief Close and merge (io::merge_xdmf_time_series). Collective.
  void close();

private:
  MPI_Comm _comm;
  std::filesystem::path _path;
  bool _writer = false; ///< rank 0
  std::unique_ptr<dolfinx::io::XDMFFile> _file;
  std::shared_ptr<dolfinx::fem::Function<double>> _w, _moment, _curvature, _strain, _deflection;
};

} // namespace liquepipe::pipeline
