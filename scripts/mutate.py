#!/usr/bin/env python3
"""Mutation testing: do the tests catch the bugs they are meant to catch?

Every mutant in scripts/mutants.toml is one small semantic change of the kind a real bug makes
(a limit widened by 1 %, a bound dropped, a window checked on one side). For each, this script
applies it to the source, builds the gtest binaries that reach the file (incrementally, in its
own build directory build/mutate, through ccache), runs them and the pytest files that reach
the code, and restores the file, always (also on Ctrl-C or SIGTERM; a backup in the build
directory is put back at the next start should the process have been killed outright). A
mutant is killed when a test fails (or times out); it survives when every test passes.

    python scripts/mutate.py                 # every mutant, then the score and the survivors
    python scripts/mutate.py --only motion   # mutants whose id or file contains 'motion'
    python scripts/mutate.py --list          # the mutants, each checked to apply exactly once
    python scripts/mutate.py -j 4            # build jobs

Python mutants need the package installed editable (pip install --no-build-isolation -e
".[test]"), so that the tests import python/serpentine from this tree: checked before they run.
Not part of CI (minutes per mutant); run it before closing an issue that touches a mutated file
(README "Mutation testing").
"""

from __future__ import annotations

import argparse
import fcntl
import os
import shutil
import signal
import subprocess
import sys
import time
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
MUTANTS = ROOT / "scripts" / "mutants.toml"
BUILD = ROOT / "build" / "mutate"
BACKUP = BUILD / "original"  # the unmutated file while a mutant is applied


@dataclass
class Mutant:
    id: str
    file: str
    old: str
    new: str
    why: str
    gtest: list[str] = field(default_factory=list)
    gtest_filter: str = ""
    pytest: list[str] = field(default_factory=list)
    pytest_k: str = ""


@dataclass
class Outcome:
    mutant: Mutant
    status: str  # killed, survived, error
    by: str  # which test binary or file killed it, or what went wrong
    seconds: float


class Interrupted(Exception):
    pass


def load(path: Path) -> list[Mutant]:
    data = tomllib.loads(path.read_text())
    defaults = data.get("files", {})
    mutants, seen = [], set()
    for entry in data.get("mutant", []):
        base = defaults.get(entry.get("file", ""), {})
        merged = {**base, **entry}
        unknown = set(merged) - set(Mutant.__dataclass_fields__)
        if unknown:
            raise SystemExit(f"{path}: mutant {entry.get('id')!r}: unknown keys {sorted(unknown)}")
        try:
            m = Mutant(**merged)
        except TypeError as e:
            raise SystemExit(f"{path}: mutant {entry.get('id')!r}: {e}") from None
        if m.id in seen:
            raise SystemExit(f"{path}: mutant id {m.id!r} is used twice")
        seen.add(m.id)
        if not (m.gtest or m.pytest):
            raise SystemExit(f"{path}: mutant {m.id!r}: no gtest binary and no pytest file would see it")
        mutants.append(m)
    return mutants


def check_applies(m: Mutant) -> str:
    """Empty when the mutant's old text occurs exactly once in its file, else why not."""
    path = ROOT / m.file
    if not path.is_file():
        return f"{m.file}: no such file"
    count = path.read_text().count(m.old)
    if count != 1:
        return f"{m.file}: the old text occurs {count} times (expected exactly once)"
    if m.old == m.new:
        return "old and new text are the same"
    for test in m.pytest:
        if not (ROOT / test).is_file():
            return f"{test}: no such pytest file"
    return ""


def restore_leftovers() -> None:
    """Puts back a file a killed run left mutated."""
    if not BACKUP.is_dir():
        return
    for saved in BACKUP.rglob("*"):
        if saved.is_file():
            target = ROOT / saved.relative_to(BACKUP)
            shutil.copy2(saved, target)
            print(f"restored {target.relative_to(ROOT)} from an interrupted run")
    shutil.rmtree(BACKUP)


def run(cmd: list[str], timeout: float, env: dict | None = None, cwd: Path = ROOT) -> tuple[int | None, str]:
    """Return code (None on timeout) and the combined output of a command, in its own process
    group so that a timeout or Ctrl-C ends all of it."""
    proc = subprocess.Popen(
        cmd,
        cwd=cwd,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        env=env,
        start_new_session=True,
    )
    try:
        out, _ = proc.communicate(timeout=timeout)
        return proc.returncode, out
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        out, _ = proc.communicate()
        return None, out
    except BaseException:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.communicate()
        raise


def configure(jobs: int) -> None:
    if (BUILD / "build.ninja").is_file():
        return
    print(f"configuring {BUILD.relative_to(ROOT)} (Release, gtest) ...", flush=True)
    code, out = run(
        [
            "cmake",
            "-S",
            str(ROOT),
            "-B",
            str(BUILD),
            "-G",
            "Ninja",
            "-DCMAKE_BUILD_TYPE=Release",
            # -O1: a third faster to build than -O3, and every mutant is a build
            "-DCMAKE_CXX_FLAGS_RELEASE=-O1 -DNDEBUG",
            "-DSERPENTINE_BUILD_TESTS=ON",
            "-DSERPENTINE_BUILD_EXECUTABLES=OFF",
        ],
        timeout=600,
    )
    if code != 0:
        raise SystemExit(f"cmake failed:\n{out}")


def build(targets: list[str], jobs: int) -> tuple[bool, str]:
    if not targets:
        return True, ""
    code, out = run(["cmake", "--build", str(BUILD), "-j", str(jobs), "--target", *targets], timeout=3600)
    return code == 0, out


def gtest_binary(name: str) -> Path:
    return BUILD / "cpp" / "tests" / name


def check_python_source() -> str:
    """Empty when `python -c 'import serpentine'` imports this tree's python/serpentine."""
    code, out = run(
        [sys.executable, "-c", "import serpentine, sys; sys.stdout.write(serpentine.__file__)"],
        timeout=120,
    )
    expected = ROOT / "python" / "serpentine" / "__init__.py"
    if code == 0 and Path(out.strip().splitlines()[-1]).resolve() == expected.resolve():
        return ""
    return (
        f"serpentine is not imported from {expected.parent} ({out.strip()[-200:]}): install it editable "
        f'with `{sys.executable} -m pip install --no-build-isolation -e ".[test]"`'
    )


def test_mutant(m: Mutant, jobs: int, timeout: float) -> tuple[str, str]:
    """Runs the tests that reach a mutant (already applied): (status, by)."""
    env = dict(os.environ, GTEST_FAIL_FAST="1")  # the first failure is enough
    # One binary at a time, built only when the ones before it let the mutant through: most
    # mutants die in the first, and a build costs far more than a run.
    for name in m.gtest:
        ok, out = build([name], jobs)
        if not ok and "static assertion failed" in out:
            return "killed", f"{name} (a static_assert)"  # a compile-time test caught it
        if not ok:
            tail = "\n".join(out.strip().splitlines()[-15:])
            return "error", f"does not build:\n{tail}"
        cmd = [str(gtest_binary(name)), "--gtest_brief=1"]
        if m.gtest_filter:
            cmd.append(f"--gtest_filter={m.gtest_filter}")
        # From the build directory, as ctest runs them: tests find their data files through
        # __FILE__, which ccache's base directory makes relative to it.
        code, _ = run(cmd, timeout, env, cwd=BUILD)
        if code is None:
            return "killed", f"{name} (timeout)"
        if code != 0:
            return "killed", name
    if m.pytest:
        cmd = [sys.executable, "-m", "pytest", "-q", "-x", "-p", "no:cacheprovider", *m.pytest]
        if m.pytest_k:
            cmd += ["-k", m.pytest_k]
        code, out = run(cmd, timeout, env)
        if code is None:
            return "killed", "pytest (timeout)"
        if code == 5:
            return "error", "pytest collected no tests"
        if code != 0:
            failed = [line.split()[1] for line in out.splitlines() if line.startswith("FAILED ")]
            return "killed", failed[0] if failed else "pytest"
    return "survived", ""


def mutate_one(m: Mutant, jobs: int, timeout: float) -> Outcome:
    start = time.monotonic()
    path = ROOT / m.file
    original = path.read_bytes()
    backup = BACKUP / m.file
    backup.parent.mkdir(parents=True, exist_ok=True)
    shutil.copy2(path, backup)
    try:
        path.write_bytes(original.replace(m.old.encode(), m.new.encode(), 1))
        status, by = test_mutant(m, jobs, timeout)
    finally:
        path.write_bytes(original)
        backup.unlink(missing_ok=True)
    return Outcome(m, status, by, time.monotonic() - start)


def table(rows: list[list[str]], header: list[str]) -> str:
    widths = [max(len(r[i]) for r in [header, *rows]) for i in range(len(header))]
    line = lambda r: "  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)).rstrip()  # noqa: E731
    return "\n".join([line(header), line(["-" * w for w in widths]), *map(line, rows)])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "--only",
        metavar="PATTERN",
        action="append",
        help="mutants whose id or file contains PATTERN (repeat for several)",
    )
    parser.add_argument("--list", action="store_true", help="list the mutants (checked) and exit")
    parser.add_argument("-j", "--jobs", type=int, default=2, help="build jobs (default 2)")
    parser.add_argument("--timeout", type=float, default=300.0, help="s per test command (default 300)")
    parser.add_argument("--mutants", type=Path, default=MUTANTS, help="the mutant list (TOML)")
    args = parser.parse_args(argv)

    mutants = load(args.mutants)
    BUILD.mkdir(parents=True, exist_ok=True)
    lock = (BUILD / "lock").open("w")
    try:  # one run per tree: a second one would take the first one's mutant for a leftover
        fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        raise SystemExit(f"another mutate.py runs in {ROOT}: wait for it or stop it") from None
    if args.only:
        mutants = [m for m in mutants if any(p in m.id or p in m.file for p in args.only)]
        if not mutants:
            raise SystemExit(f"no mutant matches {' or '.join(args.only)}")
    restore_leftovers()
    problems = [(m, check_applies(m)) for m in mutants]
    if args.list:
        rows = [[m.id, m.file, " ".join(m.gtest + m.pytest), p or "ok"] for m, p in problems]
        print(table(rows, ["mutant", "file", "tests", "applies"]))
        return 1 if any(p for _, p in problems) else 0
    bad = [f"{m.id}: {p}" for m, p in problems if p]
    if bad:
        raise SystemExit("mutants that do not apply:\n  " + "\n  ".join(bad))
    if any(m.pytest for m in mutants):
        problem = check_python_source()
        if problem:
            raise SystemExit(problem)

    def interrupted(signum, frame):
        raise Interrupted()

    signal.signal(signal.SIGTERM, interrupted)
    configure(args.jobs)
    # The unmutated tests must pass, or every mutant would look killed.
    print("building the unmutated gtest binaries ...", flush=True)
    ok, out = build(sorted({g for m in mutants for g in m.gtest}), args.jobs)
    if not ok:
        raise SystemExit(f"the unmutated tree does not build:\n{out[-3000:]}")

    outcomes: list[Outcome] = []
    try:
        for i, m in enumerate(mutants, 1):
            print(f"[{i}/{len(mutants)}] {m.id} ({m.file}) ... ", end="", flush=True)
            o = mutate_one(m, args.jobs, args.timeout)
            outcomes.append(o)
            print(
                f"{o.status}{' by ' + o.by.splitlines()[0] if o.by else ''} ({o.seconds:.0f} s)", flush=True
            )
            if o.status == "error":
                print(o.by)
    except (KeyboardInterrupt, Interrupted):
        print("\ninterrupted: the mutated file is restored; the score covers the mutants run so far")

    killed = [o for o in outcomes if o.status == "killed"]
    survived = [o for o in outcomes if o.status == "survived"]
    errors = [o for o in outcomes if o.status == "error"]
    rows = [[o.mutant.id, o.mutant.file, o.status, o.by.splitlines()[0] if o.by else ""] for o in outcomes]
    print()
    print(table(rows, ["mutant", "file", "result", "killed by"]))
    valid = len(killed) + len(survived)
    score = 100.0 * len(killed) / valid if valid else 0.0
    print(f"\nmutation score: {len(killed)} of {valid} mutants killed ({score:.0f} %)", end="")
    print(f", {len(errors)} did not build" if errors else "")
    if survived:
        print("\nsurvivors (no test fails when):")
        for o in survived:
            print(f"  {o.mutant.id}: {o.mutant.why}")
    return 0 if not survived and not errors and len(outcomes) == len(mutants) else 1


if __name__ == "__main__":
    sys.exit(main())
