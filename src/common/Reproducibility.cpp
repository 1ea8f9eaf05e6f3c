#include "common/Reproducibility.h"

#include <cstdlib>
#include <dlfcn.h>
#include <random>
#include <stdexcept>
#include <string>

namespace liquepipe
{
namespace
{
// Looked up at run time: the BLAS behind libblas.so.3 is chosen by Debian's
// alternatives (OpenBLAS pthread, OpenBLAS serial, reference), and only
// OpenBLAS has these symbols.
using set_fn = void (*)(int);
using get_fn = int (*)();

int blas_threads_now()
{
  if (auto get = reinterpret_cast<get_fn>(dlsym(RTLD_DEFAULT, "openblas_get_num_threads")))
    return get();
  return 0;
}
} // namespace

int set_blas_threads(int threads)
{
  const int before = blas_threads_now();
  if (auto set = reinterpret_cast<set_fn>(dlsym(RTLD_DEFAULT, "openblas_set_num_threads")))
    set(threads);
  return before;
}

int pin_library_threads()
{
  int threads = 1;
  if (const char* v = std::getenv("LIQUEPIPE_BLAS_THREADS"))
  {
    char* end = nullptr;
    const long n = std::strtol(v, &end, 10);
    if (end == v or *end != '\0' or n < 1 or n > 1024)
      throw std::runtime_error("environment variable LIQUEPIPE_BLAS_THREADS = '"
                               + std::string(v)
                               + "': expected a whole number of threads in [1, 1024]");
    threads = int(n);
  }
  set_blas_threads(threads);
  // An OpenMP runtime pulled in by a dependency (none in Debian 12's MUMPS,
  // but a user's PETSc may differ) gets the same count.
  if (auto omp = reinterpret_cast<set_fn>(dlsym(RTLD_DEFAULT, "omp_set_num_threads")))
    omp(threads);
  return blas_threads_now();
}

#ifdef LIQUEPIPE_PERTURB
bool perturbed_build() { return true; }
void perturb_for_testing(std::span<double> values)
{
  static std::mt19937_64 engine{std::random_device{}()};
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (double& v : values)
    v *= 1 + 1e-13 * u(engine);
}
#else
bool perturbed_build() { return false; }
void perturb_for_testing(std::span<double>) {}
#endif

} // namespace liquepipe
