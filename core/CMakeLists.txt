# The plain data every module shares (Volume, SurfaceMesh, UnstructuredGrid, cells::Cell,
# tablegen::IsoTable, the Label vocabulary, VTK vertex-order maps): header-only, no algorithms.
add_library(snapmc_core INTERFACE)
add_library(snapmc::core ALIAS snapmc_core)
set_target_properties(snapmc_core PROPERTIES EXPORT_NAME core)
target_include_directories(snapmc_core INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_features(snapmc_core INTERFACE cxx_std_20)
install(TARGETS snapmc_core EXPORT snapmcTargets)
install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
