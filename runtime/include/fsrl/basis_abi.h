/* fsrl basis-function plugin ABI, version 1.0. See docs/plugin-abi.md.
 *
 * A plugin is a shared library that exports exactly one entry symbol, FSRL_BASIS_ENTRY_SYMBOL,
 * a function returning a pointer to a static, immutable fsrl_basis_plugin. Only C types cross
 * this boundary; a plugin must never let a C++ exception or a longjmp escape.
 *
 * Coordinates: a 1-D kernel is evaluated at x = (s - c) / delta, the distance of the state value s
 * from the centre c in units of the centre spacing delta. The shape parameters (sigma and the
 * support width, also in units of delta) come from the model file.
 *
 * Compatibility: the host refuses a plugin whose abi_major differs from its own. Minor versions
 * only append fields to fsrl_basis_plugin; the host reads a field only if struct_size covers it.
 */
#ifndef FSRL_BASIS_ABI_H_
#define FSRL_BASIS_ABI_H_

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define FSRL_BASIS_ABI_MAJOR 1
#define FSRL_BASIS_ABI_MINOR 0
#define FSRL_BASIS_ENTRY_SYMBOL "fsrl_basis_plugin_entry"

/* Shape parameters of a kernel, in units of the centre spacing delta. */
typedef struct fsrl_basis_shape {
  double sigma; /* width parameter of Gaussian-like kernels (the paper: 0.5) */
  double width; /* full support width for finite-support kernels (the paper: 3.0) */
} fsrl_basis_shape;

typedef struct fsrl_basis_plugin {
  uint32_t struct_size;       /* sizeof(fsrl_basis_plugin) as the plugin was compiled      */
  uint16_t abi_major;         /* FSRL_BASIS_ABI_MAJOR the plugin was compiled against       */
  uint16_t abi_minor;         /* FSRL_BASIS_ABI_MINOR the plugin was compiled against       */
  const char* kernel_name;    /* required: [a-z0-9_]+, matched against the model's kernel    */
  const char* kernel_version; /* required: free text, e.g. "1.0.0", recorded in provenance  */

  /* Required. Support radius in units of delta: the kernel is exactly 0 for |x| >= radius.
   * Returns INFINITY for a kernel with full support (the classical Gaussian RBF). Must be
   * positive and must not depend on anything but the shape. */
  double (*support_radius)(const fsrl_basis_shape* shape);

  /* Required. Batched evaluation: out[i] = k(x[i]) for i < n. Must be a pure function of its
   * inputs, thread-safe, real-time safe (no allocation, no locks, no I/O), with k(0) = 1,
   * 0 <= k(x) <= 1 and k(x) = 0 for |x| >= radius. Returns 0 on success, non-zero on failure. */
  int (*evaluate)(const fsrl_basis_shape* shape, const double* x, double* out, size_t n);
} fsrl_basis_plugin;

/* The size of the ABI 1.0 descriptor (40 bytes on LP64 such as x86-64 and arm64, 24 on ILP32
 * such as i686): the least struct_size a host accepts.
 * A later minor version appends fields, so its struct_size is larger; the host must not compare
 * struct_size with its own sizeof(fsrl_basis_plugin), or it would refuse every older plugin. */
#define FSRL_BASIS_PLUGIN_SIZE_1_0 \
  (offsetof(fsrl_basis_plugin, evaluate) + sizeof(((const fsrl_basis_plugin*)0)->evaluate))

/* The entry symbol's type. Plugins define it with FSRL_BASIS_EXPORT. */
typedef const fsrl_basis_plugin* (*fsrl_basis_entry_fn)(void);

#if defined(__GNUC__)
#define FSRL_BASIS_EXPORT __attribute__((visibility("default")))
#else
#define FSRL_BASIS_EXPORT
#endif

#ifdef __cplusplus
} /* extern "C" */
#include <cstddef>
static_assert(offsetof(fsrl_basis_plugin, struct_size) == 0, "ABI 1: struct_size comes first");
static_assert(offsetof(fsrl_basis_plugin, kernel_name) == 8, "ABI 1 layout is frozen");
// Four pointers after the 8-byte header, in the platform's C layout (LP64: 32, ILP32: 20).
static_assert(offsetof(fsrl_basis_plugin, evaluate) == 8 + 3 * sizeof(void*), "ABI 1 layout is frozen");
static_assert(sizeof(fsrl_basis_plugin) >= FSRL_BASIS_PLUGIN_SIZE_1_0, "fields are only appended");
#endif

#endif /* FSRL_BASIS_ABI_H_ */
