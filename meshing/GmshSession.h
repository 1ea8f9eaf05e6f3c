// liquepipe — one gmsh session at a time, shared by the mesh builders.
#pragma once

#include <string>

#include <gmsh.h>

namespace liquepipe::meshing
{
/// RAII gmsh session: gmsh keeps global state, so it is opened and closed
/// around every mesh build (gmsh 4.8 has no isInitialized to share one).
class GmshSession
{
public:
  explicit GmshSession(const std::string& model_name)
  {
    // Do not read the user's gmshrc: meshes must not depend on it.
    gmsh::initialize(0, nullptr, false);
    // initialize() switches terminal output on; the library must be silent.
    gmsh::option::setNumber("General.Terminal", 0);
    // One thread and gmsh's fixed random seed, whatever the defaults of the
    // installed build: the same size field gives the same mesh every time.
    gmsh::option::setNumber("General.NumThreads", 1);
    gmsh::option::setNumber("Mesh.MaxNumThreads2D", 1);
    gmsh::option::setNumber("Mesh.MaxNumThreads3D", 1);
    gmsh::option::setNumber("Mesh.RandomSeed", 1);
    // Keep gmsh messages so that a failure can be reported with its cause.
    gmsh::logger::start();
    gmsh::model::add(model_name);
  }
  GmshSession(const GmshSession&) = delete;
  GmshSession& operator=(const GmshSession&) = delete;
  ~GmshSession()
  {
    try
    {
      gmsh::logger::stop();
      gmsh::finalize();
    }
    catch (...)
    {
      // A destructor must not throw; gmsh state is discarded anyway.
    }
  }
};

} // namespace liquepipe::meshing
