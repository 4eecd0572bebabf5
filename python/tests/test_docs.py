"""Every docstring example of the package runs and prints what it says."""

from __future__ import annotations

import doctest

import pytest

import sdfray
import sdfray._errors
import sdfray._grid
import sdfray._render
import sdfray._scene
import sdfray._shapes
import sdfray.ease

# The package and the modules its API comes from (a doctest finder looks only
# at what a module defines itself).
MODULES = [sdfray, sdfray._errors, sdfray._shapes, sdfray._render, sdfray._scene, sdfray._grid, sdfray.ease]
try:  # sdfray.distributed's examples start an in-process Dask cluster
    import distributed  # noqa: F401

    import sdfray.distributed

    MODULES.append(sdfray.distributed)
except ImportError:
    pass
FINDER = doctest.DocTestFinder()
TESTS = [t for m in MODULES for t in FINDER.find(m) if t.examples]


def test_every_public_function_has_an_example() -> None:
    documented = {t.name.split(".")[-1] for t in TESTS}
    public = set(sdfray.__all__) - {
        "HIT", "MISS", "EXHAUSTED", "INVALID", "METHODS", "REFINERS", "NORMALS", "X", "Y", "Z", "ORIGIN",
        # The exception classes are shown together in sdfray._errors' docstring.
        "DeviceError", "DistributedError", "Error", "InvalidParameterError", "NoAdapterError", "NonConservativeWarning", "ParameterTypeError", "ParseError", "SceneError", "SceneParseError", "SdfIOError", "ShapeError",
    }
    assert public <= documented, sorted(public - documented)
    # Every module of the API has its examples found.
    assert {t.name.split(".")[1] for t in TESTS if "." in t.name} >= {"_shapes", "_render", "_scene", "_grid"}
    methods = {n for n in vars(sdfray.Shape) if not n.startswith("_") and n != "shell"}
    assert methods <= documented, sorted(methods - documented)


@pytest.mark.parametrize("test", TESTS, ids=[t.name for t in TESTS])
def test_docstring_example(test: doctest.DocTest) -> None:
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    runner.run(test)
    result = runner.summarize(verbose=False)
    assert result.failed == 0, f"{result.failed} of {result.attempted} examples of {test.name} failed"
