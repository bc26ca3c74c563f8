/* Helper for writing a basis plugin in a few lines: supply a scalar kernel and a support radius,
 * get the batched evaluate function and the exported entry symbol. See plugins/ for examples. */
#ifndef FSRL_BASIS_PLUGIN_DEFINE_H_
#define FSRL_BASIS_PLUGIN_DEFINE_H_

#include "fsrl/basis_abi.h"

/* On x86-64 with GCC the batched loop gets an AVX2 clone beside the baseline one, picked at load
 * time where the CPU has AVX2 (not with clang: clang 14 exports the clone's resolver from the
 * plugin). Either computes the same bits as long as the plugin is built without floating-point
 * contraction (-ffp-contract=off; plugins/CMakeLists.txt). The loop is vectorised only where the
 * compiler may evaluate both sides of a kernel's condition, e.g. under -fno-trapping-math, which
 * changes no value. */
#if defined(__x86_64__) && defined(__has_attribute) && !defined(__clang__)
#if __has_attribute(target_clones)
#define FSRL_BASIS_SIMD_CLONES __attribute__((target_clones("avx2", "default")))
#endif
#endif
#ifndef FSRL_BASIS_SIMD_CLONES
#define FSRL_BASIS_SIMD_CLONES
#endif

/* KERNEL_FN: double f(const fsrl_basis_shape*, double x), x in units of delta.
 * RADIUS_FN: double r(const fsrl_basis_shape*). */
#define FSRL_DEFINE_BASIS_PLUGIN(NAME, VERSION, RADIUS_FN, KERNEL_FN)                            \
  FSRL_BASIS_SIMD_CLONES static int fsrl_plugin_evaluate_(const fsrl_basis_shape* shape,        \
                                                          const double* x, double* out, size_t n) { \
    /* A local copy cannot alias out[], so shape-only terms are hoisted out of the loop. */     \
    const fsrl_basis_shape local = *shape;                                                      \
    for (size_t i = 0; i < n; ++i) out[i] = KERNEL_FN(&local, x[i]);                            \
    return 0;                                                                                   \
  }                                                                                             \
  static const fsrl_basis_plugin fsrl_plugin_descriptor_ = {                                    \
      sizeof(fsrl_basis_plugin), FSRL_BASIS_ABI_MAJOR, FSRL_BASIS_ABI_MINOR, NAME, VERSION,     \
      RADIUS_FN, fsrl_plugin_evaluate_};                                                        \
  FSRL_BASIS_EXPORT const fsrl_basis_plugin* fsrl_basis_plugin_entry(void) {                    \
    return &fsrl_plugin_descriptor_;                                                            \
  }

#endif /* FSRL_BASIS_PLUGIN_DEFINE_H_ */
