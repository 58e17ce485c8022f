#pragma once
// MPI for the lifetime of a `snapmc` process started by mpirun (or srun): initialised in main()
// before the arguments are parsed, finalised when main() returns. A plain `snapmc` run never
// starts MPI, so it needs no MPI runtime and pays nothing for it.
#include <exception>
#include <functional>

namespace snapmc::cli {

class MpiSession {
 public:
  MpiSession(int& argc, char**& argv);
  ~MpiSession();
  MpiSession(const MpiSession&) = delete;
  MpiSession& operator=(const MpiSession&) = delete;
};

/// This process's rank (0 without MPI): only rank 0 prints.
int mpi_rank();
/// The processes on this machine (1 without MPI): each takes its share of the cores.
int mpi_local_processes();
/// A process's default thread count under mpirun: its share of the machine's cores, and no more
/// than the cores it is bound to (OpenMPI binds each process to one core unless --bind-to none).
int mpi_threads_per_process();
/// Runs `step`; with several processes, as one agreed step (mpi::agree): if it throws on any
/// process, it throws the same error on all, so none is left waiting for the others.
void run_on_every_process(const std::function<void()>& step);
/// main()'s last resort: an error that was not agreed on (one process alone failed outside an
/// agreed step) ends every process (MPI_Abort) instead of leaving them waiting.
void abort_other_processes(const std::exception& e);

}  // namespace snapmc::cli
