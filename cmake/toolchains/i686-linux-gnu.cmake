# 32-bit x86 (i686, the NAO V4/V5's Atom) Linux with Debian's cross compiler
# (crossbuild-essential-i386) and multiarch libraries (libhdf5-103-1:i386, ...): docs/robots.md.
#   cmake -S . -B build-i386 -DCMAKE_TOOLCHAIN_FILE=cmake/toolchains/i686-linux-gnu.cmake
# Tests run under qemu-user (CMAKE_CROSSCOMPILING_EMULATOR). SSE2 arithmetic, not the x87's
# 80-bit registers: the same bits as x86-64 and arm64 (every Atom has SSE2).
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR i686)
set(CMAKE_C_COMPILER i686-linux-gnu-gcc)
set(CMAKE_CXX_COMPILER i686-linux-gnu-g++)
set(CMAKE_LIBRARY_ARCHITECTURE i386-linux-gnu)
set(CMAKE_C_FLAGS_INIT "-msse2 -mfpmath=sse")
set(CMAKE_CXX_FLAGS_INIT "-msse2 -mfpmath=sse")
set(CMAKE_CROSSCOMPILING_EMULATOR qemu-i386 CACHE STRING "runs the target's programs here")
include(${CMAKE_CURRENT_LIST_DIR}/debian-multiarch.cmake)
