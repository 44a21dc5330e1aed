# Finds exshade's dependencies (all from Debian 12 packages; scripts/setup.sh installs them).
# Order matters: config-mode packages first, then OpenVDB's Find module (docs/ARCHITECTURE.md, "Toolchain facts").
find_package(Threads REQUIRED)
find_package(TBB CONFIG REQUIRED)
find_package(Imath CONFIG REQUIRED)
find_package(OpenEXR CONFIG REQUIRED)
find_package(OpenImageIO CONFIG REQUIRED)
find_package(glm CONFIG REQUIRED)
find_package(ZLIB REQUIRED)
find_package(PNG REQUIRED)
find_package(nlohmann_json CONFIG REQUIRED)
find_package(CLI11 CONFIG REQUIRED) # libcli11-dev: header-only, /usr/share/cmake/CLI11
find_package(MPI REQUIRED COMPONENTS CXX) # libopenmpi-dev: the distributed prep (lib/distributed)
# libcpp-httplib-dev: a compiled library; its .pc carries the feature macros it was built with
# (OpenSSL, zlib, Brotli), which every file including httplib.h must define alike
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)

list(APPEND CMAKE_MODULE_PATH /usr/lib/x86_64-linux-gnu/cmake/OpenVDB)
find_package(OpenVDB REQUIRED COMPONENTS openvdb nanovdb)

# OpenImageIO's exported target names /usr/include/opencv4, which exists only with OpenCV.
foreach(prop INTERFACE_INCLUDE_DIRECTORIES INTERFACE_SYSTEM_INCLUDE_DIRECTORIES)
  get_target_property(dirs OpenImageIO::OpenImageIO ${prop})
  if(dirs)
    list(FILTER dirs EXCLUDE REGEX "opencv4")
    set_target_properties(OpenImageIO::OpenImageIO PROPERTIES ${prop} "${dirs}")
  endif()
endforeach()

# NIfTI (libnifti2-dev) and teem (libteem-dev) ship broken CMake configs: find them by hand.
find_path(NIFTI_INCLUDE_DIR nifti1_io.h PATH_SUFFIXES nifti REQUIRED)
find_library(NIFTI_IO_LIBRARY niftiio REQUIRED)
find_library(NIFTI_ZNZ_LIBRARY znz REQUIRED)
add_library(exshade_nifti INTERFACE)
target_include_directories(exshade_nifti SYSTEM INTERFACE ${NIFTI_INCLUDE_DIR})
target_link_libraries(exshade_nifti INTERFACE ${NIFTI_IO_LIBRARY} ${NIFTI_ZNZ_LIBRARY} ZLIB::ZLIB m)

find_path(TEEM_INCLUDE_DIR teem/nrrd.h REQUIRED)
find_library(TEEM_LIBRARY teem PATHS /usr/lib REQUIRED)
add_library(exshade_teem INTERFACE)
target_include_directories(exshade_teem SYSTEM INTERFACE ${TEEM_INCLUDE_DIR})
target_link_libraries(exshade_teem INTERFACE ${TEEM_LIBRARY})
