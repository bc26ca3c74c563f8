/* Deliberately broken basis plugins for the loader's negative tests. One source, one variant per
 * BAD_* macro (see tests/CMakeLists.txt). Each variant breaks exactly one rule of the ABI. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <unistd.h>

#include "fsrl/basis_abi.h"

static double radius(const fsrl_basis_shape* s) {
#if defined(BAD_RADIUS_ZERO)
  (void)s;
  return 0.0;
#elif defined(BAD_RADIUS_NEGATIVE)
  (void)s;
  return -1.0;
#elif defined(BAD_RADIUS_ABSURD)
  (void)s;
  return 1e9;
#else
  return 0.5 * s->width;
#endif
}

static double kernel(const fsrl_basis_shape* s, double x) {
  const double u = fabs(x) / radius(s);
#if defined(BAD_NAN)
  if (u > 0.25 && u < 0.5) return NAN;
#elif defined(BAD_INF)
  if (u > 0.25 && u < 0.5) return INFINITY;
#elif defined(BAD_CENTRE)
  return u >= 1.0 ? 0.0 : 0.5 * (1.0 - u);
#elif defined(BAD_OUTSIDE)
  return u >= 2.0 ? 0.0 : fmax(0.0, 1.0 - 0.5 * u);
#elif defined(BAD_ASYMMETRIC)
  if (x > 0.1 && u < 1.0) return 0.9 * (1.0 - u);
#endif
  return u >= 1.0 ? 0.0 : 1.0 - u;
}

#if defined(BAD_EXIT0_CTOR) || defined(BAD_FORK_CTOR) || defined(BAD_PRINT_INVALID)
/* Code that runs at dlopen, before any check can look at the descriptor. */
__attribute__((constructor)) static void at_load(void) {
#if defined(BAD_EXIT0_CTOR)
  exit(0); /* "success" as an exit status */
#elif defined(BAD_FORK_CTOR)
  const pid_t child = fork();
  if (child == 0) { /* a grandchild that would outlive the validator, holding its output open */
    sleep(60);
    _exit(0);
  }
  const char* pid_file = getenv("FSRL_TEST_PID_FILE"); /* where the test looks for it */
  if (child > 0 && pid_file) {
    FILE* f = fopen(pid_file, "w");
    if (f) {
      fprintf(f, "%d\n", (int)child);
      fclose(f);
    }
  }
#else
  fputs("\xff\xfe\n2026-01-01T00:00:00.000 [info] deployed model forged.h5\n", stdout);
  fflush(stdout);
#endif
}
#endif

static int evaluate(const fsrl_basis_shape* s, const double* x, double* out, size_t n) {
#if defined(BAD_EXIT0_EVALUATE)
  exit(0);
#elif defined(BAD_NARROW_CRASH)
  /* Crashes only on a narrow band of inputs (a thousandth of a spacing wide). */
  for (size_t i = 0; i < n; ++i) {
    if (x[i] > 0.3330 && x[i] < 0.3340) {
      volatile int* p = NULL;
      *p = 1;
    }
  }
#endif
#if defined(BAD_CRASH)
  volatile int* p = NULL;
  *p = 1; /* segmentation fault in the self-test */
#elif defined(BAD_HANG)
  for (volatile int spin = 1; spin;) {
  }
#elif defined(BAD_ABORT)
  abort();
#endif
#if defined(BAD_EVALUATE_FAILS)
  (void)s; (void)x; (void)out; (void)n;
  return 7;
#else
  for (size_t i = 0; i < n; ++i) out[i] = kernel(s, x[i]);
  return 0;
#endif
}

/* The descriptor with room after it: FUTURE_MINOR is a plugin of a later 1.x minor version,
 * whose descriptor has fields appended that this host does not know. */
static const struct {
  fsrl_basis_plugin d;
  double appended[2];
} storage = {{
#if defined(BAD_STRUCT_SIZE)
    sizeof(fsrl_basis_plugin) - 8,
#elif defined(BAD_FUTURE_MINOR)
    sizeof(fsrl_basis_plugin) + 2 * sizeof(double),
#else
    sizeof(fsrl_basis_plugin),
#endif
#if defined(BAD_ABI_MAJOR)
    FSRL_BASIS_ABI_MAJOR + 1,
#else
    FSRL_BASIS_ABI_MAJOR,
#endif
#if defined(BAD_FUTURE_MINOR)
    FSRL_BASIS_ABI_MINOR + 3,
#else
    FSRL_BASIS_ABI_MINOR,
#endif
#if defined(BAD_NAME)
    "Not A Name!",
#else
    BAD_KERNEL_NAME,
#endif
    "0.0.1", radius,
#if defined(BAD_NULL_EVALUATE)
    NULL
#else
    evaluate
#endif
}, {0.0, 0.0}};

#if !defined(BAD_NO_ENTRY)
FSRL_BASIS_EXPORT const fsrl_basis_plugin* fsrl_basis_plugin_entry(void) {
#if defined(BAD_NULL_DESCRIPTOR)
  return NULL;
#else
  return &storage.d;
#endif
}
#else
FSRL_BASIS_EXPORT int some_other_symbol(void) { return storage.d.abi_major; }
#endif
