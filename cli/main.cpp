// snapmc: the command-line front end. It only wires: parse arguments, call the libraries, print.
#include <cstdio>
#include <exception>
#include <stdexcept>
#include <string>

#include <fmt/format.h>

#include "commands.hpp"
#include "mesh_args.hpp"
#include "mpi_session.hpp"

#if defined(__GLIBC__)
#include <malloc.h>
#endif

int main(int argc, char** argv) {
#if defined(__GLIBC__)
  // A one-shot process: keep freed memory for reuse instead of handing it back. The phases of a
  // run (read, mesh, unglue, write) allocate and free arrays of tens of MB in turn; by default
  // glibc maps each afresh, and a first touch of a page is expensive under virtualisation (about
  // 10 us per 4 KiB here: --manifold's repair paid more in page faults than in work). Arrays up
  // to 32 MiB (glibc's maximum threshold) now come from a heap that is never trimmed, so a later
  // phase reuses pages an earlier one touched. Peak memory is unchanged.
  (void)mallopt(M_MMAP_THRESHOLD, 32 << 20);
  (void)mallopt(M_TRIM_THRESHOLD, 1 << 30);
#endif
  // Under mpirun every process parses the same arguments and reaches the same errors; rank 0
  // prints them.
  snapmc::cli::MpiSession mpi(argc, argv);
  const bool printer = snapmc::cli::mpi_rank() == 0;
  CLI::App app{"snapmc: extended ('-','=','+') isosurface lookup tables for convex cells and the SnapMC\n"
               "quality isosurface mesher (Raman & Wenger 2008)."};
  app.set_version_flag("--version", std::string("snapmc ") + SNAPMC_VERSION);
  app.require_subcommand(1);
  snapmc::cli::add_table_commands(app);
  snapmc::cli::add_mesh_command(app);
  snapmc::cli::add_improve_command(app);
  snapmc::cli::add_info_command(app);
  snapmc::cli::add_quality_commands(app);
  try {
    // Every process would write the same files: only the mesher divides its work among them.
    if (snapmc::cli::mpi_processes() > 1 && (argc < 2 || std::string(argv[1]) != "mesh"))
      snapmc::cli::run_on_every_process([] {  // the same verdict everywhere: agreed, nobody aborted
        throw std::invalid_argument(
            "only `snapmc mesh` (of a regular volume or a partitioned .pvtu) runs under mpirun with several processes");
      });
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return printer ? app.exit(e) : 0;  // --help, --version
    // A bad command line is an error like any other: one line naming the flag.
    std::string what = e.what();
    for (char& c : what)
      if (c == '\n') c = ' ';
    if (printer) fmt::print(stderr, "snapmc: error: {} (run with --help for more information)\n", what);
    return e.get_exit_code();
  } catch (const snapmc::cli::ExitStatus& s) {
    return s.code;
  } catch (const std::exception& e) {
    // Every library error (bad file, bad argument) arrives here as one line.
    std::fflush(stdout);
    if (printer) fmt::print(stderr, "snapmc: error: {}\n", e.what());
    snapmc::cli::abort_other_processes(e);
    return 1;
  }
  return 0;
}
