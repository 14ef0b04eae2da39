#pragma once
// serpentine-can probe (probe_cli.cpp): scan the bus, print each drive, say whether it is ready.

namespace serpentine::can {

namespace exit_code {
/// probe: a node of the plan or of --nodes is absent or unfit for serpentine.
inline constexpr int drive_unfit = 4;
}  // namespace exit_code

/// `serpentine-can probe ...` (argv[1] is "probe"); returns the exit code.
int probe_main(int argc, char** argv);

}  // namespace serpentine::can
