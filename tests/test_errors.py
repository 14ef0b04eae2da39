"""Every exception serpentine raises on purpose derives from one base, a ValueError."""

import importlib
import inspect
import pkgutil

import pytest

import serpentine
from serpentine.errors import SerpentineError


def _modules():
    for info in pkgutil.walk_packages(serpentine.__path__, "serpentine."):
        if info.name.startswith("serpentine._core") or info.name == "serpentine.__main__":
            continue  # the compiled core raises Python's own exceptions; __main__ runs the CLI
        yield importlib.import_module(info.name)


def _exceptions():
    seen = {}
    for module in _modules():
        for value in vars(module).values():
            if inspect.isclass(value) and issubclass(value, BaseException):
                if value.__module__.startswith("serpentine"):
                    seen[f"{value.__module__}.{value.__qualname__}"] = value
    return seen


def test_serpentine_error_is_exported_and_a_value_error():
    assert serpentine.SerpentineError is SerpentineError
    assert "SerpentineError" in serpentine.__all__
    assert issubclass(SerpentineError, ValueError)


def test_every_exception_of_the_package_derives_from_serpentine_error():
    found = _exceptions()
    # the ones the package is known to define, so that the walk cannot silently find nothing
    from serpentine import encoders, plan, planner
    from serpentine.can import history

    for known in (serpentine.InputError, planner.PlanningError, plan.PlanFileError):
        assert known in found.values()
    assert encoders.EncoderFault in found.values() and history.HistoryError in found.values()
    strays = sorted(name for name, cls in found.items() if not issubclass(cls, SerpentineError))
    assert strays == []


@pytest.mark.parametrize("name", ["HistoryError", "ExecutorUnavailable", "ExecutionFailed"])
def test_run_time_failures_stay_runtime_errors(name):
    from serpentine import demo
    from serpentine.can import history

    cls = getattr(history, name, None) or getattr(demo, name)
    assert issubclass(cls, RuntimeError) and issubclass(cls, SerpentineError)
