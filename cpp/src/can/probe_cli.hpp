#pragma once
// serpentine-can probe (probe_cli.cpp): scan the bus, print each drive, say whether it is ready.

#include "cli.hpp"

namespace serpentine::can {

namespace exit_code {
/// probe: a node of the plan or of --nodes is absent or unfit for serpentine.
inline constexpr int drive_unfit = 4;
}  // namespace exit_code

/// Adds `serpentine-can probe --bus BUS [--plan PLAN | --nodes LIST] [--sdo-timeout-ms MS]`.
void add_probe_command(CLI::App& app, Command& chosen);

}  // namespace serpentine::can
