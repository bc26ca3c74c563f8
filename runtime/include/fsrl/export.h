/* FSRL_API marks what the runtime library exports: its documented C++ and C API. Everything
 * else in libfsrl_runtime.so is hidden (built with -fvisibility=hidden, and a version script
 * keeps template instantiations of the standard library local); tests/runtime/exported_symbols
 * checks the list. C and C++. */
#ifndef FSRL_EXPORT_H_
#define FSRL_EXPORT_H_

#if defined(__GNUC__)
#define FSRL_API __attribute__((visibility("default")))
#else
#define FSRL_API
#endif

#endif /* FSRL_EXPORT_H_ */
