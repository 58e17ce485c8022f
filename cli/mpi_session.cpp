// MpiSession (mpi_session.hpp) and the run's process counts: MPI when built with it and started
// by a launcher, nothing otherwise.
#include "mpi_session.hpp"

#include <sched.h>

#include <algorithm>
#include <cstdlib>
#include <thread>
#include <string>

#include "mesh_args.hpp"

#ifdef SNAPMC_HAVE_MPI
#include <mpi.h>

#include <snapmc/mpi/mesh_mpi.hpp>
#endif

namespace snapmc::cli {
namespace {

int g_size = 0;  // 0: no MPI
int g_rank = 0;
int g_local = 1;  // processes on this machine

/// Whether a launcher started this process: OpenMPI's mpirun, PMIx (OpenMPI 4+, Slurm) and
/// MPICH's hydra each set their own variable.
bool started_by_launcher() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_SIZE", "PMI_RANK"})
    if (std::getenv(v)) return true;
  return false;
}

}  // namespace

MpiSession::MpiSession([[maybe_unused]] int& argc, [[maybe_unused]] char**& argv) {
#ifdef SNAPMC_HAVE_MPI
  if (!started_by_launcher()) return;
  int provided = 0;
  // Only the main thread calls MPI; TBB's workers never do.
  MPI_Init_thread(&argc, &argv, MPI_THREAD_FUNNELED, &provided);
  MPI_Comm_size(MPI_COMM_WORLD, &g_size);
  MPI_Comm_rank(MPI_COMM_WORLD, &g_rank);
  MPI_Comm node;  // the processes sharing this machine's memory, whatever the launcher
  MPI_Comm_split_type(MPI_COMM_WORLD, MPI_COMM_TYPE_SHARED, g_rank, MPI_INFO_NULL, &node);
  MPI_Comm_size(node, &g_local);
  MPI_Comm_free(&node);
#endif
}

MpiSession::~MpiSession() {
#ifdef SNAPMC_HAVE_MPI
  if (g_size > 0) MPI_Finalize();
#endif
}

int mpi_processes() { return g_size; }
int mpi_rank() { return g_rank; }

int mpi_threads_per_process() {
  const int hw = std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  int share = std::max(1, hw / mpi_local_processes());
  // mpirun binds each process to a core by default: more threads than its cores only slow it
  cpu_set_t set;
  if (sched_getaffinity(0, sizeof set, &set) == 0) share = std::min(share, std::max(1, CPU_COUNT(&set)));
  return share;
}

int mpi_local_processes() { return g_local; }

void run_on_every_process(const std::function<void()>& step) {
#ifdef SNAPMC_HAVE_MPI
  if (g_size > 1) {
    mpi::agree(MPI_COMM_WORLD, step);
    return;
  }
#endif
  step();
}

void abort_other_processes([[maybe_unused]] const std::exception& e) {
#ifdef SNAPMC_HAVE_MPI
  // an agreed Failure: every process has it and returns; anything else may have left the others
  // waiting in a collective this one will never reach
  if (g_size > 1 && !dynamic_cast<const mpi::Failure*>(&e)) MPI_Abort(MPI_COMM_WORLD, 1);
#endif
}

}  // namespace snapmc::cli
