# HDF5 for a cross build (cmake/toolchains/, docs/robots.md). Debian's libhdf5-dev cannot be
# installed for two architectures at once (its headers differ: H5pubconf.h), so a cross build takes
# the target's headers from libhdf5-dev:ARCH unpacked into FSRL_TARGET_HDF5_ROOT (.ci/cross does
# `apt-get download` and `dpkg -x`) and the target's library from the multiarch package
# libhdf5-103-1:ARCH. Sets what FindHDF5 sets for the native build.
set(FSRL_TARGET_HDF5_ROOT "${CMAKE_BINARY_DIR}/target-hdf5" CACHE PATH
    "libhdf5-dev for the target architecture, unpacked (dpkg -x)")
find_path(FSRL_TARGET_HDF5_INCLUDE_DIR hdf5.h
  PATHS "${FSRL_TARGET_HDF5_ROOT}/usr/include/hdf5/serial" NO_DEFAULT_PATH NO_CMAKE_FIND_ROOT_PATH)
if(NOT FSRL_TARGET_HDF5_INCLUDE_DIR)
  message(FATAL_ERROR "no hdf5.h for the target under ${FSRL_TARGET_HDF5_ROOT}/usr/include/hdf5/serial: "
          "unpack libhdf5-dev:ARCH there (apt-get download libhdf5-dev:ARCH; dpkg -x FILE.deb DIR), "
          "or run .ci/cross")
endif()
find_library(FSRL_TARGET_HDF5_LIBRARY NAMES libhdf5_serial.so.103 hdf5_serial)
if(NOT FSRL_TARGET_HDF5_LIBRARY)
  message(FATAL_ERROR "no libhdf5_serial for ${CMAKE_LIBRARY_ARCHITECTURE}: "
          "apt-get install libhdf5-103-1:ARCH (dpkg --add-architecture ARCH first)")
endif()
set(HDF5_INCLUDE_DIRS ${FSRL_TARGET_HDF5_INCLUDE_DIR})
set(HDF5_C_LIBRARIES ${FSRL_TARGET_HDF5_LIBRARY})
set(HDF5_DEFINITIONS "")
set(HDF5_FOUND TRUE)
message(STATUS "HDF5 for ${CMAKE_LIBRARY_ARCHITECTURE}: ${FSRL_TARGET_HDF5_LIBRARY}, headers ${FSRL_TARGET_HDF5_INCLUDE_DIR}")
