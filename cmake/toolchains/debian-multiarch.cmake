# Shared by the cross toolchain files: Debian installs a foreign architecture's libraries beside
# the host's (/usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}); headers of architecture-independent
# packages (Eigen, CLI11, nlohmann_json) are the host's. Programs come from the host.
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
# pkg-config (libsodium) reads the target's .pc files only.
set(ENV{PKG_CONFIG_LIBDIR} "/usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/pkgconfig:/usr/share/pkgconfig")
