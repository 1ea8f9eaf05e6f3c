find_package(Catch2 REQUIRED)

# A Catch2 test executable: sees every module (the app layer's include tree).
function(liquepipe_test name)
  add_executable(${name} test_main.cpp ${name}.cpp)
  target_include_directories(${name} PRIVATE ${CMAKE_BINARY_DIR}/layers/app ${CMAKE_BINARY_DIR}/forms)
  target_link_libraries(${name} PRIVATE liquepipe_app Catch2::Catch2)
  target_compile_definitions(${name} PRIVATE LIQUEPIPE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endfunction()
foreach(t test_units test_consolidation test_plane_consolidation test_plane_transport test_trench test_flow test_exact_yield
          test_interior_point test_flotation test_adaptivity test_dragging test_beam test_pipeline
          test_newton_system test_sphere_stokes test_box_flow)
  liquepipe_test(${t})
endforeach()

set(PY /usr/bin/python3)
# Open MPI refuses to run as root (CI runs as root) and to place 2 ranks on a
# machine it counts as 1 slot without these flags.
if(NOT MPIEXEC_PREFLAGS)
  set(MPIEXEC_PREFLAGS --allow-run-as-root --oversubscribe)
endif()
string(JOIN " " MPIRUN ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} 2 ${MPIEXEC_PREFLAGS})

# Re-consolidation (paper Eqs. 10-14)
add_test(NAME consolidation.terzaghi COMMAND test_consolidation "[terzaghi]~[convergence]")
add_test(NAME consolidation.terzaghi_order COMMAND test_consolidation "[terzaghi][convergence]")
add_test(NAME consolidation.eq13 COMMAND test_consolidation "[eq13]")
add_test(NAME consolidation.scenes COMMAND test_consolidation "[scenes]~[convergence]")
add_test(NAME consolidation.refinement COMMAND test_consolidation "[scenes][convergence]")
add_test(NAME consolidation.mpi
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/compare_mpi.py
          --liquepipe $<TARGET_FILE:liquepipe> --mpirun "${MPIRUN}"
          --scene ${PROJECT_SOURCE_DIR}/demos/consolidation/horsten2016_sample2.toml
          --work ${CMAKE_CURRENT_BINARY_DIR}/mpi_consolidation --rtol 1e-10
          consolidate isochrones.csv timeseries.csv dissipation.csv)
# Bounded work: a far end time stops at full re-consolidation (issue 11).
add_test(NAME consolidation.bounded
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/check_consolidate_stop.py
          --liquepipe $<TARGET_FILE:liquepipe>
          --scene ${PROJECT_SOURCE_DIR}/demos/consolidation/horsten2016_sample2.toml
          --work ${CMAKE_CURRENT_BINARY_DIR}/consolidate_bounded)
add_test(NAME cli.bad_scenes
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/check_bad_scenes.py
          --liquepipe $<TARGET_FILE:liquepipe>
          --good ${PROJECT_SOURCE_DIR}/demos/consolidation/horsten2016_sample2.toml
          --work ${CMAKE_CURRENT_BINARY_DIR}/bad_scenes)
set_tests_properties(consolidation.mpi PROPERTIES ENVIRONMENT "OPENBLAS_NUM_THREADS=1")

# Plane (2D) re-consolidation (issue 21): the column model recovered, a 2D
# analytic solution, the water balance around a pipe; serial = 2 ranks.
add_test(NAME plane.uniform COMMAND test_plane_consolidation "[plane_uniform]")
add_test(NAME plane.uniform_scenes
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/check_plane_uniform.py
          --liquepipe $<TARGET_FILE:liquepipe> --work ${CMAKE_CURRENT_BINARY_DIR}/plane_uniform
          ${PROJECT_SOURCE_DIR}/demos/consolidation/horsten2016_sample2.toml
          ${PROJECT_SOURCE_DIR}/demos/consolidation/adamidis2016_oa2eq2.toml
          ${PROJECT_SOURCE_DIR}/demos/consolidation/towhata1999.toml)
set_tests_properties(plane.uniform_scenes PROPERTIES ENVIRONMENT "OPENBLAS_NUM_THREADS=1")
add_test(NAME plane.analytic COMMAND test_plane_consolidation "[plane_analytic]")
add_test(NAME plane.flux COMMAND test_plane_consolidation "[plane_flux]")
add_test(NAME plane.transport COMMAND test_plane_transport "[plane_transport]")
add_test(NAME plane.trench COMMAND test_trench "[trench]")
add_test(NAME plane.zones_layout COMMAND test_trench "[zones_layout]")
add_test(NAME plane.trench_refinement_full
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/check_trench_refinement.py
          ${PROJECT_SOURCE_DIR}/demos/plane_consolidation/trench_permeable.toml
          --liquepipe $<TARGET_FILE:liquepipe> --work ${CMAKE_CURRENT_BINARY_DIR}/trench_refinement)
# Coupled to `run` (the 2D re-consolidation on the flow mesh): 2 ranks =
# serial through a mesh regeneration, and a restart continues bit for bit.
add_test(NAME plane.flotation_mpi
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/compare_mpi.py
          --liquepipe $<TARGET_FILE:liquepipe> --mpirun "${MPIRUN}"
          --scene ${CMAKE_CURRENT_SOURCE_DIR}/scenes/plane_flotation_mpi.toml
          --work ${CMAKE_CURRENT_BINARY_DIR}/mpi_plane_flotation --rtol 1e-8
          run pipe.csv)
add_test(NAME plane.trench_mpi
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/compare_mpi.py
          --liquepipe $<TARGET_FILE:liquepipe> --mpirun "${MPIRUN}"
          --scene ${CMAKE_CURRENT_SOURCE_DIR}/scenes/trench_mpi.toml
          --work ${CMAKE_CURRENT_BINARY_DIR}/mpi_trench --rtol 1e-8
          --ignore water_balance_error # (volume change - water expelled, 1e-4 of them: its round-off 1e-8 of itself; both compared)
          run pipe.csv drainage.csv)
add_test(NAME plane.restart
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/check_restart.py
          --liquepipe $<TARGET_FILE:liquepipe>
          --scene ${CMAKE_CURRENT_SOURCE_DIR}/scenes/plane_flotation_mpi.toml
          --work ${CMAKE_CURRENT_BINARY_DIR}/restart_plane)
set_tests_properties(plane.flotation_mpi plane.trench_mpi plane.restart PROPERTIES ENVIRONMENT "OPENBLAS_NUM_THREADS=1")
# A result must not move with the number of mesh regenerations (issue 36):
# a drained pipe 3 (w(2 s) fell 18 % with 10 meshes, its water balance off
# by 10 %) and the trench (the jump of r_u,0 at its outline; -34 % with 11
# meshes). Tolerances: what the run moves by with a numerical knob that is
# not the regenerations (drained pipe: -0.9 % from time.displacement_tolerance
# 2e-5 to 2e-6, +-0.5 % from a 1 mm shift of the first mesh; trench: -1.4 %
# from time.max_step 0.3 to 0.05 s); measured -0.7 .. -1.8 % (drained, 8-15
# meshes) and +0.5 .. +1.2 % (trench, 7-11 meshes).
add_test(NAME plane.regeneration_drained
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/check_plane_regeneration.py
          --liquepipe $<TARGET_FILE:liquepipe>
          --scene ${CMAKE_CURRENT_SOURCE_DIR}/scenes/plane_flotation_mpi.toml
          --set time.end_time=2.0 --set drainage.pipe=\"drained\"
          --travel 0.001 --min-meshes 10 --rtol 0.02
          --work ${CMAKE_CURRENT_BINARY_DIR}/regeneration_drained)
add_test(NAME plane.regeneration_trench
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/check_plane_regeneration.py
          --liquepipe $<TARGET_FILE:liquepipe>
          --scene ${CMAKE_CURRENT_SOURCE_DIR}/scenes/trench_mpi.toml
          --travel 0.0005 --min-meshes 8 --rtol 0.015
          --work ${CMAKE_CURRENT_BINARY_DIR}/regeneration_trench)
set_tests_properties(plane.regeneration_drained plane.regeneration_trench PROPERTIES ENVIRONMENT "OPENBLAS_NUM_THREADS=1")
# Signals as timeout or a scheduler sends them: twice at once (one clean
# stop), and during a long set-up (heard there; issue 36, items 6 and 9).
add_test(NAME cli.signals
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/check_signals.py
          --liquepipe $<TARGET_FILE:liquepipe>
          --scene ${CMAKE_CURRENT_SOURCE_DIR}/scenes/plane_flotation_mpi.toml
          --work ${CMAKE_CURRENT_BINARY_DIR}/signals)
# time.rheology_change limits a prescribed motion's steps with the plane
# model too (issue 36, item 3).
add_test(NAME dragging.rheology_change_plane
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/check_rheology_change.py
          --liquepipe $<TARGET_FILE:liquepipe>
          --scene ${PROJECT_SOURCE_DIR}/demos/plane_consolidation/towhata_8mms.toml
          --speed 0.008 --diameter 0.03 --end-time 6.0
          --work ${CMAKE_CURRENT_BINARY_DIR}/rheology_change_plane)
set_tests_properties(cli.signals dragging.rheology_change_plane PROPERTIES ENVIRONMENT "OPENBLAS_NUM_THREADS=1")
add_test(NAME plane.mpi
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/compare_mpi.py
          --liquepipe $<TARGET_FILE:liquepipe> --mpirun "${MPIRUN}"
          --scene ${CMAKE_CURRENT_SOURCE_DIR}/scenes/plane_reduced.toml
          --work ${CMAKE_CURRENT_BINARY_DIR}/mpi_plane --rtol 1e-8
          --ignore pipe_flux # zero through an impervious pipe: round-off (plane.flux)
          consolidate probes.csv dissipation.csv)
set_tests_properties(plane.mpi PROPERTIES ENVIRONMENT "OPENBLAS_NUM_THREADS=1")
add_test(NAME cli.bad_plane_scenes
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/check_bad_scenes.py
          --liquepipe $<TARGET_FILE:liquepipe> --cases plane
          --good ${CMAKE_CURRENT_SOURCE_DIR}/scenes/plane_reduced.toml
          --work ${CMAKE_CURRENT_BINARY_DIR}/bad_plane_scenes)

# Bingham flow around a pipe (paper Eqs. 1-3, 8)
add_test(NAME flow.hydrostatics COMMAND test_flow "[hydrostatics]")
add_test(NAME unit.newton_system COMMAND test_newton_system)
add_test(NAME flow.annulus COMMAND test_flow "[annulus]")
add_test(NAME flow.plastic_limit COMMAND test_flow "[plastic]")
add_test(NAME flow.continuation COMMAND test_flow "[continuation]")
add_test(NAME rheology.fields COMMAND test_flow "[rheology]")
add_test(NAME meshing.size_bound COMMAND test_flow "[meshing]")
add_test(NAME flow.plastic_limit_full COMMAND test_flow "[plastic]")
set_tests_properties(flow.plastic_limit_full PROPERTIES ENVIRONMENT "LIQUEPIPE_FULL=1")
# Meshes where the error is, Newton that starts close (issue 9)
add_test(NAME flow.adaptivity COMMAND test_adaptivity "[adaptivity]")
# Round-off (BLAS threads, a 1e-10 indicator perturbation) gives the same
# adaptive mesh; a different start stays within the margin (issue 19).
add_test(NAME flow.adaptivity_scatter COMMAND test_adaptivity "[adaptivity_scatter]")
add_test(NAME flow.verify
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/check_verify.py
          --liquepipe $<TARGET_FILE:liquepipe>
          --scene ${PROJECT_SOURCE_DIR}/demos/drag/plastic_limit.toml
          --work ${CMAKE_CURRENT_BINARY_DIR}/verify)
set_tests_properties(flow.verify PROPERTIES ENVIRONMENT "OPENBLAS_NUM_THREADS=1")
# drag --verify with exact yield (issue 22): the interior point's estimate,
# the mesh's alone, on a coarse mesh and on the shipped adaptive one.
add_test(NAME interior.verify
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/check_verify.py
          --liquepipe $<TARGET_FILE:liquepipe>
          --scene ${PROJECT_SOURCE_DIR}/demos/drag/plastic_limit_exact.toml
          --set "solver.method=\"interior_point\""
          --work ${CMAKE_CURRENT_BINARY_DIR}/verify_interior)
add_test(NAME flotation.verify
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/check_verify.py --mode run
          --liquepipe $<TARGET_FILE:liquepipe>
          --scene ${PROJECT_SOURCE_DIR}/demos/flotation/pipe3.toml
          --work ${CMAKE_CURRENT_BINARY_DIR}/verify_run)
add_test(NAME flow.mpi
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/compare_mpi.py
          --liquepipe $<TARGET_FILE:liquepipe> --mpirun "${MPIRUN}"
          --scene ${CMAKE_CURRENT_SOURCE_DIR}/scenes/drag_mpi.toml
          --work ${CMAKE_CURRENT_BINARY_DIR}/mpi_drag --rtol 1e-8
          --columns Fx,Fy,F_drag,Fx_traction,Fy_traction
          drag drag.csv)
set_tests_properties(flow.mpi PROPERTIES ENVIRONMENT "OPENBLAS_NUM_THREADS=1")
# An adaptive sequence on 2 ranks makes the serial meshes (sorted size map,
# size ladder, partitions by coordinate bisection: issue 19).
add_test(NAME flow.mpi_adaptive
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/compare_mpi.py
          --liquepipe $<TARGET_FILE:liquepipe> --mpirun "${MPIRUN}"
          --scene ${PROJECT_SOURCE_DIR}/demos/drag/box40_bi100.toml
          --work ${CMAKE_CURRENT_BINARY_DIR}/mpi_drag_adaptive --rtol 1e-10
          --columns F_drag,unknowns,meshes
          drag drag.csv)
# Exact yield: the augmented-Lagrangian flow solver (issue 10)
add_test(NAME exact.plastic_limit COMMAND test_exact_yield "[plastic]")
add_test(NAME exact.plastic_limit_full COMMAND test_exact_yield "[plastic]")
set_tests_properties(exact.plastic_limit_full PROPERTIES ENVIRONMENT "LIQUEPIPE_FULL=1")
add_test(NAME exact.yield COMMAND test_exact_yield "[yield]")
add_test(NAME exact.pipe3
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/check_exact_flotation.py
          --liquepipe $<TARGET_FILE:liquepipe>
          --scene ${PROJECT_SOURCE_DIR}/demos/flotation/pipe3_exact.toml
          --work ${CMAKE_CURRENT_BINARY_DIR}/exact_pipe3)
add_test(NAME exact.refinement_full
  COMMAND ${PY} ${PROJECT_SOURCE_DIR}/scripts/convergence_flotation.py
          ${PROJECT_SOURCE_DIR}/demos/flotation/pipe3_exact.toml
          --liquepipe $<TARGET_FILE:liquepipe> --work ${CMAKE_CURRENT_BINARY_DIR}/exact_refinement
          --mesh 24 48 96 --tolerance 8e-5 2e-5 5e-6 --check --check-arrest --max-error 0.01)
add_test(NAME exact.mpi
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/compare_mpi.py
          --liquepipe $<TARGET_FILE:liquepipe> --mpirun "${MPIRUN}"
          --scene ${CMAKE_CURRENT_SOURCE_DIR}/scenes/drag_mpi_exact.toml
          --work ${CMAKE_CURRENT_BINARY_DIR}/mpi_drag_exact --rtol 1e-8
          --columns Fx,Fy,F_drag,dissipation,newton_iterations
          drag drag.csv)
set_tests_properties(exact.mpi PROPERTIES ENVIRONMENT "OPENBLAS_NUM_THREADS=1")
# The pipeline's beam (issue 23): statics, the strip model against the
# sine series of a beam on a viscous foundation, refused input.
add_test(NAME beam.statics COMMAND test_beam "[statics]")
add_test(NAME beam.oracle COMMAND test_beam "[oracle]")
add_test(NAME beam.input COMMAND test_beam "[input]")
add_test(NAME beam.foundation COMMAND test_beam "[foundation]")
# Thousands of nodes on a stiff foundation: sparse matrices (the dense
# ones took 6.7 GB at k = 1e14), the node count bounded (issue 36, item 8).
add_test(NAME beam.large COMMAND test_beam "[large]")
# The pipeline (issue 23): Newtonian 2D sections on simple supports against
# the dashpot sine series (CI: 4 and 8 sections; full: 8, 16, 32), and
# identical sections on a rigid beam against one `run` section.
add_test(NAME pipeline.oracle COMMAND test_pipeline "[oracle]")
add_test(NAME pipeline.oracle_full COMMAND test_pipeline "[oracle]")
set_tests_properties(pipeline.oracle_full PROPERTIES ENVIRONMENT "LIQUEPIPE_FULL=1")
add_test(NAME pipeline.consistency COMMAND test_pipeline "[consistency]")
# 8 sections: 2 groups of 1 rank against serial (every number the same), and
# 1 group of 2 ranks: each section's flow then runs partitioned, so its
# Newton iterates (and counts) differ by round-off; the numbers agree within
# 1e-10 of each column's largest value (the moment at the free end, where it
# falls to 0, differs by 5e-11 N m of a 334 N m peak). Not compared there:
# iteration counts, and the step error estimate (a difference of two nearly
# equal displacements: 2e-10 of itself; the steps it chooses agree to 1e-11).
add_test(NAME pipeline.mpi
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/compare_mpi.py
          --liquepipe $<TARGET_FILE:liquepipe> --mpirun "${MPIRUN}"
          --scene ${CMAKE_CURRENT_SOURCE_DIR}/scenes/pipeline_mpi.toml
          --work ${CMAKE_CURRENT_BINARY_DIR}/mpi_pipeline --rtol 1e-10
          pipeline pipeline.csv profile.csv steps.csv section_001/pipe.csv section_008/pipe.csv)
# A group of 2 ranks partitions each section: its Newton iterates (to
# rtol 1e-11, the round-off floor: 1e-12 does not converge) differ from
# serial by round-off, which the step controller's error estimate amplifies
# into dt. Measured: 2-4e-11 of each column's scale with OpenBLAS's Haswell
# kernels (this machine), 1.4-1.6e-10 in 2 of 5 runs with its SkylakeX
# kernels (OPENBLAS_CORETYPE=SkylakeX, as on an AVX-512 Intel server), on dt;
# 1e-10 failed there, 1e-9 holds on both (demos/pipeline/README.md).
add_test(NAME pipeline.mpi_group
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/compare_mpi.py
          --liquepipe $<TARGET_FILE:liquepipe> --mpirun "${MPIRUN}"
          --scene ${CMAKE_CURRENT_SOURCE_DIR}/scenes/pipeline_mpi.toml
          --work ${CMAKE_CURRENT_BINARY_DIR}/mpi_pipeline_group --rtol 1e-9
          --parallel-args "--group-size 2" --relative-floor 1
          --ignore newton_iterations,coupling_residual,error_estimate
          pipeline pipeline.csv profile.csv steps.csv section_001/pipe.csv section_008/pipe.csv)
add_test(NAME pipeline.stop
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/check_pipeline_stop.py
          --liquepipe $<TARGET_FILE:liquepipe> --work ${CMAKE_CURRENT_BINARY_DIR}/pipeline_stop
          --scene ${CMAKE_CURRENT_SOURCE_DIR}/scenes/pipeline_mpi.toml)
add_test(NAME pipeline.input
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/check_pipeline_input.py
          --liquepipe $<TARGET_FILE:liquepipe> --work ${CMAKE_CURRENT_BINARY_DIR}/pipeline_input
          --scenes ${CMAKE_CURRENT_SOURCE_DIR}/scenes)

# Exact yield by the interior-point method (issue 22)
add_test(NAME interior.plastic_limit COMMAND test_interior_point "[plastic]")
add_test(NAME interior.iterations COMMAND test_interior_point "[iterations]")
add_test(NAME interior.iterations_full COMMAND test_interior_point "[iterations]")
set_tests_properties(interior.iterations_full PROPERTIES ENVIRONMENT "LIQUEPIPE_FULL=1")
add_test(NAME interior.runs
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/check_interior_point_runs.py
          --liquepipe $<TARGET_FILE:liquepipe> --demos ${PROJECT_SOURCE_DIR}/demos
          --work ${CMAKE_CURRENT_BINARY_DIR}/interior_runs)
# The interior point at its limits (issue 36, item 5): a tolerance below
# its round-off floor stops at the stall with a warning, an iteration limit
# is reported naming interior_point.max_iterations; never NaN in drag.csv
# or pipe.csv. A drag and a reduced dragging run (moving from t = 1 s).
add_test(NAME interior.limits
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/check_interior_point_limits.py
          --liquepipe $<TARGET_FILE:liquepipe>
          --drag-scene ${CMAKE_CURRENT_SOURCE_DIR}/scenes/drag_mpi_interior_point.toml
          --run-scene ${CMAKE_CURRENT_SOURCE_DIR}/scenes/dragging_mpi.toml
          --run-set time.end_time=2.0
          --work ${CMAKE_CURRENT_BINARY_DIR}/interior_limits)
# fields.xdmf of a run lists the same fields whatever the method (issue 36,
# item 12: the interior point's lacked effective_viscosity), each finite;
# read with h5py, as pvpython may not be installed.
add_test(NAME interior.xdmf_fields
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/check_xdmf_fields.py
          --liquepipe $<TARGET_FILE:liquepipe>
          --scene ${CMAKE_CURRENT_SOURCE_DIR}/scenes/flotation_mpi.toml
          --method regularized_newton --method augmented_lagrangian --method interior_point
          --set time.end_time=0.5 --set output.interval=0.25 --set output.checkpoints=false
          --work ${CMAKE_CURRENT_BINARY_DIR}/interior_xdmf_fields)
add_test(NAME interior.mpi
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/compare_mpi.py
          --liquepipe $<TARGET_FILE:liquepipe> --mpirun "${MPIRUN}"
          --scene ${CMAKE_CURRENT_SOURCE_DIR}/scenes/drag_mpi_interior_point.toml
          --work ${CMAKE_CURRENT_BINARY_DIR}/mpi_drag_interior_point --rtol 1e-8
          --columns Fx,Fy,F_drag,dissipation,newton_iterations
          drag drag.csv)
set_tests_properties(interior.mpi PROPERTIES ENVIRONMENT "OPENBLAS_NUM_THREADS=1")
add_test(NAME cli.bad_drag_scenes
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/check_bad_scenes.py
          --liquepipe $<TARGET_FILE:liquepipe> --command drag
          --good ${CMAKE_CURRENT_SOURCE_DIR}/scenes/drag_mpi.toml
          --work ${CMAKE_CURRENT_BINARY_DIR}/bad_drag_scenes)

# Coupled flotation (paper Eq. 9 with Eqs. 1-8)
add_test(NAME flotation.newtonian COMMAND test_flotation "[newtonian]")
add_test(NAME flotation.yield COMMAND test_flotation "[yield]")
add_test(NAME flotation.mass COMMAND test_flotation "[mass]")
add_test(NAME flotation.remesh COMMAND test_flotation "[remesh]")
add_test(NAME flotation.pipe3
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/check_run.py
          --liquepipe $<TARGET_FILE:liquepipe>
          --scene ${PROJECT_SOURCE_DIR}/demos/flotation/pipe3.toml
          --work ${CMAKE_CURRENT_BINARY_DIR}/run_pipe3 --set output.xdmf=false
          --arrest-before 30 --below-no-soil)
add_test(NAME flotation.staggered_cli
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/check_run.py
          --liquepipe $<TARGET_FILE:liquepipe>
          --scene ${PROJECT_SOURCE_DIR}/demos/flotation/pipe3.toml
          --work ${CMAKE_CURRENT_BINARY_DIR}/run_staggered
          --set coupling.scheme=\"staggered\"
          --expect-exit 3 --expect-status failed --message "staggered coupling diverged")
add_test(NAME flotation.mpi
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/compare_mpi.py
          --liquepipe $<TARGET_FILE:liquepipe> --mpirun "${MPIRUN}"
          --scene ${CMAKE_CURRENT_SOURCE_DIR}/scenes/flotation_mpi.toml
          --work ${CMAKE_CURRENT_BINARY_DIR}/mpi_flotation --rtol 1e-6
          --columns t,w_y,v_y,F_fluid_y,F_struct_y,p_eff_pipe
          run pipe.csv)
set_tests_properties(flotation.mpi PROPERTIES ENVIRONMENT "OPENBLAS_NUM_THREADS=1")
# One run per results folder (issue 11): a second run into a busy --out is refused.
add_test(NAME cli.run_lock
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/check_run_lock.py
          --liquepipe $<TARGET_FILE:liquepipe>
          --scene ${PROJECT_SOURCE_DIR}/demos/flotation/pipe3.toml
          --work ${CMAKE_CURRENT_BINARY_DIR}/run_lock)
# Input that must be accepted and run (a plane consolidate study, a prescribed
# velocity without initial.velocity, re-consolidation switched off in one
# line, superlu_dist, [rheology] of a uniform plane layer), a restart refused
# naming the dotted key, --verify-tolerance nan refused (issue 36).
add_test(NAME cli.accepted_scenes
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/check_accepted_scenes.py
          --liquepipe $<TARGET_FILE:liquepipe> --scenes ${CMAKE_CURRENT_SOURCE_DIR}/scenes
          --source ${PROJECT_SOURCE_DIR} --work ${CMAKE_CURRENT_BINARY_DIR}/accepted_scenes)
add_test(NAME cli.bad_run_scenes
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/check_bad_scenes.py
          --liquepipe $<TARGET_FILE:liquepipe> --command run
          --good ${PROJECT_SOURCE_DIR}/demos/flotation/pipe3.toml
          --work ${CMAKE_CURRENT_BINARY_DIR}/bad_run_scenes)
add_test(NAME cli.bad_trench_scenes
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/check_bad_scenes.py
          --liquepipe $<TARGET_FILE:liquepipe> --command run --cases trench
          --good ${PROJECT_SOURCE_DIR}/demos/plane_consolidation/trench_permeable.toml
          --work ${CMAKE_CURRENT_BINARY_DIR}/bad_trench_scenes)
add_test(NAME cli.bad_plane_dragging_scenes
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/check_bad_scenes.py
          --liquepipe $<TARGET_FILE:liquepipe> --command run --cases plane_dragging
          --good ${PROJECT_SOURCE_DIR}/demos/plane_consolidation/towhata_8mms.toml
          --work ${CMAKE_CURRENT_BINARY_DIR}/bad_plane_dragging_scenes)
# Mesh and time-step refinement of pipe 3 (about 4 minutes: label full).
add_test(NAME flotation.refinement_full
  COMMAND ${PY} ${PROJECT_SOURCE_DIR}/scripts/convergence_flotation.py
          ${PROJECT_SOURCE_DIR}/demos/flotation/pipe3.toml
          --liquepipe $<TARGET_FILE:liquepipe> --work ${CMAKE_CURRENT_BINARY_DIR}/refinement
          --mesh 24 48 96 --tolerance 8e-5 2e-5 5e-6 --check --max-error 0.01)
# A reduced refinement check for CI: pipe 3 to 10 s, coarse meshes.
add_test(NAME flotation.refinement
  COMMAND ${PY} ${PROJECT_SOURCE_DIR}/scripts/convergence_flotation.py
          ${PROJECT_SOURCE_DIR}/demos/flotation/pipe3.toml
          --liquepipe $<TARGET_FILE:liquepipe> --work ${CMAKE_CURRENT_BINARY_DIR}/refinement_ci
          --set time.end_time=10.0 --mesh 16 32 64 --tolerance 3.2e-4 8e-5 2e-5
          --check --no-reference)
add_test(NAME flotation.history COMMAND test_flotation "[history]")
add_test(NAME flotation.full_tank COMMAND test_flotation "[full_tank]")
# What ParaView shows of the XDMF outputs (scripts/check_xdmf_paraview.py: one
# dataset per output time, every field finite, the moving pipe hole where
# pipe.csv puts it), only where Debian's paraview and xvfb are installed
# (`bash scripts/setup.sh --with-paraview`; about 700 MB, so not by default).
find_program(PVPYTHON pvpython)
find_program(XVFB_RUN xvfb-run)
if(PVPYTHON AND XVFB_RUN)
  set(PV_CHECK ${XVFB_RUN} -a ${PVPYTHON} ${PROJECT_SOURCE_DIR}/scripts/check_xdmf_paraview.py)
  string(JOIN " " PV_CHECK ${PV_CHECK})
  add_test(NAME flotation.paraview
    COMMAND sh -c "rm -rf pv && $<TARGET_FILE:liquepipe> run ${CMAKE_CURRENT_SOURCE_DIR}/scenes/flotation_mpi.toml --out pv --quiet --no-plots && ${PV_CHECK} pv"
    WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  add_test(NAME flotation.paraview_mpi
    COMMAND sh -c "rm -rf pv_mpi && ${MPIRUN} $<TARGET_FILE:liquepipe> run ${CMAKE_CURRENT_SOURCE_DIR}/scenes/flotation_mpi.toml --out pv_mpi --quiet --no-plots && ${PV_CHECK} pv_mpi"
    WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  add_test(NAME drag.paraview
    COMMAND sh -c "rm -rf pv_drag && $<TARGET_FILE:liquepipe> drag ${PROJECT_SOURCE_DIR}/demos/drag/hydrostatics.toml --out pv_drag --quiet --no-plots && ${PV_CHECK} pv_drag"
    WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  add_test(NAME consolidation.paraview
    COMMAND sh -c "rm -rf pv_consolidation && $<TARGET_FILE:liquepipe> consolidate ${PROJECT_SOURCE_DIR}/demos/consolidation/horsten2016_sample2.toml --out pv_consolidation --quiet --no-plots && ${PV_CHECK} pv_consolidation"
    WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  # The plane model's fields, and its plots drawn (probes.png, u_e_maps.png).
  add_test(NAME plane.paraview
    COMMAND sh -c "rm -rf pv_plane && $<TARGET_FILE:liquepipe> consolidate ${CMAKE_CURRENT_SOURCE_DIR}/scenes/plane_reduced.toml --out pv_plane --quiet && test -s pv_plane/probes.png && test -s pv_plane/u_e_maps.png && test -s pv_plane/isochrones.png && ${PV_CHECK} pv_plane"
    WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  # The pipeline's beam.xdmf (w against profile.csv) and its sections'
  # fields (the run checks), on 2 groups, with its plots drawn.
  add_test(NAME pipeline.paraview
    COMMAND sh -c "rm -rf pv_pipeline && ${MPIRUN} $<TARGET_FILE:liquepipe> pipeline ${CMAKE_CURRENT_SOURCE_DIR}/scenes/pipeline_mpi.toml --out pv_pipeline --quiet && test -s pv_pipeline/pipeline_profiles.png && test -s pv_pipeline/pipeline_stations.png && ${PV_CHECK} pv_pipeline"
    WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  # A 3D run (the plane-strain slab, 5 output times) on 2 ranks.
  add_test(NAME flow3d.paraview
    COMMAND sh -c "rm -rf pv_box && ${MPIRUN} $<TARGET_FILE:liquepipe> run ${PROJECT_SOURCE_DIR}/demos/three_d/plane_strain_check.toml --out pv_box --quiet --no-plots && ${PV_CHECK} pv_box"
    WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(flotation.paraview flotation.paraview_mpi drag.paraview
    consolidation.paraview plane.paraview pipeline.paraview flow3d.paraview
    PROPERTIES ENVIRONMENT "OPENBLAS_NUM_THREADS=1")
endif()
# A flow solve that cannot converge: retried with smaller steps, then reported
# (exit 2, summary status "failed", the steps done kept).
add_test(NAME flotation.failed_solve
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/check_run.py
          --liquepipe $<TARGET_FILE:liquepipe>
          --scene ${CMAKE_CURRENT_SOURCE_DIR}/scenes/flotation_mpi.toml
          --work ${CMAKE_CURRENT_BINARY_DIR}/run_failed_solve
          --set solver.newton_max_iterations=2 --set solver.continuation=false
          --set output.xdmf=false
          --expect-exit 2 --expect-status failed --message "the coupled solve failed")

# Lateral dragging (paper Figs. 10-12): prescribed motion, ALE with remeshing,
# the fixed-mesh reduced model (tests/check_dragging.py for the checks).
add_test(NAME dragging.table COMMAND test_dragging "[table]")
add_test(NAME dragging.transfer COMMAND test_dragging "[transfer]")
add_test(NAME dragging.rigid_lid COMMAND test_dragging "[rigid_lid]")
add_test(NAME dragging.transfer_mpi
  COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} 2 ${MPIEXEC_PREFLAGS}
          $<TARGET_FILE:test_dragging> "[transfer]")
foreach(check newtonian remeshing enhanced)
  add_test(NAME dragging.${check}
    COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/check_dragging.py ${check}
            --liquepipe $<TARGET_FILE:liquepipe>
            --work ${CMAKE_CURRENT_BINARY_DIR}/dragging_${check})
endforeach()
add_test(NAME dragging.remeshing_full
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/check_dragging.py remeshing --full
          --liquepipe $<TARGET_FILE:liquepipe>
          --work ${CMAKE_CURRENT_BINARY_DIR}/dragging_remeshing_full)
add_test(NAME dragging.mpi
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/compare_mpi.py
          --liquepipe $<TARGET_FILE:liquepipe> --mpirun "${MPIRUN}"
          --scene ${CMAKE_CURRENT_SOURCE_DIR}/scenes/dragging_mpi.toml
          --work ${CMAKE_CURRENT_BINARY_DIR}/mpi_dragging --rtol 1e-6
          --columns t,w_x,F_fluid_x,F_fluid_y,F_drag,remesh_jump,mesh,u_e_pipe_top
          run pipe.csv)
set_tests_properties(dragging.mpi dragging.transfer_mpi dragging.newtonian
  dragging.remeshing dragging.enhanced dragging.remeshing_full
  PROPERTIES ENVIRONMENT "OPENBLAS_NUM_THREADS=1")
if(PVPYTHON AND XVFB_RUN)
  add_test(NAME dragging.paraview
    COMMAND sh -c "rm -rf pv_dragging && $<TARGET_FILE:liquepipe> run ${CMAKE_CURRENT_SOURCE_DIR}/scenes/dragging_mpi.toml --out pv_dragging --quiet --no-plots && ${PV_CHECK} pv_dragging"
    WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
endif()
add_test(NAME cli.bad_dragging_scenes
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/check_bad_scenes.py
          --liquepipe $<TARGET_FILE:liquepipe> --command run --cases dragging
          --good ${PROJECT_SOURCE_DIR}/demos/dragging/towhata_8mms.toml
          --work ${CMAKE_CURRENT_BINARY_DIR}/bad_dragging_scenes)

# Restart (issue 11): a run stopped by SIGTERM commits its steps and a
# checkpoint; `run --restart DIR` continues it, equal to the uninterrupted run
# within 1e-8 on every pipe.csv column but wall_time. Flotation (regularised,
# consolidation), dragging under mpirun -np 2 (ALE, regenerated meshes), and
# the exact-yield solver (its factorisation geometry restored).
add_test(NAME run.restart
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/check_restart.py
          --liquepipe $<TARGET_FILE:liquepipe>
          --scene ${CMAKE_CURRENT_SOURCE_DIR}/scenes/flotation_mpi.toml
          --work ${CMAKE_CURRENT_BINARY_DIR}/restart_flotation)
add_test(NAME run.restart_mpi
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/check_restart.py
          --liquepipe $<TARGET_FILE:liquepipe> --mpirun "${MPIRUN}"
          --scene ${CMAKE_CURRENT_SOURCE_DIR}/scenes/dragging_mpi.toml
          --work ${CMAKE_CURRENT_BINARY_DIR}/restart_dragging_mpi)
add_test(NAME run.restart_exact
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/check_restart.py
          --liquepipe $<TARGET_FILE:liquepipe>
          --scene ${PROJECT_SOURCE_DIR}/demos/flotation/pipe3_exact.toml
          --set time.end_time=4.0 --stop-after 6
          --work ${CMAKE_CURRENT_BINARY_DIR}/restart_exact)
# The interior point's cone state (t, y, the flags of its start) in the
# checkpoint: a restart continues bitwise (issue 22).
add_test(NAME run.restart_interior_point
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/check_restart.py
          --liquepipe $<TARGET_FILE:liquepipe>
          --scene ${PROJECT_SOURCE_DIR}/demos/flotation/pipe3_exact.toml
          --set solver.method=\"interior_point\" --set time.end_time=4.0 --stop-after 6
          --work ${CMAKE_CURRENT_BINARY_DIR}/restart_interior_point)
# The same across the start of a prescribed motion: stopped after the last
# step at rest (set_rest_state clears the Stokes-start flag), the restart
# must make the Stokes start as the uninterrupted run does (failed before
# the flag was archived: 6 against 7 iterations in the first moving step).
add_test(NAME run.restart_interior_point_rest
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/check_restart.py
          --liquepipe $<TARGET_FILE:liquepipe>
          --scene ${PROJECT_SOURCE_DIR}/demos/dragging/towhata_8mms.toml
          --set solver.method=\"interior_point\" --set time.end_time=6.0 --stop-at-time 4.0
          --work ${CMAKE_CURRENT_BINARY_DIR}/restart_interior_point_rest)
set_tests_properties(run.restart run.restart_mpi run.restart_exact run.restart_interior_point
  run.restart_interior_point_rest PROPERTIES ENVIRONMENT "OPENBLAS_NUM_THREADS=1")

# Scene fuzzing (issue 11): every leaf key of short consolidate, drag and run
# scenes deleted, non-finite, huge, negative, zero, mistyped or misspelt; each
# must be refused naming the key, or run with finite results; never a crash
# or a hang (tests/fuzz_scenes.py). CI: a deterministic sample of about 20
# cases per command; `ctest -L full`: all ~750 cases.
add_test(NAME cli.fuzz_scenes
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_scenes.py
          --liquepipe $<TARGET_FILE:liquepipe> --sample 20 --timeout 120
          --work ${CMAKE_CURRENT_BINARY_DIR}/fuzz_scenes
          --report ${CMAKE_CURRENT_BINARY_DIR}/fuzz_scenes.md)
# The newer paths (issue 36): the plane model in consolidate and run, a
# trench, the interior point in drag and run, the pipeline; CI: about 10
# cases each.
add_test(NAME cli.fuzz_scenes_newer
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_scenes.py
          --liquepipe $<TARGET_FILE:liquepipe> --sample 10 --timeout 120
          --commands plane_consolidate,plane_run,trench_run,interior_drag,interior_run,pipeline
          --work ${CMAKE_CURRENT_BINARY_DIR}/fuzz_scenes_newer
          --report ${CMAKE_CURRENT_BINARY_DIR}/fuzz_scenes_newer.md)
set_tests_properties(cli.fuzz_scenes_newer PROPERTIES ENVIRONMENT "OPENBLAS_NUM_THREADS=1")
add_test(NAME cli.fuzz_scenes_full
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_scenes.py
          --liquepipe $<TARGET_FILE:liquepipe> --timeout 120
          --commands consolidate,drag,run,plane_consolidate,plane_run,trench_run,interior_drag,interior_run,pipeline
          --work ${CMAKE_CURRENT_BINARY_DIR}/fuzz_scenes_full
          --report ${CMAKE_CURRENT_BINARY_DIR}/fuzz_scenes_full.md)
set_tests_properties(cli.fuzz_scenes PROPERTIES ENVIRONMENT "OPENBLAS_NUM_THREADS=1")
set_tests_properties(cli.fuzz_scenes_full PROPERTIES ENVIRONMENT "OPENBLAS_NUM_THREADS=1")

# Parameter studies (issue 12): 4 cases serial and on 2 groups of 1 rank,
# equal per case; bad study files refused before any case runs.
add_test(NAME study.mpi
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/check_study.py
          --liquepipe $<TARGET_FILE:liquepipe> --mpirun "${MPIRUN}"
          --scene ${CMAKE_CURRENT_SOURCE_DIR}/scenes/flotation_mpi.toml
          --work ${CMAKE_CURRENT_BINARY_DIR}/study_mpi)
set_tests_properties(study.mpi PROPERTIES ENVIRONMENT "OPENBLAS_NUM_THREADS=1")

# Calibration (issue 12, items 2-3): synthetic truth recovered from 50 % off,
# true values within the confidence intervals with noise, A_eta reported
# poorly determined on fresh-sand pipe 3, bad files refused before any run.
# The runs of each Jacobian / damping trial go two at a time (mpirun -np 2).
foreach(case recovery noise fresh bad)
  add_test(NAME calibration.${case}
    COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/check_calibration.py
            --liquepipe $<TARGET_FILE:liquepipe> --case ${case} --launcher "${MPIRUN}"
            --work ${CMAKE_CURRENT_BINARY_DIR}/calibration_${case})
  set_tests_properties(calibration.${case} PROPERTIES ENVIRONMENT "OPENBLAS_NUM_THREADS=1")
endforeach()

# drag on SIGTERM / SIGINT: the cases done are committed, exit 128 + signal.
add_test(NAME drag.interrupt
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/check_drag_interrupt.py
          --liquepipe $<TARGET_FILE:liquepipe>
          --scene ${CMAKE_CURRENT_SOURCE_DIR}/scenes/drag_mpi.toml
          --work ${CMAKE_CURRENT_BINARY_DIR}/drag_interrupt)
set_tests_properties(drag.interrupt PROPERTIES ENVIRONMENT "OPENBLAS_NUM_THREADS=1")

# The unit tier: small pieces against known values (quantiles, CSV tables
# and their text cells, summary.toml, signals, PETSc error checks, library
# threads, Eqs. 13-14, the size map, least squares, the covariance, the
# error estimator).
foreach(case quantiles csv csv_text summary signals petsc threads laws size_map
        least_squares covariance identifiability estimator)
  add_test(NAME unit.${case} COMMAND test_units "[${case}]")
endforeach()
add_test(NAME unit.csvcompare
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/test_csvcompare.py)

# Reproducibility (issue 19): each command's reduced scene run twice, with
# OPENBLAS_NUM_THREADS=1 and =2 (liquepipe pins its BLAS to one thread, so
# the results must not depend on it), every table compared bit for bit
# outside the wall-time columns (tests/check_repro.py). They must fail
# against a -DLIQUEPIPE_PERTURB=ON build (README, "Reproducibility").
set(REPRO ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/check_repro.py --liquepipe $<TARGET_FILE:liquepipe>)
add_test(NAME repro.run_flotation COMMAND ${REPRO} --command run
  --scene ${CMAKE_CURRENT_SOURCE_DIR}/scenes/flotation_mpi.toml
  --work ${CMAKE_CURRENT_BINARY_DIR}/repro_run_flotation --compare pipe.csv)
add_test(NAME repro.run_dragging COMMAND ${REPRO} --command run
  --scene ${CMAKE_CURRENT_SOURCE_DIR}/scenes/dragging_mpi.toml
  --work ${CMAKE_CURRENT_BINARY_DIR}/repro_run_dragging --compare pipe.csv)
# One mesh on 2 ranks: the partition, MUMPS's ordering and its root are made
# deterministic, but MUMPS assembles contribution blocks in the order they
# arrive, so about 1 run pair in 4 differs by ~1e-14 in the forces (and
# ~1e-11 in remesh_jump, a difference of two forces): not bit for bit, so
# not a repro.* test; 1e-8 here (README, "Reproducibility").
add_test(NAME mpi.run_to_run COMMAND ${REPRO} --command run --launcher "${MPIRUN}" --rtol 1e-8
  --scene ${CMAKE_CURRENT_SOURCE_DIR}/scenes/dragging_mpi.toml
  --work ${CMAKE_CURRENT_BINARY_DIR}/mpi_run_to_run --compare pipe.csv)
add_test(NAME repro.drag_adaptive COMMAND ${REPRO} --command drag
  --scene ${PROJECT_SOURCE_DIR}/demos/drag/box40_bi100.toml
  --work ${CMAKE_CURRENT_BINARY_DIR}/repro_drag_adaptive --compare drag.csv --compare levels.csv)
add_test(NAME repro.consolidate COMMAND ${REPRO} --command consolidate
  --scene ${PROJECT_SOURCE_DIR}/demos/consolidation/horsten2016_sample2.toml
  --work ${CMAKE_CURRENT_BINARY_DIR}/repro_consolidate --compare isochrones.csv
  --compare timeseries.csv --compare dissipation.csv)
add_test(NAME repro.plane COMMAND ${REPRO} --command consolidate
  --scene ${CMAKE_CURRENT_SOURCE_DIR}/scenes/plane_reduced.toml
  --work ${CMAKE_CURRENT_BINARY_DIR}/repro_plane --compare probes.csv
  --compare dissipation.csv --compare maps.csv)
add_test(NAME repro.study COMMAND ${REPRO} --command study --launcher "${MPIRUN}"
  --scene ${CMAKE_CURRENT_SOURCE_DIR}/scenes/repro_study.toml
  --work ${CMAKE_CURRENT_BINARY_DIR}/repro_study --compare study.csv
  --compare "case_*/pipe.csv")
add_test(NAME repro.calibrate COMMAND ${REPRO} --command calibrate --launcher "${MPIRUN}"
  --scene ${CMAKE_CURRENT_SOURCE_DIR}/scenes/repro_calibration.toml --expect-exit 3
  --work ${CMAKE_CURRENT_BINARY_DIR}/repro_calibrate --compare fit.csv
  --compare calibration.csv --compare "runs/*/pipe.csv")

# A sanitizer build (-DLIQUEPIPE_SANITIZE=address,undefined): a reduced scene
# of every command and the unit tests under the sanitizers; a report of
# either fails the test (tests/run_clean.py). README, "Sanitizer build".
if(LIQUEPIPE_SANITIZE)
  set(CLEAN ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/run_clean.py)
  set(SAN_OUT ${CMAKE_CURRENT_BINARY_DIR}/sanitize)
  add_test(NAME sanitize.unit COMMAND ${CLEAN} -- $<TARGET_FILE:test_units>)
  add_test(NAME sanitize.consolidate COMMAND ${CLEAN} --out ${SAN_OUT}/consolidate --
    $<TARGET_FILE:liquepipe> consolidate
    ${PROJECT_SOURCE_DIR}/demos/consolidation/horsten2016_sample2.toml --no-plots --quiet)
  add_test(NAME sanitize.drag COMMAND ${CLEAN} --out ${SAN_OUT}/drag --
    $<TARGET_FILE:liquepipe> drag ${PROJECT_SOURCE_DIR}/demos/drag/box40_bi100.toml
    --no-plots --quiet)
  add_test(NAME sanitize.run_flotation COMMAND ${CLEAN} --out ${SAN_OUT}/run_flotation --
    $<TARGET_FILE:liquepipe> run ${CMAKE_CURRENT_SOURCE_DIR}/scenes/flotation_mpi.toml
    --no-plots --quiet)
  add_test(NAME sanitize.run_dragging COMMAND ${CLEAN} --out ${SAN_OUT}/run_dragging --
    $<TARGET_FILE:liquepipe> run ${CMAKE_CURRENT_SOURCE_DIR}/scenes/dragging_mpi.toml
    --no-plots --quiet)
  add_test(NAME sanitize.drag_exact COMMAND ${CLEAN} --out ${SAN_OUT}/drag_exact --
    $<TARGET_FILE:liquepipe> drag ${CMAKE_CURRENT_SOURCE_DIR}/scenes/drag_mpi_exact.toml
    --no-plots --quiet)
  add_test(NAME sanitize.drag_interior_point COMMAND ${CLEAN} --out ${SAN_OUT}/drag_interior_point --
    $<TARGET_FILE:liquepipe> drag ${CMAKE_CURRENT_SOURCE_DIR}/scenes/drag_mpi_interior_point.toml
    --no-plots --quiet)
  add_test(NAME sanitize.study COMMAND ${CLEAN} --out ${SAN_OUT}/study --
    $<TARGET_FILE:liquepipe> study ${CMAKE_CURRENT_SOURCE_DIR}/scenes/repro_study.toml
    --no-plots --quiet)
  add_test(NAME sanitize.calibrate COMMAND ${CLEAN} --expect-exit 3 --out ${SAN_OUT}/calibrate --
    $<TARGET_FILE:liquepipe> calibrate ${CMAKE_CURRENT_SOURCE_DIR}/scenes/repro_calibration.toml
    --no-plots --quiet)
  add_test(NAME sanitize.restart COMMAND ${CLEAN} --expect-exit 143 --out ${SAN_OUT}/restart --
    $<TARGET_FILE:liquepipe> run ${CMAKE_CURRENT_SOURCE_DIR}/scenes/flotation_mpi.toml
    --no-plots --quiet --stop-after-steps 5)
  add_test(NAME sanitize.plane COMMAND ${CLEAN} --out ${SAN_OUT}/plane --
    $<TARGET_FILE:liquepipe> consolidate ${CMAKE_CURRENT_SOURCE_DIR}/scenes/plane_reduced.toml
    --no-plots --quiet)
  add_test(NAME sanitize.plane_unit COMMAND ${CLEAN} -- $<TARGET_FILE:test_plane_consolidation>
    "[plane_flux]")
  # The plane model coupled to run: transport, a regeneration, the zones.
  add_test(NAME sanitize.plane_run COMMAND ${CLEAN} --out ${SAN_OUT}/plane_run --
    $<TARGET_FILE:liquepipe> run ${CMAKE_CURRENT_SOURCE_DIR}/scenes/plane_flotation_mpi.toml
    --no-plots --quiet)
  add_test(NAME sanitize.trench COMMAND ${CLEAN} -- $<TARGET_FILE:test_trench> "[trench]")
  # The pipeline: driven sections, the beam, the gathers, beam.xdmf.
  add_test(NAME sanitize.pipeline COMMAND ${CLEAN} --out ${SAN_OUT}/pipeline --
    $<TARGET_FILE:liquepipe> pipeline ${CMAKE_CURRENT_SOURCE_DIR}/scenes/pipeline_mpi.toml
    --no-plots --quiet)
  add_test(NAME sanitize.beam COMMAND ${CLEAN} -- $<TARGET_FILE:test_beam>)
  set_tests_properties(sanitize.unit sanitize.consolidate sanitize.drag sanitize.run_flotation
    sanitize.run_dragging sanitize.drag_exact sanitize.drag_interior_point sanitize.study
    sanitize.calibrate sanitize.restart
    sanitize.plane sanitize.plane_unit sanitize.plane_run sanitize.trench sanitize.pipeline
    sanitize.beam PROPERTIES LABELS sanitize TIMEOUT 1800
    ENVIRONMENT "ASAN_OPTIONS=detect_leaks=1:fast_unwind_on_malloc=0;LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/lsan.supp:print_suppressions=0;UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1")
endif()

# Test tiers and time limits. tier(<test> <seconds> <labels>): <seconds> is
# the time measured on a 2-core machine (README, "Tests"); the TIMEOUT is 3x
# that (6x for mpi tests), at least 20 s (process and mpirun start-up
# dominate the shortest).
#   unit     small pieces against known values; the whole tier < 60 s
#   physics  solvers against analytic or published values
#   cli      the commands as a user runs them: errors, signals, restarts,
#            locks, ParaView, reproducibility
#   mpi      anything under mpirun
#   full     full-size cases (not in CI: ctest -L full)
function(tier name seconds)
  math(EXPR limit "3 * ${seconds}")
  # mpirun -np 2 on two cores: under `ctest -j2` another test shares them,
  # and oversubscribed ranks slow down by more than 2x (measured:
  # plane.trench_mpi 8 s alone, > 24 s beside a physics test).
  if("mpi" IN_LIST ARGN)
    math(EXPR limit "6 * ${seconds}")
  endif()
  if(limit LESS 20)
    set(limit 20)
  endif()
  if(TEST ${name})
    set_tests_properties(${name} PROPERTIES LABELS "${ARGN}" TIMEOUT ${limit})
    # Open MPI's singletons share one session-directory tree under /tmp, and
    # one that ends removes it while another creates its own: orte_init
    # fails ("A call to mkdir was unable to create the desired directory",
    # seen once in cli.fuzz_scenes under ctest -j2; open-mpi/ompi#8510).
    # A tree per test; the processes of one test run one after another.
    set(session ${CMAKE_BINARY_DIR}/ompi/${name})
    file(MAKE_DIRECTORY ${session})
    set_property(TEST ${name} APPEND PROPERTY ENVIRONMENT "OMPI_MCA_orte_tmpdir_base=${session}")
    # A flow Jacobian declared symmetric (L D L^T) that is not falls back to
    # LU with this warning: a slower run, so a failed test (NewtonSystem);
    # unit.newton_system provokes it on purpose.
    if(NOT name STREQUAL "unit.newton_system")
      set_tests_properties(${name} PROPERTIES FAIL_REGULAR_EXPRESSION "Jacobian is not symmetric")
    endif()
  endif()
endfunction()
tier(unit.quantiles 1 unit)
tier(unit.csv 1 unit)
tier(unit.signals 1 unit)
tier(unit.petsc 1 unit)
tier(unit.threads 1 unit)
tier(unit.laws 1 unit)
tier(unit.size_map 1 unit)
tier(unit.csvcompare 1 unit)
tier(unit.csv_text 1 unit)
tier(unit.summary 1 unit)
tier(unit.least_squares 1 unit)
tier(unit.covariance 1 unit)
tier(unit.identifiability 1 unit)
tier(unit.estimator 1 unit)
tier(consolidation.eq13 1 unit)
tier(dragging.table 1 unit)
tier(dragging.transfer 1 unit)
tier(plane.zones_layout 1 unit)
tier(rheology.fields 2 unit)
tier(flotation.history 7 unit)
tier(meshing.size_bound 2 unit)
tier(unit.newton_system 2 unit)

tier(consolidation.terzaghi 1 physics)
tier(plane.transport 10 physics)
tier(plane.trench 5 physics)
tier(plane.regeneration_drained 7 physics)
tier(cli.signals 5 cli)
tier(dragging.rheology_change_plane 20 physics)
tier(plane.regeneration_trench 12 physics)
tier(consolidation.terzaghi_order 3 physics)
tier(consolidation.scenes 2 physics)
tier(consolidation.refinement 10 physics)
tier(flow.hydrostatics 2 physics)
tier(flow.annulus 2 physics)
tier(flow.plastic_limit 8 physics)
tier(flow.continuation 6 physics)
tier(flow.adaptivity 25 physics)
tier(flow.adaptivity_scatter 25 physics)
tier(flow.verify 25 physics)
tier(interior.verify 25 physics)
tier(flotation.verify 15 physics)
tier(exact.plastic_limit 12 physics)
tier(beam.statics 1 unit)
tier(beam.oracle 1 unit)
tier(beam.input 1 unit)
tier(beam.foundation 1 unit)
tier(beam.large 1 unit)
tier(pipeline.oracle 30 physics)
tier(pipeline.consistency 30 physics)
tier(pipeline.mpi 30 mpi cli)
tier(pipeline.mpi_group 30 mpi cli)
tier(pipeline.input 5 cli)
tier(pipeline.stop 15 cli)
tier(pipeline.paraview 25 cli mpi)
tier(interior.plastic_limit 15 physics)
tier(interior.iterations 25 physics)
tier(interior.runs 25 physics)
tier(interior.xdmf_fields 5 cli)
tier(interior.limits 8 cli)
tier(exact.yield 12 physics)
tier(exact.pipe3 12 physics)
tier(flotation.newtonian 3 physics)
tier(flotation.yield 7 physics)
tier(flotation.mass 5 physics)
tier(flotation.remesh 6 physics)
tier(flotation.pipe3 7 physics)
tier(flotation.refinement 40 physics)
tier(flotation.full_tank 5 physics)
tier(dragging.rigid_lid 2 physics)
tier(dragging.newtonian 8 physics)
tier(dragging.remeshing 16 physics)
tier(dragging.enhanced 8 physics)
tier(calibration.recovery 45 physics mpi)
tier(calibration.noise 45 physics mpi)
tier(calibration.fresh 55 physics mpi)

tier(consolidation.bounded 2 cli)
tier(cli.bad_scenes 5 cli)
tier(cli.bad_drag_scenes 9 cli)
tier(cli.bad_run_scenes 9 cli)
tier(cli.accepted_scenes 6 cli)
tier(cli.bad_trench_scenes 4 cli)
tier(cli.bad_plane_dragging_scenes 2 cli)
tier(cli.bad_dragging_scenes 8 cli)
tier(cli.run_lock 14 cli)
tier(cli.fuzz_scenes 60 cli)
tier(cli.fuzz_scenes_newer 60 cli)
tier(flotation.staggered_cli 1 cli)
tier(flotation.failed_solve 2 cli)
tier(run.restart 5 cli)
tier(plane.restart 5 cli)
tier(run.restart_exact 5 cli)
tier(run.restart_interior_point 12 cli)
tier(run.restart_interior_point_rest 5 cli)
tier(drag.interrupt 5 cli)
tier(calibration.bad 4 cli)
tier(flotation.paraview 10 cli)
tier(drag.paraview 5 cli)
tier(consolidation.paraview 6 cli)
tier(plane.paraview 6 cli)
tier(dragging.paraview 8 cli)
tier(repro.run_flotation 8 cli)
tier(repro.run_dragging 8 cli)
tier(repro.drag_adaptive 8 cli)
tier(repro.consolidate 4 cli)
tier(repro.plane 4 cli)

tier(consolidation.mpi 6 mpi)
tier(plane.uniform 8 physics)
tier(plane.uniform_scenes 6 physics cli)
tier(plane.analytic 10 physics)
tier(plane.flux 10 physics)
tier(plane.mpi 4 mpi)
tier(plane.flotation_mpi 6 mpi)
tier(plane.trench_mpi 8 mpi)
tier(cli.bad_plane_scenes 5 cli)
tier(flow.mpi 7 mpi)
tier(flow.mpi_adaptive 6 mpi)
tier(exact.mpi 5 mpi)
tier(interior.mpi 5 mpi)
tier(flotation.mpi 6 mpi)
tier(dragging.mpi 13 mpi)
tier(dragging.transfer_mpi 3 mpi)
tier(run.restart_mpi 8 cli mpi)
tier(study.mpi 21 cli mpi)
tier(flotation.paraview_mpi 12 cli mpi)
tier(mpi.run_to_run 10 cli mpi)
tier(repro.study 12 cli mpi)
tier(repro.calibrate 30 cli mpi)

tier(flow.plastic_limit_full 240 full)
# 3D Stokes sphere (issue 38): drag against Haberman & Sayre's exact value.
add_test(NAME flow3d.sphere_shell COMMAND test_sphere_stokes "[sphere_shell]")
add_test(NAME flow3d.sphere_shell_refinement_full COMMAND test_sphere_stokes "[sphere_shell_refinement]")
set_tests_properties(flow3d.sphere_shell flow3d.sphere_shell_refinement_full PROPERTIES ENVIRONMENT "OPENBLAS_NUM_THREADS=1")
tier(flow3d.sphere_shell 15 physics)
tier(flow3d.sphere_shell_refinement_full 80 full)
# The Krylov solver (FGMRES + Schur fieldsplit, GAMG on the velocity block):
# equal to the direct one (GAMG and BoomerAMG), iterations flat over meshes.
add_test(NAME flow3d.sphere_shell_iterative COMMAND test_sphere_stokes "[sphere_shell_iterative]")
add_test(NAME flow3d.sphere_shell_iterations COMMAND test_sphere_stokes "[sphere_shell_iterations]")

# The pipe in a box (issue 38): the plane-strain limit against the 2D
# solver, iterative against direct, Krylov iterations over refinements,
# two ranks against one, refused geometry.
add_test(NAME flow3d.box_plane_strain COMMAND test_box_flow "[plane_strain]")
add_test(NAME flow3d.box_iterative COMMAND test_box_flow "[iterative]")
add_test(NAME flow3d.box_iterations COMMAND test_box_flow "[iterations]")
add_test(NAME flow3d.box_bad_input COMMAND test_box_flow "[bad_input]")
add_test(NAME flow3d.box_fallback COMMAND test_box_flow "[fallback]")
add_test(NAME flow3d.box_mpi COMMAND sh -c "${MPIRUN} $<TARGET_FILE:test_box_flow> [mpi]")
add_test(NAME flow3d.box_plane_strain_alg2 COMMAND test_box_flow "[plane_strain_alg2]")
add_test(NAME flow3d.box_alg2_iterative COMMAND test_box_flow "[alg2_iterative]")
add_test(NAME flow3d.box_alg2_iterations COMMAND test_box_flow "[alg2_iterations]")
add_test(NAME flow3d.box_symmetry COMMAND test_box_flow "[symmetry]")
add_test(NAME flow3d.box_iterative_full COMMAND test_box_flow "[iterative_full]")
add_test(NAME flow3d.box_alg2_iterative_full COMMAND test_box_flow "[alg2_iterative_full]")
add_test(NAME flow3d.box_iterations_full COMMAND test_box_flow "[iterations_full]")
set_tests_properties(flow3d.sphere_shell_iterative flow3d.sphere_shell_iterations
  flow3d.box_plane_strain flow3d.box_iterative flow3d.box_iterations flow3d.box_bad_input
  flow3d.box_fallback flow3d.box_plane_strain_alg2 flow3d.box_alg2_iterative
  flow3d.box_alg2_iterations flow3d.box_symmetry
  flow3d.box_mpi flow3d.box_iterative_full flow3d.box_alg2_iterative_full flow3d.box_iterations_full
  PROPERTIES ENVIRONMENT "OPENBLAS_NUM_THREADS=1")
# The 3D scenes as a user runs them: the plane-strain slab against the 2D
# Towhata scene, and refused 3D input.
add_test(NAME flow3d.plane_strain_scene
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/check_box_run.py
          --liquepipe $<TARGET_FILE:liquepipe> --work ${CMAKE_CURRENT_BINARY_DIR}/box_run
          --scene3d ${PROJECT_SOURCE_DIR}/demos/three_d/plane_strain_check.toml
          --scene2d ${PROJECT_SOURCE_DIR}/demos/dragging/towhata_8mms.toml compare)
add_test(NAME flow3d.plane_strain_scene_alg2
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/check_box_run.py
          --liquepipe $<TARGET_FILE:liquepipe> --work ${CMAKE_CURRENT_BINARY_DIR}/box_run_alg2
          --scene3d ${PROJECT_SOURCE_DIR}/demos/three_d/plane_strain_check.toml
          --scene2d ${PROJECT_SOURCE_DIR}/demos/dragging/towhata_8mms.toml
          --method augmented_lagrangian compare)
add_test(NAME flow3d.bad_box_scenes
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/check_box_run.py
          --liquepipe $<TARGET_FILE:liquepipe> --work ${CMAKE_CURRENT_BINARY_DIR}/bad_box_scenes
          --scene3d ${PROJECT_SOURCE_DIR}/demos/three_d/plane_strain_check.toml
          --scene2d ${PROJECT_SOURCE_DIR}/demos/dragging/towhata_8mms.toml bad)
tier(flow3d.plane_strain_scene 24 physics)
tier(flow3d.bad_box_scenes 4 cli)
tier(flow3d.plane_strain_scene_alg2 9 physics)
tier(flow3d.box_plane_strain_alg2 12 physics)
tier(flow3d.box_alg2_iterative 75 physics)
tier(flow3d.box_alg2_iterations 75 physics)
tier(flow3d.box_symmetry 40 physics)
tier(flow3d.sphere_shell_iterative 6 physics)
tier(flow3d.sphere_shell_iterations 7 physics)
tier(flow3d.box_plane_strain 12 physics)
tier(flow3d.box_iterative 20 physics)
tier(flow3d.box_iterations 15 physics)
tier(flow3d.box_bad_input 1 unit)
tier(flow3d.box_fallback 5 physics)
tier(flow3d.box_mpi 40 mpi)
tier(flow3d.box_iterative_full 400 full)
tier(flow3d.box_alg2_iterative_full 900 full)
tier(flow3d.box_iterations_full 900 full)
tier(exact.plastic_limit_full 700 full)
tier(interior.iterations_full 600 full)
tier(pipeline.oracle_full 300 full)
tier(exact.refinement_full 240 full)
tier(flotation.refinement_full 300 full)
tier(dragging.remeshing_full 60 full)
tier(plane.trench_refinement_full 100 full)
tier(cli.fuzz_scenes_full 3600 full)

# Layering enforced by the build (issue 20): the consolidation module's
# include tree holds its own floor and those below, so an upward include does
# not compile. Two object libraries outside `all`, built by the tests.
foreach(probe upward control)
  add_library(layering_${probe} OBJECT EXCLUDE_FROM_ALL layering/${probe}.cpp)
  target_include_directories(layering_${probe} PRIVATE ${CMAKE_BINARY_DIR}/layers/consolidation)
  target_link_libraries(layering_${probe} PRIVATE liquepipe_consolidation)
endforeach()
add_test(NAME layering.upward_include
  COMMAND ${CMAKE_COMMAND} --build ${CMAKE_BINARY_DIR} --target layering_upward)
set_tests_properties(layering.upward_include PROPERTIES
  PASS_REGULAR_EXPRESSION "pipe/PipeMotion.h: No such file or directory")
add_test(NAME layering.control
  COMMAND ${CMAKE_COMMAND} --build ${CMAKE_BINARY_DIR} --target layering_control)
tier(layering.upward_include 5 unit)
tier(layering.control 10 unit)
# No function over 150 lines in src/ or meshing/ (issue 37): the checker
# checks itself on generated sources first, so it cannot pass by finding none.
add_test(NAME layering.function_length
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/check_function_length.py
          --source ${CMAKE_SOURCE_DIR} --max-lines 150
          --work ${CMAKE_CURRENT_BINARY_DIR}/function_length)
tier(layering.function_length 5 unit)

# `cmake --install` into a fresh prefix, used as a user would (no source
# path): the installed program runs pipe 3 with its plots, and a program of
# one's own builds on the installed modules through find_package(liquepipe).
add_test(NAME install.prefix
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/check_install.py
          --build ${PROJECT_BINARY_DIR} --version ${PROJECT_VERSION}
          --work ${CMAKE_CURRENT_BINARY_DIR}/install_prefix)
tier(install.prefix 40 cli)
