cmake_minimum_required(VERSION 3.16)
project(liquepipe LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# Test builds. LIQUEPIPE_SANITIZE: a comma list of -fsanitize= checks (e.g.
# address,undefined), and the CTest label `sanitize` with a reduced scene of
# every command (README, "Sanitizer build"). LIQUEPIPE_PERTURB: every linear
# solve's result perturbed by 1e-13 relative from a random source, so two
# runs differ; the repro.* tests must fail against such a build.
set(LIQUEPIPE_SANITIZE "" CACHE STRING "sanitizers to build with (e.g. address,undefined)")
option(LIQUEPIPE_PERTURB "perturb every linear solve randomly (to test the repro tests)" OFF)
if(LIQUEPIPE_SANITIZE)
  add_compile_options(-fsanitize=${LIQUEPIPE_SANITIZE} -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=${LIQUEPIPE_SANITIZE})
endif()
if(LIQUEPIPE_PERTURB)
  add_compile_definitions(LIQUEPIPE_PERTURB)
endif()

find_package(DOLFINX REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(CLI11 REQUIRED)
find_package(spdlog REQUIRED)
find_package(MPI REQUIRED)
find_package(Boost REQUIRED) # header-only: Boost.Math's distributions
find_library(GMSH_LIBRARY NAMES gmsh REQUIRED)
find_path(GMSH_INCLUDE_DIR gmsh.h REQUIRED)

# --- UFL forms -> C (ffcx), one file per physics, generated into the build tree
find_program(FFCX ffcx REQUIRED)
set(LIQUEPIPE_FORMS consolidation bingham_stokes augmented_lagrangian mesh_motion)
set(LIQUEPIPE_FORM_SOURCES "")
foreach(form ${LIQUEPIPE_FORMS})
  add_custom_command(
    OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/forms/${form}.c ${CMAKE_CURRENT_BINARY_DIR}/forms/${form}.h
    COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_CURRENT_BINARY_DIR}/forms
    COMMAND ${FFCX} ${CMAKE_CURRENT_SOURCE_DIR}/forms/${form}.py -o ${CMAKE_CURRENT_BINARY_DIR}/forms
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/forms/${form}.py
    COMMENT "ffcx: compiling forms/${form}.py"
    VERBATIM)
  list(APPEND LIQUEPIPE_FORM_SOURCES ${CMAKE_CURRENT_BINARY_DIR}/forms/${form}.c)
endforeach()

# --- the library
add_library(liquepipe_core
  src/common/NewtonSystem.cpp
  src/common/Reproducibility.cpp
  src/common/petsc_check.cpp
  src/consolidation/Reconsolidation1D.cpp
  src/rheology/EnhancedBingham.cpp
  src/io/Scene.cpp
  src/io/ConsolidationScene.cpp
  src/io/Results.cpp
  src/io/XdmfTimeSeries.cpp
  src/io/StateArchive.cpp
  src/io/FlowScene.cpp
  src/flow/FlowProblem.cpp
  src/flow/FlowSolver.cpp
  src/flow/BinghamStokes.cpp
  src/flow/AugmentedLagrangian.cpp
  src/flow/MeshAdaptation.cpp
  src/consolidation/ConsolidationHistory.cpp
  src/pipe/RigidPipe.cpp
  src/pipe/PipeMotion.cpp
  src/ale/MeshPolicy.cpp
  src/ale/StateTransfer.cpp
  src/pipe/PipeSoilInteraction.cpp
  src/ale/MeshMotion.cpp
  src/io/RunScene.cpp
  src/app/run.cpp
  meshing/PipeMeshes.cpp
  src/app/consolidate.cpp
  src/app/drag.cpp
  src/app/study.cpp
  src/app/cases.cpp
  src/app/calibrate.cpp
  src/calibration/Statistics.cpp
  ${LIQUEPIPE_FORM_SOURCES})
target_include_directories(liquepipe_core PUBLIC
  ${CMAKE_CURRENT_SOURCE_DIR}/src ${CMAKE_CURRENT_SOURCE_DIR}
  ${CMAKE_CURRENT_BINARY_DIR}/forms ${GMSH_INCLUDE_DIR})
target_link_libraries(liquepipe_core PUBLIC dolfinx tomlplusplus::tomlplusplus
  CLI11::CLI11 spdlog::spdlog MPI::MPI_CXX Boost::headers ${GMSH_LIBRARY} ${CMAKE_DL_LIBS})
target_compile_definitions(liquepipe_core PRIVATE
  LIQUEPIPE_SCRIPTS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/scripts")
set_source_files_properties(${LIQUEPIPE_FORM_SOURCES} PROPERTIES COMPILE_FLAGS "-O2 -w")

add_executable(liquepipe src/app/main.cpp)
target_link_libraries(liquepipe PRIVATE liquepipe_core)

# --- tests
include(CTest)
if(BUILD_TESTING)
  add_subdirectory(tests)
endif()
