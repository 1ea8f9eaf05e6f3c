cmake_minimum_required(VERSION 3.18)
project(liquepipe VERSION 0.20.0 LANGUAGES C CXX)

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
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_library(GMSH_LIBRARY NAMES gmsh REQUIRED)
find_path(GMSH_INCLUDE_DIR gmsh.h REQUIRED)
include(GNUInstallDirs)

# --- UFL forms -> C (ffcx), one file per physics, generated into the build tree
find_program(FFCX ffcx REQUIRED)
function(liquepipe_form form)
  add_custom_command(
    OUTPUT ${CMAKE_BINARY_DIR}/forms/${form}.c ${CMAKE_BINARY_DIR}/forms/${form}.h
    COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_BINARY_DIR}/forms
    # forms/ on PYTHONPATH: form files import the laws they share
    # (consolidation_laws.py).
    COMMAND ${CMAKE_COMMAND} -E env PYTHONPATH=${CMAKE_SOURCE_DIR}/forms
            ${FFCX} ${CMAKE_SOURCE_DIR}/forms/${form}.py -o ${CMAKE_BINARY_DIR}/forms
    DEPENDS ${CMAKE_SOURCE_DIR}/forms/${form}.py ${ARGN}
    COMMENT "ffcx: compiling forms/${form}.py"
    VERBATIM)
  set_source_files_properties(${CMAKE_BINARY_DIR}/forms/${form}.c PROPERTIES COMPILE_FLAGS "-O2 -w")
endfunction()
foreach(form bingham_stokes augmented_lagrangian interior_point mesh_motion stokes3d bingham_stokes3d
             augmented_lagrangian3d)
  liquepipe_form(${form})
endforeach()
# The column and plane consolidation share their constitutive laws.
foreach(form consolidation plane_consolidation)
  liquepipe_form(${form} ${CMAKE_SOURCE_DIR}/forms/consolidation_laws.py)
endforeach()

# --- Layering: one library per module, on floors (ARCHITECTURE in README.md)
#
#   common, format, calibration -> meshing -> ale, consolidation, flow
#   (beam: on common alone)
#   -> rheology -> pipe -> pipeline (pipe, beam, calibration's rank groups)
#   -> scene -> app
#
# Every module includes the others rooted, as "flow/FlowSolver.h". Each
# module is compiled against an include tree of its own (build/layers/<m>/)
# that holds links to itself and to the modules below it that it depends on,
# and to nothing else: an upward include ("pipe/..." from consolidation) is a
# compile error ("No such file or directory"), not a convention. A relative
# include ("../") would get round it, so CMake refuses them (below).
set(LIQUEPIPE_DIR_meshing ${CMAKE_SOURCE_DIR}/meshing)
foreach(m common format calibration ale consolidation flow rheology pipe beam pipeline scene app)
  set(LIQUEPIPE_DIR_${m} ${CMAKE_SOURCE_DIR}/src/${m})
endforeach()

function(liquepipe_module name)
  cmake_parse_arguments(M "" "" "SOURCES;DEPENDS;FORMS;LINK" ${ARGN})
  set(visible ${name})
  foreach(d ${M_DEPENDS})
    list(APPEND visible ${d} ${LIQUEPIPE_VISIBLE_${d}})
  endforeach()
  list(REMOVE_DUPLICATES visible)
  set(LIQUEPIPE_VISIBLE_${name} ${visible} CACHE INTERNAL "modules visible to ${name}")
  set(root ${CMAKE_BINARY_DIR}/layers/${name})
  file(REMOVE_RECURSE ${root})
  file(MAKE_DIRECTORY ${root})
  foreach(v ${visible})
    file(CREATE_LINK ${LIQUEPIPE_DIR_${v}} ${root}/${v} SYMBOLIC)
  endforeach()
  set(form_sources "")
  foreach(f ${M_FORMS})
    list(APPEND form_sources ${CMAKE_BINARY_DIR}/forms/${f}.c)
  endforeach()
  add_library(liquepipe_${name} STATIC ${M_SOURCES} ${form_sources})
  target_include_directories(liquepipe_${name} PRIVATE ${root} ${CMAKE_BINARY_DIR}/forms)
  foreach(d ${M_DEPENDS})
    target_link_libraries(liquepipe_${name} PUBLIC liquepipe_${d})
  endforeach()
  target_link_libraries(liquepipe_${name} PUBLIC ${M_LINK})
endfunction()

# No relative includes: they would step round the layers.
file(GLOB_RECURSE LIQUEPIPE_SOURCES CONFIGURE_DEPENDS
     ${CMAKE_SOURCE_DIR}/src/*.h ${CMAKE_SOURCE_DIR}/src/*.cpp
     ${CMAKE_SOURCE_DIR}/meshing/*.h ${CMAKE_SOURCE_DIR}/meshing/*.cpp)
foreach(f ${LIQUEPIPE_SOURCES})
  file(STRINGS ${f} relative REGEX "^[ \t]*#[ \t]*include[ \t]*\"\\.\\./")
  if(relative)
    message(FATAL_ERROR "${f}: a relative include (${relative}); include other modules "
                        "rooted, as \"flow/FlowSolver.h\" (layering, README ARCHITECTURE)")
  endif()
endforeach()

liquepipe_module(common
  SOURCES src/common/NewtonSystem.cpp src/common/Reproducibility.cpp src/common/petsc_check.cpp
          src/common/Log.cpp src/common/GeometryNodes.cpp
  LINK dolfinx spdlog::spdlog MPI::MPI_CXX ${CMAKE_DL_LIBS})
liquepipe_module(format
  SOURCES src/format/Results.cpp src/format/StateArchive.cpp src/format/XdmfTimeSeries.cpp
          src/format/CsvTable.cpp src/format/Summary.cpp
          src/format/NodalMap.cpp
  DEPENDS common
  LINK tomlplusplus::tomlplusplus)
liquepipe_module(calibration
  SOURCES src/calibration/Statistics.cpp src/calibration/LeastSquares.cpp
          src/calibration/ModelRuns.cpp
  DEPENDS common
  LINK Boost::headers Eigen3::Eigen)
liquepipe_module(meshing
  SOURCES meshing/PipeMeshes.cpp meshing/ColumnStrip.cpp meshing/SphereShell.cpp meshing/TetMesh.cpp
          meshing/PipeBox.cpp
  DEPENDS common
  LINK ${GMSH_LIBRARY})
target_include_directories(liquepipe_meshing PUBLIC ${GMSH_INCLUDE_DIR})
liquepipe_module(ale
  SOURCES src/ale/MeshMotion.cpp src/ale/MeshPolicy.cpp src/ale/StateTransfer.cpp
  DEPENDS common meshing
  FORMS mesh_motion)
liquepipe_module(consolidation
  SOURCES src/consolidation/ConsolidationParameters.cpp
          src/consolidation/ConsolidationSolver.cpp src/consolidation/Reconsolidation1D.cpp
          src/consolidation/ConsolidationHistory.cpp src/consolidation/PlaneConsolidation.cpp
          src/consolidation/SoilZones.cpp
  DEPENDS common format
  FORMS consolidation plane_consolidation)
liquepipe_module(flow
  SOURCES src/flow/FlowProblem.cpp src/flow/FlowSolver.cpp src/flow/BinghamStokes.cpp
          src/flow/AugmentedLagrangian.cpp src/flow/InteriorPoint.cpp src/flow/StrainPoints.cpp
          src/flow/MeshAdaptation.cpp
          src/flow/Verification.cpp src/flow/SphereStokes.cpp src/flow/SaddlePointSolver.cpp
          src/flow/BoxFlow.cpp src/flow/BinghamStokes3D.cpp src/flow/AugmentedLagrangian3D.cpp
  DEPENDS common format meshing ale
  FORMS bingham_stokes augmented_lagrangian interior_point stokes3d bingham_stokes3d
        augmented_lagrangian3d
  LINK Eigen3::Eigen)
liquepipe_module(rheology
  SOURCES src/rheology/EnhancedBingham.cpp
  DEPENDS consolidation)
liquepipe_module(pipe
  SOURCES src/pipe/PipeMotion.cpp src/pipe/RigidPipe.cpp src/pipe/PipeSoilInteraction.cpp
          src/pipe/MovingPlaneConsolidation.cpp src/pipe/SoilModel.cpp src/pipe/ColumnSoil.cpp
          src/pipe/PlaneSoil.cpp src/pipe/PipeTable.cpp src/pipe/FieldsFile.cpp
  DEPENDS rheology flow ale consolidation format)
liquepipe_module(beam
  SOURCES src/beam/Beam.cpp
  DEPENDS common
  LINK Eigen3::Eigen)
liquepipe_module(pipeline
  SOURCES src/pipeline/Pipeline.cpp src/pipeline/BeamFile.cpp
  DEPENDS pipe beam calibration)
liquepipe_module(scene
  SOURCES src/scene/Scene.cpp src/scene/ConsolidationScene.cpp src/scene/FlowScene.cpp
          src/scene/RunScene.cpp src/scene/DragScene.cpp src/scene/CaseFiles.cpp
          src/scene/StudyFile.cpp src/scene/CalibrationFile.cpp
          src/scene/PlaneConsolidationScene.cpp src/scene/PipelineScene.cpp src/scene/BoxScene.cpp
  DEPENDS pipeline pipe flow consolidation meshing format
  LINK tomlplusplus::tomlplusplus)
liquepipe_module(app
  SOURCES src/app/run.cpp src/app/consolidate.cpp src/app/consolidate_plane.cpp
          src/app/drag.cpp src/app/study.cpp src/app/cases.cpp src/app/calibrate.cpp
          src/app/pipeline.cpp src/app/run_box.cpp
  DEPENDS scene calibration beam pipeline
  LINK CLI11::CLI11)
target_compile_definitions(liquepipe_format PRIVATE
  LIQUEPIPE_SCRIPTS_DIR="${CMAKE_SOURCE_DIR}/scripts"
  LIQUEPIPE_INSTALL_SCRIPTS_DIR="${CMAKE_INSTALL_DATADIR}/liquepipe/scripts")
target_compile_definitions(liquepipe_app PRIVATE LIQUEPIPE_VERSION="${PROJECT_VERSION}")

add_executable(liquepipe src/app/main.cpp)
target_include_directories(liquepipe PRIVATE ${CMAKE_BINARY_DIR}/layers/app)
target_compile_definitions(liquepipe PRIVATE LIQUEPIPE_VERSION="${PROJECT_VERSION}")
target_link_libraries(liquepipe PRIVATE liquepipe_app)

# --- install: the program, its plotting and helper scripts, the scenes
# (README, "Install").
install(TARGETS liquepipe RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY scripts/ DESTINATION ${CMAKE_INSTALL_DATADIR}/liquepipe/scripts
        FILES_MATCHING PATTERN "*.py" PATTERN "__pycache__" EXCLUDE)
install(DIRECTORY demos/ DESTINATION ${CMAKE_INSTALL_DATADIR}/liquepipe/demos
        FILES_MATCHING PATTERN "*.toml" PATTERN "*.csv" PATTERN "*.md" PATTERN "*.png")

# The modules as a CMake package, for programs of one's own on liquepipe's
# solvers: find_package(liquepipe) gives liquepipe::<module> (static
# libraries, headers under include/liquepipe/<module>/, included rooted as
# here: "consolidation/Reconsolidation1D.h"). Installed, every module sees
# all headers; the floors are enforced where liquepipe itself is built.
set(LIQUEPIPE_MODULES common format calibration meshing ale consolidation flow rheology pipe beam pipeline
                      scene app)
foreach(m ${LIQUEPIPE_MODULES})
  target_include_directories(liquepipe_${m}
    INTERFACE $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/liquepipe>)
  set_target_properties(liquepipe_${m} PROPERTIES EXPORT_NAME ${m})
  install(DIRECTORY ${LIQUEPIPE_DIR_${m}}/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/liquepipe/${m}
          FILES_MATCHING PATTERN "*.h")
  install(TARGETS liquepipe_${m} EXPORT liquepipeTargets
          ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
endforeach()
set(LIQUEPIPE_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/liquepipe)
install(EXPORT liquepipeTargets NAMESPACE liquepipe:: DESTINATION ${LIQUEPIPE_CMAKE_DIR})
# The config finds what the modules link (the same Debian packages as here).
file(CONFIGURE OUTPUT ${CMAKE_BINARY_DIR}/liquepipeConfig.cmake @ONLY CONTENT [=[
# liquepipe @PROJECT_VERSION@: find_package(liquepipe) -> liquepipe::<module>
# (common format calibration meshing ale consolidation flow rheology pipe
# scene app).
include(CMakeFindDependencyMacro)
find_dependency(DOLFINX)
find_dependency(tomlplusplus)
find_dependency(CLI11)
find_dependency(spdlog)
find_dependency(MPI)
find_dependency(Boost)
find_dependency(Eigen3 3.3 NO_MODULE)
include(${CMAKE_CURRENT_LIST_DIR}/liquepipeTargets.cmake)
]=])
include(CMakePackageConfigHelpers)
write_basic_package_version_file(${CMAKE_BINARY_DIR}/liquepipeConfigVersion.cmake
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_BINARY_DIR}/liquepipeConfig.cmake
              ${CMAKE_BINARY_DIR}/liquepipeConfigVersion.cmake
        DESTINATION ${LIQUEPIPE_CMAKE_DIR})

# --- tests
include(CTest)
if(BUILD_TESTING)
  add_subdirectory(tests)
endif()
