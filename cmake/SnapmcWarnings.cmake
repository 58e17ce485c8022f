# snapmc_set_warnings(TARGET): the project's warning flags.
function(snapmc_set_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion)
  if(SNAPMC_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()

# Declares library snapmc_<name> (alias snapmc::<name>) from <dir>/src/*.cpp with public headers in
# <dir>/include, installed and exported.
function(snapmc_add_module name)
  file(GLOB_RECURSE _srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
  add_library(snapmc_${name} ${_srcs} ${ARGN})
  add_library(snapmc::${name} ALIAS snapmc_${name})
  set_target_properties(snapmc_${name} PROPERTIES EXPORT_NAME ${name} POSITION_INDEPENDENT_CODE ON)
  target_include_directories(snapmc_${name} PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_compile_features(snapmc_${name} PUBLIC cxx_std_20)
  snapmc_set_warnings(snapmc_${name})
  install(TARGETS snapmc_${name} EXPORT snapmcTargets
    ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
  install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
endfunction()
