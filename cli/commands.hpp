#pragma once
// Each subcommand registers itself on the application; main() only wires them.
#include <CLI/CLI.hpp>

namespace snapmc::cli {

/// Thrown by a subcommand that has already printed its outcome and wants this exit status.
struct ExitStatus {
  int code;
};

/// `snapmc table gen|info|verify`
void add_table_commands(CLI::App& app);
/// `snapmc mesh`
void add_mesh_command(CLI::App& app);
/// `snapmc improve`
void add_improve_command(CLI::App& app);
/// `snapmc info`
void add_info_command(CLI::App& app);
/// `snapmc quality`, `snapmc repair`
void add_quality_commands(CLI::App& app);

}  // namespace snapmc::cli
