"""Roads: ISO 8608 classes and generators, wheel excitation, distance along a drive, IRI.

Names are loaded on first use.
"""

from roadss._lazy import attach

_EXPORTS = {
    "iso8608": [
        "ISO_BAND",
        "ESTIMATE_BAND",
        "N0",
        "ROAD_CLASSES",
        "ClassFit",
        "RoadProfile",
        "class_bounds",
        "class_from_gd",
        "class_gd_n0",
        "classify_road",
        "classify_roads",
        "generate_road",
        "generate_shaping",
        "generate_spectral",
        "iso_psd",
        "road_psd",
        "shaping_filter",
    ],
    "excitation": ["WheelExcitation", "wheel_inputs", "paper_excitation", "reduced_inputs"],
    "distance": ["speed_profile", "distance_from_speed", "to_uniform_distance", "along_distance"],
    "roughness": ["iri", "interval_iri", "IRIResult", "track_pair_iri", "TrackPairIRI"],
    "files": ["read_profile", "write_erd", "ProfileData", "UNITS"],
}
__getattr__, __dir__, __all__ = attach(__name__, _EXPORTS)
