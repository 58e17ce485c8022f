# The catalogue tables are generated at build time by the generator itself and compiled in. The
# emitter is the mesher's own tool: it alone knows the compiled-in layout (src/builtin_tables_data.hpp).
add_executable(snapmc_emit_builtin_tables tools/emit_builtin_tables.cpp)
target_link_libraries(snapmc_emit_builtin_tables PRIVATE snapmc_tablegen fmt::fmt)
snapmc_set_warnings(snapmc_emit_builtin_tables)
set(_builtin ${CMAKE_CURRENT_BINARY_DIR}/builtin_tables_data.cpp)
add_custom_command(OUTPUT ${_builtin}
  COMMAND snapmc_emit_builtin_tables ${_builtin}
  DEPENDS snapmc_emit_builtin_tables
  COMMENT "Generating the compiled-in isosurface tables"
  VERBATIM)
snapmc_add_module(mesher ${_builtin})
target_include_directories(snapmc_mesher PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(snapmc_mesher PUBLIC snapmc_core PRIVATE TBB::tbb)
