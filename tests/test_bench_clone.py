"""``python bench/run.py`` from a fresh clone, after ``pip install .``: the committed stub folder
``python/serpentine/_core/`` (type stubs only) must not hide the installed compiled module."""

import importlib.machinery
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent

PROBE = """
import importlib.util, sys
spec = importlib.util.spec_from_file_location("bench_run", sys.argv[1])
run = importlib.util.module_from_spec(spec)
spec.loader.exec_module(run)
sp = run.import_serpentine()
from serpentine import _core
print(sp.__file__)
print(_core.encoders.COUNTS_PER_REVOLUTION, _core.Planner.__name__)
"""


def test_the_bench_imports_the_installed_module_past_the_stub_folder(tmp_path):
    stubs = ROOT / "python" / "serpentine" / "_core"
    assert (stubs / "__init__.pyi").is_file(), "the committed stubs moved: update this test"
    compiled = [ROOT / "python" / "serpentine" / f"_core{s}" for s in importlib.machinery.EXTENSION_SUFFIXES]
    if any(p.is_file() for p in compiled):
        pytest.skip("a compiled module is built into the tree: not a fresh clone")
    result = subprocess.run(
        [sys.executable, "-c", PROBE, str(ROOT / "bench" / "run.py")],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        timeout=300,
    )
    assert result.returncode == 0, result.stderr
    package, core = result.stdout.splitlines()[-2:]
    assert not Path(package).is_relative_to(ROOT / "python"), package
    assert core == "16384 Planner"
