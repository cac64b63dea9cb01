"""Every public function and method documents every parameter (numpydoc 'Parameters')."""

import inspect

import pytest

import roadss
import roadss.comparison
import roadss.estimate
import roadss.files
import roadss.lazy
import roadss.metrics
import roadss.pipeline
import roadss.plotting
import roadss.recurrence
import roadss.reproduction
import roadss.road
import roadss.sensors
import roadss.simulation
import roadss.threads

MODULES = [
    roadss,
    roadss.lazy,
    roadss.estimate,
    roadss.road,
    roadss.metrics,
    roadss.sensors,
    roadss.simulation,
    roadss.recurrence,
    roadss.threads,
    roadss.reproduction,
    roadss.plotting,
    roadss.files,
    roadss.pipeline,
    roadss.comparison,
]


def _public_callables():
    seen = set()
    for module in MODULES:
        for name in module.__all__:
            obj = getattr(module, name)
            if id(obj) in seen:
                continue
            seen.add(id(obj))
            yield from _callables(f"{module.__name__}.{name}", obj)


def _callables(name, obj):
    if True:
        if inspect.isfunction(obj):
            yield name, obj
        elif inspect.isclass(obj) and obj.__module__.startswith("roadss"):
            for meth_name, meth in vars(obj).items():
                if inspect.isfunction(meth) and not meth_name.startswith("_"):
                    yield f"{name}.{meth_name}", meth


@pytest.mark.parametrize("name,func", list(_public_callables()))
def test_every_parameter_documented(name, func):
    doc = inspect.getdoc(func)
    assert doc, f"{name} has no docstring"
    params = [p for p in inspect.signature(func).parameters if p not in ("self", "cls")]
    params = [p for p in params if not p.startswith("_")]
    missing = [
        p
        for p in params
        if f"{p} :" not in doc
        and f"{p}," not in doc.split("\n\n")[0]
        and not any(line.strip().lstrip("*").startswith(p) for line in doc.splitlines())
    ]
    assert not missing, f"{name} does not document {missing}"
