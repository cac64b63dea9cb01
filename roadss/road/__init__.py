"""Roads: ISO 8608 classes and generators, wheel excitation."""

from .excitation import paper_excitation, reduced_inputs, wheel_inputs
from .iso8608 import (ISO_BAND, N0, ROAD_CLASSES, ClassFit, RoadProfile, class_bounds, class_from_gd,
                      class_gd_n0, classify_road, classify_roads, generate_road, generate_shaping, generate_spectral,
                      iso_psd, road_psd, shaping_filter)

__all__ = ["ISO_BAND", "N0", "ROAD_CLASSES", "ClassFit", "RoadProfile", "class_bounds", "class_from_gd",
           "class_gd_n0", "classify_road", "classify_roads", "generate_road", "generate_shaping", "generate_spectral",
           "iso_psd", "road_psd", "shaping_filter", "wheel_inputs", "paper_excitation", "reduced_inputs"]
