#pragma once
// Internal to the runtime: FSRL_SIMD_CLONES gives a function an AVX2 clone beside the default
// one on x86-64, picked at load time where the CPU has AVX2 (else SSE2); elsewhere the code
// compiles to the build's baseline (NEON on arm64, SSE2 on i686: the toolchain files in
// cmake/toolchains/). The runtime is compiled without floating-point contraction, so every clone
// and every architecture computes the same bits (IEEE multiply, then add; no FMA).
// GCC only: clang 14 (Debian 12's) names a cloned function's entry so that no other file can
// call it.
#if defined(__x86_64__) && !defined(__clang__)
#define FSRL_SIMD_CLONES __attribute__((target_clones("avx2", "default")))
#else
#define FSRL_SIMD_CLONES
#endif
