// Per-step cost of the geometric follow-the-leader planner (issue 3, bench/README.md).
//
//   planner_bench [--sections 6,10,100,1000] [--length 185] [--step 0.005] [--yaw 1e-4]
//                 [--repeats 31] [--growth-steps 100000] [--growth-sections 10]
//                 [--growth-lengths 185] [--follow NAME FILE STEP]... [--json]
//
// Measurements, each a median over repeated batches timed with std::chrono::steady_clock:
//   sections  per-step time of steer_relative for every N, the tip yawing +-yaw rad on
//             alternate steps (the path leaves the rail axis at once, so every joint's sphere
//             search meets real, non-collinear segments), and of advance (on the rail axis);
//   growth    per-step time of a planner that has taken `growth-steps` steps against a fresh one,
//             in alternate batches (so other load falls on both alike): a ratio ~1 shows the step
//             does not grow with the path. With 185 mm sections the last joints have reached the
//             finely stepped path by then, where each search crosses one segment end per step;
//             with 1000 mm sections (--growth-lengths 185,1000) no joint has;
//   follow    per-step time of a whole follow(targets, step) of the points in FILE (one x,y,z
//             row per line, mm) on the prototype-shaped arm (--follow-sections, --follow-length).
//
// Every storage a step touches is reserved and written once (a dry run, then retract) before
// it is timed, as mlockall'd memory of the controller would be: page faults are not the step's.
// `python bench/run.py` builds this, runs it with --json and puts the numbers in its table.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "serpentine/planner.hpp"

namespace {

using serpentine::Manipulator;
using serpentine::Planner;
using serpentine::PlannerOptions;
using serpentine::Points;
using serpentine::StepResult;
using Clock = std::chrono::steady_clock;

struct FollowCase {
  std::string name, file;
  double step = 0.0;
};

struct Options {
  std::vector<int> sections{6, 10, 100, 1000};
  double length = 185.0;       // mm, every section
  double step = 0.005;         // mm per step: 1e5 steps stay within one arm length of the rail exit
  double yaw = 1e-4;           // rad, alternating sign
  int repeats = 31;            // timed batches per measurement
  int warmup = 3;              // untimed batches first
  int steps_budget = 1 << 14;  // steps x sections per batch (so a batch takes about the same time)
  int growth_steps = 100000;
  int growth_sections = 10;
  std::vector<double> growth_lengths{185.0};  // mm; a long arm keeps every joint on the first segment
  int growth_batch = 500;
  std::vector<FollowCase> follow;
  int follow_sections = 6;
  double follow_length = 185.0;
  bool json = false;
};

[[noreturn]] void fail(const std::string& what) {
  std::fprintf(stderr, "planner_bench: %s\n", what.c_str());
  std::exit(2);
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

double quantile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(std::lround(q * static_cast<double>(v.size() - 1)))];
}

std::vector<int> parse_ints(const std::string& text) {
  std::vector<int> out;
  std::stringstream in(text);
  for (std::string item; std::getline(in, item, ',');) out.push_back(std::stoi(item));
  if (out.empty()) fail("--sections: expected a comma-separated list of N, got '" + text + "'");
  return out;
}

Points read_points(const std::string& file) {
  std::ifstream in(file);
  if (!in) fail(file + ": cannot open");
  std::vector<double> values;
  for (std::string line; std::getline(in, line);) {
    if (line.empty() || line[0] == '#') continue;
    std::replace(line.begin(), line.end(), ',', ' ');
    std::istringstream row(line);
    double x, y, z;
    if (!(row >> x >> y >> z)) fail(file + ": expected rows of x, y, z, got '" + line + "'");
    values.insert(values.end(), {x, y, z});
  }
  if (values.empty()) fail(file + ": no points");
  Points p(static_cast<Eigen::Index>(values.size() / 3), 3);
  std::copy(values.begin(), values.end(), p.data());
  return p;
}

/// The step a measurement repeats: steer_relative with the yaw alternating in sign, or advance.
struct Stepper {
  bool zigzag = true;
  double yaw = 0.0, step = 0.0;
  double sign = 1.0;
  StepResult operator()(Planner& p) noexcept {
    if (!zigzag) return p.advance(step);
    sign = -sign;
    return p.steer_relative(sign * yaw, 0.0, step);
  }
};

/// ns per step of `batches` consecutive batches of `steps` steps each.
std::vector<double> time_batches(Planner& p, Stepper& stepper, int batches, int steps) {
  std::vector<double> ns(static_cast<std::size_t>(batches));
  int refused = 0;
  StepResult last;
  for (int b = 0; b < batches; ++b) {
    const auto start = Clock::now();
    for (int s = 0; s < steps; ++s) {
      const StepResult r = stepper(p);
      if (!r.ok()) ++refused, last = r;
    }
    const auto stop = Clock::now();
    ns[static_cast<std::size_t>(b)] =
        std::chrono::duration<double, std::nano>(stop - start).count() / static_cast<double>(steps);
  }
  if (refused) fail(std::to_string(refused) + " steps refused, the last: " + serpentine::describe(last));
  return ns;
}

PlannerOptions capacity_for(int steps) {
  const auto n = static_cast<std::size_t>(steps) + 16;
  return {n, n, false};
}

/// A dry run of `steps` steps, then back to where it began: every page the timed run writes is
/// resident. The stepper is a copy, so the timed run repeats the same steps.
void prefault(Planner& p, Stepper stepper, int steps) {
  for (int s = 0; s < steps; ++s) {
    const StepResult r = stepper(p);
    if (!r.ok()) fail("dry run refused: " + serpentine::describe(r));
  }
  const StepResult r = p.retract(steps);
  if (!r.ok()) fail("retract refused: " + serpentine::describe(r));
}

struct SectionsResult {
  int n = 0, batch = 0;
  double zigzag_median = 0, zigzag_p10 = 0, zigzag_p90 = 0, advance_median = 0;
};

SectionsResult measure_sections(const Options& o, int n) {
  SectionsResult out;
  out.n = n;
  out.batch = std::max(16, o.steps_budget / n);
  const int total = (o.warmup + o.repeats) * out.batch;
  const Manipulator m = Manipulator::uniform(n, o.length);
  for (const bool zigzag : {true, false}) {
    Planner p(m, capacity_for(total));
    Stepper stepper{zigzag, o.yaw, o.step};
    prefault(p, stepper, total);
    time_batches(p, stepper, o.warmup, out.batch);
    const std::vector<double> ns = time_batches(p, stepper, o.repeats, out.batch);
    if (zigzag) {
      out.zigzag_median = median(ns);
      out.zigzag_p10 = quantile(ns, 0.1);
      out.zigzag_p90 = quantile(ns, 0.9);
    } else {
      out.advance_median = median(ns);
    }
  }
  return out;
}

struct GrowthResult {
  int n = 0, batch = 0, early_batches = 0, late_from = 0;
  double length = 0, early = 0, late = 0;
};

/// A fresh planner against one that has taken growth_steps steps, both steering alike, timed in
/// alternate batches so that whatever else the machine does falls on both alike.
GrowthResult measure_growth(const Options& o, double length) {
  GrowthResult out;
  out.n = o.growth_sections;
  out.length = length;
  out.batch = o.growth_batch;
  out.early_batches = o.repeats;
  out.late_from = o.growth_steps;
  const int timed = (1 + o.repeats) * o.growth_batch;  // one warm-up batch each
  const Manipulator m = Manipulator::uniform(o.growth_sections, length);
  Planner fresh(m, capacity_for(timed)), grown(m, capacity_for(o.growth_steps + timed));
  Stepper at_start{true, o.yaw, o.step}, after{true, o.yaw, o.step};
  prefault(fresh, at_start, timed);
  for (int s = 0; s < o.growth_steps; ++s)
    if (!after(grown).ok()) fail("growth: step " + std::to_string(s) + " refused");
  prefault(grown, after, timed);
  std::vector<double> early, late;
  for (int b = 0; b <= o.repeats; ++b) {
    const double e = time_batches(fresh, at_start, 1, o.growth_batch)[0];
    const double l = time_batches(grown, after, 1, o.growth_batch)[0];
    if (b > 0) early.push_back(e), late.push_back(l);
  }
  out.early = median(early);
  out.late = median(late);
  return out;
}

struct FollowResult {
  std::string name;
  int targets = 0, steps = 0;
  double median_ns_per_step = 0;
};

FollowResult measure_follow(const Options& o, const FollowCase& c) {
  const Points targets = read_points(c.file);
  FollowResult out{c.name, static_cast<int>(targets.rows())};
  const Manipulator m = Manipulator::uniform(o.follow_sections, o.follow_length);
  // Steps the follow can take at most: every leg in whole steps (docs/design.md §5.3, mode 3).
  double bound = static_cast<double>(targets.rows()) + 1.0;
  serpentine::Vec3 from = Planner(m, capacity_for(0)).tip();
  for (Eigen::Index i = 0; i < targets.rows(); ++i) {
    const serpentine::Vec3 to = targets.row(i).transpose();
    bound += std::ceil((to - from).norm() / c.step);
    from = to;
  }
  Planner probe(m, capacity_for(static_cast<int>(bound)));
  int target = 0, steps = 0;
  StepResult r = probe.follow(targets, c.step, target, steps);
  if (!r.ok())
    fail(c.name + ": follow refused at target " + std::to_string(target) + ": " + serpentine::describe(r));
  out.steps = steps;
  Planner p(m, capacity_for(steps));
  std::vector<double> ns;
  for (int k = 0; k < o.warmup + o.repeats; ++k) {
    const auto start = Clock::now();
    r = p.follow(targets, c.step, target, steps);
    const auto stop = Clock::now();
    if (!r.ok() || steps != out.steps)
      fail(c.name + ": follow differs between runs: " + serpentine::describe(r));
    if (k >= o.warmup) ns.push_back(std::chrono::duration<double, std::nano>(stop - start).count() / steps);
    p.retract(steps);  // back to the start; the untimed first runs have faulted the storage in
  }
  out.median_ns_per_step = median(ns);
  return out;
}

Options parse(int argc, char** argv) {
  Options o;
  const auto value = [&](int& i) -> std::string {
    if (i + 1 >= argc) fail(std::string(argv[i]) + ": expected a value");
    return argv[++i];
  };
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--sections") {
      o.sections = parse_ints(value(i));
    } else if (a == "--length") {
      o.length = std::stod(value(i));
    } else if (a == "--step") {
      o.step = std::stod(value(i));
    } else if (a == "--yaw") {
      o.yaw = std::stod(value(i));
    } else if (a == "--repeats") {
      o.repeats = std::max(3, std::stoi(value(i)));
    } else if (a == "--growth-steps") {
      o.growth_steps = std::max(0, std::stoi(value(i)));
    } else if (a == "--growth-sections") {
      o.growth_sections = std::stoi(value(i));
    } else if (a == "--growth-lengths") {
      o.growth_lengths.clear();
      std::stringstream in(value(i));
      for (std::string item; std::getline(in, item, ',');) o.growth_lengths.push_back(std::stod(item));
      if (o.growth_lengths.empty()) fail("--growth-lengths: expected a comma-separated list of mm");
    } else if (a == "--follow") {
      FollowCase c;
      c.name = value(i);
      c.file = value(i);
      c.step = std::stod(value(i));
      o.follow.push_back(c);
    } else if (a == "--follow-sections") {
      o.follow_sections = std::stoi(value(i));
    } else if (a == "--follow-length") {
      o.follow_length = std::stod(value(i));
    } else if (a == "--json") {
      o.json = true;
    } else if (a == "-h" || a == "--help") {
      std::puts(
          "planner_bench [--sections 6,10,100,1000] [--length 185] [--step 0.005] [--yaw 1e-4]\n"
          "              [--repeats 31] [--growth-steps 100000] [--growth-sections 10] [--growth-lengths "
          "185]\n"
          "              [--follow NAME FILE STEP]... [--follow-sections 6] [--follow-length 185] [--json]");
      std::exit(0);
    } else {
      fail("unknown option '" + a + "' (see --help)");
    }
  }
  return o;
}

const char* compiler() {
#if defined(__clang__) || !defined(__GNUC__)
  return __VERSION__;
#else
  return "GCC " __VERSION__;
#endif
}

bool assertions_on() {
#ifdef NDEBUG
  return false;
#else
  return true;
#endif
}

bool optimised() {
#ifdef __OPTIMIZE__
  return true;
#else
  return false;
#endif
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  try {
    o = parse(argc, argv);
  } catch (const std::exception& e) {  // std::stoi / std::stod on a malformed value
    fail(std::string("malformed option value (") + e.what() + "); see --help");
  }
  if (assertions_on() || !optimised())
    std::fprintf(stderr, "planner_bench: warning: not an optimised release build (-O3 -DNDEBUG)\n");

  std::vector<SectionsResult> sections;
  for (const int n : o.sections) sections.push_back(measure_sections(o, n));
  std::vector<GrowthResult> growth;
  for (const double length : o.growth_lengths) growth.push_back(measure_growth(o, length));
  std::vector<FollowResult> follow;
  for (const FollowCase& c : o.follow) follow.push_back(measure_follow(o, c));

  if (!o.json) {
    std::printf("steer_relative (+-%g rad yaw), %g mm steps, %d batches: ns per step\n", o.yaw, o.step,
                o.repeats);
    for (const auto& s : sections)
      std::printf("  N = %4d  %10.1f ns  (%6.2f ns/section; p10 %.1f, p90 %.1f; advance %.1f ns)\n", s.n,
                  s.zigzag_median, s.zigzag_median / s.n, s.zigzag_p10, s.zigzag_p90, s.advance_median);
    for (const auto& g : growth)
      std::printf("N = %d, L = %g mm, after %d steps of path: %.1f ns vs %.1f ns at the start (ratio %.3f)\n",
                  g.n, g.length, g.late_from, g.late, g.early, g.late / g.early);
    for (const auto& f : follow)
      std::printf("follow %s: %d targets, %d steps, %.1f ns per step\n", f.name.c_str(), f.targets, f.steps,
                  f.median_ns_per_step);
    return 0;
  }
  std::printf("{\n  \"build\": {\"compiler\": \"%s\", \"optimised\": %s, \"assertions\": %s},\n", compiler(),
              optimised() ? "true" : "false", assertions_on() ? "true" : "false");
  std::printf(
      "  \"settings\": {\"length_mm\": %.17g, \"step_mm\": %.17g, \"yaw_rad\": %.17g, \"repeats\": %d},\n",
      o.length, o.step, o.yaw, o.repeats);
  std::printf("  \"sections\": [");
  for (std::size_t i = 0; i < sections.size(); ++i) {
    const auto& s = sections[i];
    std::printf(
        "%s\n    {\"n\": %d, \"batch_steps\": %d, \"steer_ns\": %.6g, \"steer_p10_ns\": %.6g, "
        "\"steer_p90_ns\": %.6g, \"advance_ns\": %.6g}",
        i ? "," : "", s.n, s.batch, s.zigzag_median, s.zigzag_p10, s.zigzag_p90, s.advance_median);
  }
  std::printf("\n  ],\n  \"growth\": [");
  for (std::size_t i = 0; i < growth.size(); ++i) {
    const auto& g = growth[i];
    std::printf(
        "%s\n    {\"n\": %d, \"length_mm\": %.17g, \"batch_steps\": %d, \"batches\": %d, "
        "\"late_from_step\": %d, \"early_ns\": %.6g, \"late_ns\": %.6g}",
        i ? "," : "", g.n, g.length, g.batch, g.early_batches, g.late_from, g.early, g.late);
  }
  std::printf("\n  ],\n");
  std::printf("  \"follow\": [");
  for (std::size_t i = 0; i < follow.size(); ++i) {
    const auto& f = follow[i];
    std::printf("%s\n    {\"name\": \"%s\", \"targets\": %d, \"steps\": %d, \"ns_per_step\": %.6g}",
                i ? "," : "", f.name.c_str(), f.targets, f.steps, f.median_ns_per_step);
  }
  std::printf("\n  ]\n}\n");
  return 0;
}
