"""numpydoc's own validator over every public module, class, function and method of roadss.

Checked: a docstring exists (GL08) with a one-line summary (SS01, SS06) ending with a period
(SS03); every parameter is documented (PR01) and no unknown one is (PR02); a function that
returns something has a Returns section (RT01) whose entries are described (RT03); a generator
has a Yields section (YD01). Frozen dataclasses document their fields in an Attributes section
instead of Parameters. The entry points have an Examples section (EX01), run as doctests.
"""

import dataclasses
import importlib
import inspect
import pkgutil

import pytest
from numpydoc.docscrape import ClassDoc
from numpydoc.validate import validate

import roadss

CHECKS = {"GL08", "SS01", "SS03", "SS06", "PR01", "PR02", "RT01", "RT03", "YD01"}

#: The entry points a newcomer starts from: each has an Examples section.
ENTRY_POINTS = [
    "roadss.workflows.pipeline.estimate_road",
    "roadss.simulation.linear.simulate",
    "roadss.vehicle.models.full_car",
    "roadss.estimate.kalman.KalmanRoadEstimator",
    "roadss.estimate.road_ica.RoadICA",
    "roadss.road.roughness.iri",
    "roadss.road.iso8608.classify_road",
]

MODULES = ["roadss"] + [
    m.name
    for m in pkgutil.walk_packages(roadss.__path__, "roadss.")
    if not m.name.endswith(".__main__")  # importing it runs the command
]


def _public_objects():
    """Dotted names of every module and of what it defines and lists in ``__all__``."""
    names = []
    for module_name in MODULES:
        module = importlib.import_module(module_name)
        names.append(module_name)
        for name in getattr(module, "__all__", []):
            obj = getattr(module, name)
            if not (inspect.isfunction(obj) or inspect.isclass(obj)):
                continue
            if obj.__module__ != module_name:  # a re-export: checked where it is defined
                continue
            names.append(f"{module_name}.{name}")
            if inspect.isclass(obj):
                for attr, value in vars(obj).items():
                    is_method = inspect.isfunction(value) or isinstance(
                        value, (classmethod, property)
                    )
                    if is_method and not attr.startswith("_"):
                        names.append(f"{module_name}.{name}.{attr}")
    return names


def _resolve(dotted):
    parts = dotted.split(".")
    for i in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:i]))
        except ImportError:
            continue
        for part in parts[i:]:
            obj = getattr(obj, part)
        return obj
    raise ImportError(dotted)


def test_every_module_is_checked():
    assert {
        "roadss.workflows.pipeline",
        "roadss.workflows.study",
        "roadss.core.validation",
        "roadss.road.distance",
        "roadss.simulation.scenario",
        "roadss.core.registry",
        "roadss.vehicle.models",
    } <= set(MODULES)


@pytest.mark.parametrize("dotted", _public_objects())
def test_numpydoc_validation(dotted):
    obj = _resolve(dotted)
    if inspect.ismodule(obj):
        # numpydoc cannot locate a lazily re-exporting package's source; its summary is checked
        doc = inspect.getdoc(obj)
        assert doc and doc.splitlines()[0].endswith("."), f"{dotted}: module summary"
        return
    errors = [(code, message) for code, message in validate(dotted)["errors"] if code in CHECKS]
    if dataclasses.is_dataclass(obj):
        fields = {f.name for f in dataclasses.fields(obj)}
        documented = {
            name for item in ClassDoc(obj)["Attributes"] for name in item.name.split(", ")
        }
        assert fields <= documented, (
            f"{dotted}: fields {sorted(fields - documented)} not in Attributes"
        )
        errors = [(code, message) for code, message in errors if code != "PR01"]
    assert not errors, f"{dotted}: {errors}"


@pytest.mark.parametrize("dotted", ENTRY_POINTS)
def test_entry_points_have_examples(dotted):
    assert "EX01" not in {code for code, _ in validate(dotted)["errors"]}, (
        f"{dotted} has no Examples"
    )
