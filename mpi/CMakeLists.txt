# MPI meshing of regular volumes (mesh_mpi.hpp): each rank its slab, one output file written
# collectively. Built when MPI is found (SNAPMC_WITH_MPI).
snapmc_add_module(mpi)
target_link_libraries(snapmc_mpi PUBLIC snapmc_mesher snapmc_formats MPI::MPI_C PRIVATE fmt::fmt)
# The C API only: OpenMPI's and MPICH's mpi.h would otherwise pull in their deprecated C++ bindings.
target_compile_definitions(snapmc_mpi PUBLIC OMPI_SKIP_MPICXX=1 MPICH_SKIP_MPICXX=1)
