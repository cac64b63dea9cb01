"""Every public function and method documents every parameter (numpydoc 'Parameters')."""

import inspect

import pytest

import roadss


def _public_callables():
    for name in roadss.__all__:
        obj = getattr(roadss, name)
        if inspect.isfunction(obj):
            yield name, obj
        elif inspect.isclass(obj):
            for meth_name, meth in vars(obj).items():
                if inspect.isfunction(meth) and not meth_name.startswith("_"):
                    yield f"{name}.{meth_name}", meth


@pytest.mark.parametrize("name,func", list(_public_callables()))
def test_every_parameter_documented(name, func):
    doc = inspect.getdoc(func)
    assert doc, f"{name} has no docstring"
    params = [p for p in inspect.signature(func).parameters if p not in ("self", "cls")]
    params = [p for p in params if not p.startswith("_")]
    missing = [p for p in params if f"{p} :" not in doc and f"{p}," not in doc.split("\n\n")[0]
               and not any(line.strip().startswith(p) for line in doc.splitlines())]
    assert not missing, f"{name} does not document {missing}"
