// liquepipe — what makes a run give the same numbers every time: the BLAS
// thread count pinned, and (in a test build only) a deliberate perturbation
// that the reproducibility tests must catch.
#pragma once

#include <span>

namespace liquepipe
{

/// @brief Pin the threads of the process's numerical libraries before any
/// solve: OpenBLAS (inside MUMPS's dense kernels) and OpenMP runtimes that
/// are present. The count is LIQUEPIPE_BLAS_THREADS from the environment,
/// default 1; OPENBLAS_NUM_THREADS is overridden.
///
/// Why: MUMPS's factors, and with them every solution, change in the last
/// bits with the number of BLAS threads (OpenBLAS splits its blocks
/// differently), and an adaptive mesh sequence or a step controller turns
/// such a difference into a different mesh or step (the plastic-limit
/// adaptive drag ended on another mesh: demos/drag/README.md). With one
/// thread a run
/// is bit-identical from run to run whatever the user's environment; on the
/// 2D problems of liquepipe a second BLAS thread gains little (README,
/// "Reproducibility") and under mpirun the ranks already use the cores.
/// @return the number of BLAS threads in use (0 if no OpenBLAS was found)
int pin_library_threads();

/// @brief Set the number of OpenBLAS threads now (a test's way to measure
/// how much a result depends on it). @return the previous count (0 if no
/// OpenBLAS is loaded)
int set_blas_threads(int threads);

/// @brief In a build configured with -DLIQUEPIPE_PERTURB=ON: multiply every
/// entry of `values` by (1 + 1e-13 u), u uniform in [-1, 1) from a
/// non-deterministic source, so that two runs of the same scene differ in
/// the last digits. In a normal build: nothing. Used on every linear
/// solve's result (NewtonSystem) to show that the repro.* tests fail when a
/// run is not reproducible.
void perturb_for_testing(std::span<double> values);

/// True in a -DLIQUEPIPE_PERTURB=ON build.
bool perturbed_build();

} // namespace liquepipe
