// serpentine-can check PLAN: validates a plan file and summarises it (exit 0, or 1 with the line
// and field at fault).

#include <CLI/CLI.hpp>
#include <cstdio>
#include <memory>

#include "cli.hpp"
#include "sha256.hpp"

namespace serpentine::can {

namespace {

int command_check(const std::string& path) {
  std::string text;
  Plan plan;
  if (!load_plan(path, text, plan)) return exit_code::error;
  const Manipulator& m = plan.manipulator;
  double total = 0, longest = 0;
  int longest_step = 0;
  for (int s = 0; s < plan.steps(); ++s) {
    total += plan.duration[s];
    if (plan.duration[s] > longest) longest = plan.duration[s], longest_step = s;
  }
  std::printf("plan          %s\n", path.c_str());
  std::printf("sha256        %s\n", sha256_hex(text).c_str());
  std::printf("format        %s %d: valid\n", plan_format_name, plan.version);
  std::printf("manipulator   %d sections, %d axes, node ids", m.sections(), m.axes());
  for (int a = 0; a < m.axes(); ++a) std::printf(" %d", m.node_id[a]);
  std::printf("\nsteps         %d (step 0 = the start), motion %.3f s, longest step %d (%.6f s)\n",
              plan.steps(), total, longest_step, longest);
  std::printf("end tolerance %.6f s\n", plan.limits.end_tolerance);
  if (plan.motion == PlanMotion::continuous)
    std::printf("motion        continuous, %.3f s (SYNC %.0f ms), stop-and-go %.3f s\n", plan.motion_duration,
                plan.stream.period * 1e3, total);
  else
    std::printf("motion        stop-and-go, %.3f s\n", plan.motion_duration);
  std::printf("%4s %5s %12s %12s %12s %12s %9s %9s\n", "axis", "node", "min target", "max target",
              "min limit", "max limit", "v used %", "a used %");
  for (int a = 0; a < m.axes(); ++a) {
    const auto column = plan.target.col(a);
    const double v = 100.0 * plan.velocity.col(a).maxCoeff() / plan.limits.max_velocity[a];
    const double acc = 100.0 * plan.acceleration.col(a).maxCoeff() / plan.limits.max_acceleration[a];
    std::printf("%4d %5d %12lld %12lld %12lld %12lld %9.1f %9.1f\n", a, m.node_id[a],
                static_cast<long long>(column.minCoeff()), static_cast<long long>(column.maxCoeff()),
                static_cast<long long>(plan.limits.min_position[a]),
                static_cast<long long>(plan.limits.max_position[a]), v, acc);
  }
  return exit_code::ok;
}

}  // namespace

void add_check_command(CLI::App& app, Command& chosen) {
  CLI::App* check = app.add_subcommand("check", "validate a plan and summarise it (exit 0 or 1)");
  auto path = std::make_shared<std::string>();
  check->add_option("PLAN", *path, "the plan file (serpentine-plan 1 or 2)")->type_name("")->required();
  check->callback([&chosen, path] { chosen = [path] { return command_check(*path); }; });
}

}  // namespace serpentine::can
