// An installed liquepipe used as a library: the linear Terzaghi scene as
// shipped (share/liquepipe/demos/consolidation/terzaghi_linear.toml), read by
// the scene module and solved by the consolidation module, against the
// series solution for the average degree of dissipation.
//
// Usage: terzaghi SCENE.toml   (exit 0 if |U - U_exact| <= 0.005 at Tv = 0.2)
#include "reference.h"

#include <consolidation/Reconsolidation1D.h>
#include <scene/ConsolidationScene.h>
#include <scene/Scene.h>

#include <cmath>
#include <cstdio>
#include <dolfinx/common/log.h>
#include <petscsys.h>

int main(int argc, char* argv[])
{
  using namespace liquepipe;
  if (argc != 2)
  {
    std::fprintf(stderr, "usage: terzaghi SCENE.toml\n");
    return 2;
  }
  dolfinx::init_logging(argc, argv); // dolfinx's own log at warnings
  PetscInitialize(&argc, &argv, nullptr, nullptr);
  int status = 1;
  {
    io::Scene scene = io::Scene::from_file(argv[1]);
    const ConsolidationParameters p = io::read_consolidation_parameters(scene);
    Reconsolidation1D solver(MPI_COMM_SELF, p);
    // c_v = k E_oed / gamma_w [m^2/s]; Tv = c_v t / H^2.
    const double cv = p.permeability * p.oedometer_stiffness / p.unit_weight_water;
    const double Tv = 0.2, H = p.layer_thickness;
    solver.advance_to(Tv * H * H / cv);
    const double U = solver.degree_of_dissipation();
    const double exact = reference::terzaghi_triangular_degree(Tv);
    std::printf("installed liquepipe: Terzaghi Tv = %.2f: U = %.5f, exact %.5f (tol 0.005)\n", Tv,
                U, exact);
    status = std::abs(U - exact) <= 0.005 ? 0 : 1;
  }
  PetscFinalize();
  return status;
}
