cmake_minimum_required(VERSION 3.25)
project(snapmc VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Extended ('-','=','+') isosurface lookup tables for convex cells and the SnapMC quality mesher")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(SNAPMC_BUILD_TESTS "Build the GoogleTest suites" ON)
option(SNAPMC_BUILD_BENCH "Build the benchmarks" ON)
option(SNAPMC_WERROR "Treat warnings as errors" OFF)
option(SNAPMC_WITH_MPI "Build the MPI mesher (mpi/) and an MPI-aware snapmc when MPI is found" ON)
option(SNAPMC_BUILD_PYTHON "Build the snapmc Python package (python/) when Python 3 with NumPy and pybind11 are found" ON)

include(GNUInstallDirs)
include(cmake/SnapmcWarnings.cmake)

find_package(CGAL 5.4 REQUIRED)
find_package(Boost 1.74 REQUIRED)
find_package(fmt REQUIRED)
find_package(TBB REQUIRED)
find_package(ZLIB REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(Threads REQUIRED)

add_subdirectory(core)
add_subdirectory(hull)
add_subdirectory(cells)
add_subdirectory(tablegen)
add_subdirectory(formats)
add_subdirectory(mesher)
add_subdirectory(repair)
add_subdirectory(quality)
add_subdirectory(tablecache)
# ---- MPI meshing: skipped with a message when MPI is missing (Debian: libopenmpi-dev openmpi-bin)
set(SNAPMC_HAVE_MPI OFF)
if(SNAPMC_WITH_MPI)
  # the C API from C++: without MPI-2's deprecated C++ bindings
  set(MPI_CXX_SKIP_MPICXX ON CACHE BOOL "MPI without its C++ bindings")
  find_package(MPI COMPONENTS CXX)
  if(MPI_CXX_FOUND)
    set(SNAPMC_HAVE_MPI ON)
    add_subdirectory(mpi)
  else()
    message(STATUS "snapmc: MPI not found, building without the MPI mesher (apt-get install libopenmpi-dev openmpi-bin)")
  endif()
endif()
add_subdirectory(cli)
# ---- the snapmc Python package: skipped with a message when Python 3, NumPy or pybind11 is missing
if(SNAPMC_BUILD_PYTHON)
  add_subdirectory(python)
endif()

if(SNAPMC_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
if(SNAPMC_BUILD_BENCH)
  add_subdirectory(bench)
endif()

# ---- installable package: find_package(snapmc) gives snapmc::cells, snapmc::tablegen, ...
include(CMakePackageConfigHelpers)
install(EXPORT snapmcTargets NAMESPACE snapmc:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/snapmc)
configure_package_config_file(cmake/snapmcConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/snapmcConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/snapmc)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/snapmcConfigVersion.cmake
  COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/snapmcConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/snapmcConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/snapmc)
