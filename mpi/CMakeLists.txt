# MPI meshing of regular volumes (mesh_mpi.hpp): each rank its slab, one output file written
# collectively. Built when MPI is found (SNAPMC_WITH_MPI).
snapmc_add_module(mpi)
target_link_libraries(snapmc_mpi PUBLIC snapmc_mesher snapmc_formats MPI::MPI_CXX PRIVATE fmt::fmt)
