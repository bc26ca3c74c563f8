# arm64 (aarch64) Linux with Debian's cross compiler (crossbuild-essential-arm64) and multiarch
# libraries (libhdf5-103-1:arm64, libsodium-dev:arm64, ...): docs/robots.md.
#   cmake -S . -B build-arm64 -DCMAKE_TOOLCHAIN_FILE=cmake/toolchains/aarch64-linux-gnu.cmake
# Tests run under qemu-user (CMAKE_CROSSCOMPILING_EMULATOR). NEON is part of the base ISA, so the
# runtime's vector code needs no flag.
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR aarch64)
set(CMAKE_C_COMPILER aarch64-linux-gnu-gcc)
set(CMAKE_CXX_COMPILER aarch64-linux-gnu-g++)
set(CMAKE_LIBRARY_ARCHITECTURE aarch64-linux-gnu)
set(CMAKE_CROSSCOMPILING_EMULATOR qemu-aarch64 CACHE STRING "runs the target's programs here")
include(${CMAKE_CURRENT_LIST_DIR}/debian-multiarch.cmake)
