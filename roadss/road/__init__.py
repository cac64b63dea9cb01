"""Roads: ISO 8608 classes and generators, wheel excitation, IRI (loaded on first use)."""

import importlib

_EXPORTS = {
    "iso8608": ["ISO_BAND", "N0", "ROAD_CLASSES", "ClassFit", "RoadProfile", "class_bounds", "class_from_gd",
                "class_gd_n0", "classify_road", "classify_roads", "generate_road", "generate_shaping",
                "generate_spectral", "iso_psd", "road_psd", "shaping_filter"],
    "excitation": ["WheelExcitation", "wheel_inputs", "paper_excitation", "reduced_inputs"],
    "roughness": ["iri", "IRIResult"],
}
_WHERE = {name: module for module, names in _EXPORTS.items() for name in names}

__all__ = list(_WHERE)


def __getattr__(name):
    if name in _WHERE:
        value = getattr(importlib.import_module(f".{_WHERE[name]}", __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'roadss.road' has no attribute {name!r}")


def __dir__():
    return sorted(list(globals()) + __all__)
