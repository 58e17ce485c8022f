// snapmc: the command-line front end. It only wires: parse arguments, call the libraries, print.
#include <cstdio>
#include <exception>

#include <fmt/format.h>

#include "commands.hpp"

int main(int argc, char** argv) {
  CLI::App app{"snapmc: extended ('-','=','+') isosurface lookup tables for convex cells and the SnapMC\n"
               "quality isosurface mesher (Raman & Wenger 2008)."};
  app.set_version_flag("--version", std::string("snapmc ") + SNAPMC_VERSION);
  app.require_subcommand(1);
  snapmc::cli::add_table_commands(app);
  snapmc::cli::add_mesh_command(app);
  snapmc::cli::add_info_command(app);
  snapmc::cli::add_quality_commands(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const snapmc::cli::ExitStatus& s) {
    return s.code;
  } catch (const std::exception& e) {
    // Every library error (bad file, bad argument) arrives here as one line.
    std::fflush(stdout);
    fmt::print(stderr, "snapmc: error: {}\n", e.what());
    return 1;
  }
  return 0;
}
