# Manifold repair of a glued surface (make_manifold) and pillow removal (remove_pillows). Sees only
# the plain data (core/); internal headers live beside the sources in src/.
snapmc_add_module(repair)
target_include_directories(snapmc_repair PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(snapmc_repair PUBLIC snapmc_core PRIVATE TBB::tbb)
