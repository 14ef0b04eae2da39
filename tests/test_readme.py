"""The README stays true.

- Its ``python`` blocks run as written, in order, in one namespace (as a reader pastes them into
  one session), in a scratch folder.
- Every ``$`` command of its ``console`` blocks exists: ``serpentine`` commands parse with the
  real parser (subcommand and options), ``serpentine-can`` subcommands and options are in its
  usage, scripts and files named are in the tree.
- The console blocks marked ``<!-- readme-test: output -->`` (on a line of their own just before
  the block) are run, and every line they show must come out, in order (a line ending in
  ``...`` is a prefix; lines left out of the README may be in the output).

A block that cannot run as is (it needs hardware, or takes minutes) is marked
``<!-- readme-test: skip -->`` just before it, with the reason in the text around it.
"""

from __future__ import annotations

import os
import re
import shlex
import shutil
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

from serpentine.cli import build_parser

ROOT = Path(__file__).resolve().parent.parent
README = ROOT / "README.md"
SKIP = "<!-- readme-test: skip -->"
OUTPUT = "<!-- readme-test: output -->"


@dataclass(frozen=True)
class Block:
    language: str
    line: int  # 1-based line of the first line of code
    text: str
    marker: str  # SKIP, OUTPUT or ""


def readme_blocks(text: str) -> list[Block]:
    """The fenced code blocks of a markdown text (indented ones in list items too)."""
    lines = text.splitlines()
    blocks, i = [], 0
    while i < len(lines):
        fence = re.match(r"^(\s*)```(\w*)\s*$", lines[i])
        if not fence:
            i += 1
            continue
        indent, language = fence.group(1), fence.group(2)
        previous = next((lines[k].strip() for k in range(i - 1, -1, -1) if lines[k].strip()), "")
        marker = previous if previous in (SKIP, OUTPUT) else ""
        start = i + 1
        i = start
        while i < len(lines) and lines[i].strip() != "```":
            i += 1
        code = [line[len(indent) :] if line.startswith(indent) else line for line in lines[start:i]]
        blocks.append(Block(language, start + 1, "\n".join(code) + "\n", marker))
        i += 1
    return blocks


BLOCKS = readme_blocks(README.read_text(encoding="utf-8"))


def console_commands(block: Block) -> list[tuple[int, str, list[str]]]:
    """(line, command, output lines shown after it) of every ``$`` line of a console block."""
    out: list[tuple[int, str, list[str]]] = []
    for k, line in enumerate(block.text.splitlines()):
        if line.startswith("$ "):
            out.append((block.line + k, line[2:], []))
        elif out:
            out[-1][2].append(line)
    return out


def words(command: str) -> list[str]:
    """The words of a command as a shell splits them, without a trailing ``# comment`` and the
    optional parts written ``[--rt]``."""
    return [w for w in shlex.split(command, comments=True) if not (w.startswith("[") and w.endswith("]"))]


def _program(name: str) -> str | None:
    return shutil.which(name, path=os.path.dirname(sys.executable) + os.pathsep + os.environ.get("PATH", ""))


_USAGE: dict[str, str] = {}


def _usage(exe: str) -> str:
    """What ``exe --help`` prints, on either stream."""
    if exe not in _USAGE:
        result = subprocess.run([exe, "--help"], capture_output=True, text=True, timeout=60)
        _USAGE[exe] = result.stdout + result.stderr
    return _USAGE[exe]


def test_the_readme_has_python_and_console_blocks():
    languages = {b.language for b in BLOCKS}
    assert {"python", "console"} <= languages
    assert any(b.marker == OUTPUT for b in BLOCKS), "no console block is checked against its output"


def test_python_blocks_run_in_order(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    namespace: dict = {"__name__": "__readme__"}
    ran = 0
    for block in BLOCKS:
        if block.language != "python" or block.marker == SKIP:
            continue
        code = compile(block.text, f"README.md, block at line {block.line}", "exec")
        exec(code, namespace)  # a failure's traceback names the README line
        ran += 1
    assert ran >= 3


def test_console_commands_exist():
    parser = build_parser()
    problems = []
    for block in BLOCKS:
        if block.language != "console" or block.marker == SKIP:
            continue
        for line, command, _ in console_commands(block):
            argv = words(command)
            program, args = argv[0], argv[1:]
            where = f"README.md:{line}: {command}"
            if program == "serpentine":
                try:
                    parser.parse_args(args)
                except SystemExit:
                    problems.append(f"{where}: `serpentine` does not take these arguments")
            elif program in ("serpentine-can", "serpentine-can-sim"):
                exe = _program(program)
                if exe is None:
                    continue  # built only with SQLite; test_serpentine_can says so
                usage = _usage(exe)
                for word in args:
                    if word.startswith("--") and word.split("=")[0] not in usage:
                        problems.append(f"{where}: {program} has no option {word}")
                if program == "serpentine-can" and args and not re.search(rf"\b{args[0]}\b", usage):
                    problems.append(f"{where}: serpentine-can has no subcommand {args[0]}")
            elif program in ("python", "bash"):
                script = ROOT / args[0]
                if not script.is_file():
                    problems.append(f"{where}: {args[0]} is not in the tree")
                elif program == "python" and len(args) > 1:
                    usage = subprocess.run(
                        [sys.executable, str(script), "--help"], capture_output=True, text=True, cwd=ROOT
                    ).stdout
                    problems += [
                        f"{where}: no option {w}" for w in args[1:] if w.startswith("-") and w not in usage
                    ]
            elif program == "cmake":
                if shutil.which("cmake") is None:
                    problems.append(f"{where}: cmake is not installed")
                elif "-S" in args and not (ROOT / args[args.index("-S") + 1] / "CMakeLists.txt").is_file():
                    problems.append(f"{where}: no CMakeLists.txt in {args[args.index('-S') + 1]}")
            elif program == "pip":
                assert args[:1] == ["install"] and (ROOT / "pyproject.toml").is_file()
            else:
                problems.append(f"{where}: unknown program {program}")
    assert not problems, "\n".join(problems)


def _matches(shown: str, line: str) -> bool:
    shown, line = shown.rstrip(), line.rstrip()
    if shown.endswith("..."):
        return line.startswith(shown[:-3].rstrip())
    return line == shown


@pytest.mark.parametrize(
    "block", [b for b in BLOCKS if b.marker == OUTPUT], ids=lambda b: f"README.md:{b.line}"
)
def test_console_output_is_what_the_readme_shows(block, tmp_path):
    for line, command, shown in console_commands(block):
        argv = words(command)
        exe = _program(argv[0])
        assert exe, f"README.md:{line}: {argv[0]} is not installed"
        result = subprocess.run([exe, *argv[1:]], capture_output=True, text=True, cwd=tmp_path, timeout=120)
        assert result.returncode == 0, f"README.md:{line}: {command}\n{result.stderr}"
        actual = result.stdout.splitlines()
        k = 0
        for expected in shown:
            if expected.strip() in ("", "..."):
                continue
            while k < len(actual) and not _matches(expected, actual[k]):
                k += 1
            assert k < len(actual), (
                f"README.md:{line}: `{command}` no longer prints\n  {expected}\nin this order; it prints\n"
                + result.stdout
            )
            k += 1


def test_readme_sections_named_elsewhere_exist():
    """Messages and docs that send the reader to "README, <section>" name a real heading."""
    headings = {
        m.group(1).strip()
        for m in re.finditer(r"^#+\s+(.+)$", README.read_text(encoding="utf-8"), flags=re.M)
    }
    named = []
    for path in [
        *sorted((ROOT / "python" / "serpentine").rglob("*.py")),
        *sorted((ROOT / "bench").glob("*.py")),
    ]:
        for m in re.finditer(r"README, ([A-Z][A-Za-z0-9 +-]+?)[).]", path.read_text(encoding="utf-8")):
            named.append((path.relative_to(ROOT), m.group(1)))
    assert named, "nothing names a README section: the pattern is out of date"
    missing = [f"{p}: README, {name}" for p, name in named if name not in headings]
    assert not missing, "\n".join(missing)
