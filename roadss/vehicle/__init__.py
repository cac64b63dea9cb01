"""Vehicles: parameter sets, model building (M, C, K, python-control systems), modal analysis."""

from roadss._lazy import attach

_EXPORTS = {
    "params": [
        "QuarterCarParams",
        "PitchParams",
        "RollParams",
        "FullCarParams",
        "scale_sprung_mass",
    ],
    "models": [
        "Corner",
        "VehicleModel",
        "quarter_car",
        "pitch_model",
        "roll_model",
        "full_car",
        "build_model",
        "CORNER_GROUPS",
        "FULL_CORNERS",
        "group_matrix",
    ],
    "modal": ["ModalResult", "modal_analysis", "frequency_response"],
    "files": ["Vehicle", "read_vehicle", "vehicle_from_toml", "vehicle_template", "PARAM_CLASSES"],
    "characteristics": ["Linear", "Bilinear", "Table"],
    "residual": ["ResidualForces", "residual_forces"],
    "plausibility": ["implausible"],
}
__getattr__, __dir__, __all__ = attach(__name__, _EXPORTS)
