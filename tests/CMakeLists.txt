find_package(Catch2 REQUIRED)

add_executable(test_consolidation test_main.cpp test_consolidation.cpp)
target_link_libraries(test_consolidation PRIVATE liquepipe_core Catch2::Catch2)
target_compile_definitions(test_consolidation PRIVATE
  LIQUEPIPE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(test_flow test_main.cpp test_flow.cpp)
target_link_libraries(test_flow PRIVATE liquepipe_core Catch2::Catch2)
target_compile_definitions(test_flow PRIVATE
  LIQUEPIPE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(test_exact_yield test_main.cpp test_exact_yield.cpp)
target_link_libraries(test_exact_yield PRIVATE liquepipe_core Catch2::Catch2)
target_compile_definitions(test_exact_yield PRIVATE
  LIQUEPIPE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_executable(test_flotation test_main.cpp test_flotation.cpp)
target_link_libraries(test_flotation PRIVATE liquepipe_core Catch2::Catch2)

add_executable(test_adaptivity test_main.cpp test_adaptivity.cpp)
target_link_libraries(test_adaptivity PRIVATE liquepipe_core Catch2::Catch2)
target_compile_definitions(test_adaptivity PRIVATE
  LIQUEPIPE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(test_dragging test_main.cpp test_dragging.cpp)
target_link_libraries(test_dragging PRIVATE liquepipe_core Catch2::Catch2)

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

# Bingham flow around a pipe (paper Eqs. 1-3, 8)
add_test(NAME flow.hydrostatics COMMAND test_flow "[hydrostatics]")
add_test(NAME flow.annulus COMMAND test_flow "[annulus]")
add_test(NAME flow.plastic_limit COMMAND test_flow "[plastic]")
add_test(NAME flow.continuation COMMAND test_flow "[continuation]")
add_test(NAME rheology.fields COMMAND test_flow "[rheology]")
add_test(NAME meshing.size_bound COMMAND test_flow "[meshing]")
add_test(NAME flow.plastic_limit_full COMMAND test_flow "[plastic]")
set_tests_properties(flow.plastic_limit_full PROPERTIES LABELS full
  ENVIRONMENT "LIQUEPIPE_FULL=1")
# Meshes where the error is, Newton that starts close (issue 9)
add_test(NAME flow.adaptivity COMMAND test_adaptivity "[adaptivity]")
add_test(NAME flow.verify
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/check_verify.py
          --liquepipe $<TARGET_FILE:liquepipe>
          --scene ${PROJECT_SOURCE_DIR}/demos/drag/plastic_limit.toml
          --work ${CMAKE_CURRENT_BINARY_DIR}/verify)
set_tests_properties(flow.verify PROPERTIES ENVIRONMENT "OPENBLAS_NUM_THREADS=1")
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
# Exact yield: the augmented-Lagrangian flow solver (issue 10)
add_test(NAME exact.plastic_limit COMMAND test_exact_yield "[plastic]")
add_test(NAME exact.plastic_limit_full COMMAND test_exact_yield "[plastic]")
set_tests_properties(exact.plastic_limit_full PROPERTIES LABELS full
  ENVIRONMENT "LIQUEPIPE_FULL=1")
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
set_tests_properties(exact.refinement_full PROPERTIES LABELS full)
add_test(NAME exact.mpi
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/compare_mpi.py
          --liquepipe $<TARGET_FILE:liquepipe> --mpirun "${MPIRUN}"
          --scene ${CMAKE_CURRENT_SOURCE_DIR}/scenes/drag_mpi_exact.toml
          --work ${CMAKE_CURRENT_BINARY_DIR}/mpi_drag_exact --rtol 1e-8
          --columns Fx,Fy,F_drag,dissipation,newton_iterations
          drag drag.csv)
set_tests_properties(exact.mpi PROPERTIES ENVIRONMENT "OPENBLAS_NUM_THREADS=1")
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
          --set coupling.scheme=\"staggered\" --set output.xdmf=false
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
add_test(NAME cli.bad_run_scenes
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/check_bad_scenes.py
          --liquepipe $<TARGET_FILE:liquepipe> --command run
          --good ${PROJECT_SOURCE_DIR}/demos/flotation/pipe3.toml
          --work ${CMAKE_CURRENT_BINARY_DIR}/bad_run_scenes)
# Mesh and time-step refinement of pipe 3 (about 4 minutes: label full).
add_test(NAME flotation.refinement_full
  COMMAND ${PY} ${PROJECT_SOURCE_DIR}/scripts/convergence_flotation.py
          ${PROJECT_SOURCE_DIR}/demos/flotation/pipe3.toml
          --liquepipe $<TARGET_FILE:liquepipe> --work ${CMAKE_CURRENT_BINARY_DIR}/refinement
          --mesh 24 48 96 --tolerance 8e-5 2e-5 5e-6 --check --max-error 0.01)
set_tests_properties(flotation.refinement_full PROPERTIES LABELS full)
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
  set_tests_properties(flotation.paraview flotation.paraview_mpi drag.paraview
    consolidation.paraview PROPERTIES ENVIRONMENT "OPENBLAS_NUM_THREADS=1")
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
set_tests_properties(dragging.remeshing_full PROPERTIES LABELS full)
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
set_tests_properties(run.restart run.restart_mpi run.restart_exact
  PROPERTIES ENVIRONMENT "OPENBLAS_NUM_THREADS=1")

# Scene fuzzing (issue 11): every leaf key of short consolidate, drag and run
# scenes deleted, non-finite, huge, negative, zero, mistyped or misspelt; each
# must be refused naming the key, or run with finite results; never a crash
# or a hang (tests/fuzz_scenes.py). CI: a deterministic sample of about 20
# cases per command; `ctest -L full`: all ~750 cases.
add_test(NAME cli.fuzz_scenes
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_scenes.py
          --liquepipe $<TARGET_FILE:liquepipe> --sample 20 --timeout 30
          --work ${CMAKE_CURRENT_BINARY_DIR}/fuzz_scenes
          --report ${CMAKE_CURRENT_BINARY_DIR}/fuzz_scenes.md)
add_test(NAME cli.fuzz_scenes_full
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_scenes.py
          --liquepipe $<TARGET_FILE:liquepipe> --timeout 120
          --work ${CMAKE_CURRENT_BINARY_DIR}/fuzz_scenes_full
          --report ${CMAKE_CURRENT_BINARY_DIR}/fuzz_scenes_full.md)
set_tests_properties(cli.fuzz_scenes PROPERTIES TIMEOUT 900
  ENVIRONMENT "OPENBLAS_NUM_THREADS=1")
set_tests_properties(cli.fuzz_scenes_full PROPERTIES LABELS full TIMEOUT 3600
  ENVIRONMENT "OPENBLAS_NUM_THREADS=1")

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
  set_tests_properties(calibration.${case} PROPERTIES TIMEOUT 900
    ENVIRONMENT "OPENBLAS_NUM_THREADS=1")
endforeach()

# drag on SIGTERM / SIGINT: the cases done are committed, exit 128 + signal.
add_test(NAME drag.interrupt
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/check_drag_interrupt.py
          --liquepipe $<TARGET_FILE:liquepipe>
          --scene ${CMAKE_CURRENT_SOURCE_DIR}/scenes/drag_mpi.toml
          --work ${CMAKE_CURRENT_BINARY_DIR}/drag_interrupt)
set_tests_properties(drag.interrupt PROPERTIES ENVIRONMENT "OPENBLAS_NUM_THREADS=1")
