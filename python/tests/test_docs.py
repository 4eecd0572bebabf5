"""Every docstring example of the package runs and prints what it says."""

from __future__ import annotations

import doctest

import pytest

import sdfray
import sdfray._errors

MODULES = [sdfray, sdfray._errors]
FINDER = doctest.DocTestFinder()
TESTS = [t for m in MODULES for t in FINDER.find(m) if t.examples]


def test_every_public_function_has_an_example() -> None:
    documented = {t.name.split(".")[-1] for t in TESTS}
    public = set(sdfray.__all__) - {
        "HIT", "MISS", "EXHAUSTED", "METHODS", "REFINERS", "NORMALS", "X", "Y", "Z", "ORIGIN",
        # The exception classes are shown together in sdfray._errors' docstring.
        "Error", "InvalidParameterError", "ParseError", "SceneError", "SceneParseError", "SdfIOError", "ShapeError",
    }
    assert public <= documented, sorted(public - documented)
    methods = {n for n in vars(sdfray.Shape) if not n.startswith("_") and n != "shell"}
    assert methods <= documented, sorted(methods - documented)


@pytest.mark.parametrize("test", TESTS, ids=[t.name for t in TESTS])
def test_docstring_example(test: doctest.DocTest) -> None:
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    runner.run(test)
    result = runner.summarize(verbose=False)
    assert result.failed == 0, f"{result.failed} of {result.attempted} examples of {test.name} failed"
