"""roadss: road profile estimation from vehicle responses.

The public names below are loaded on first use, so ``import roadss`` (and the command line)
only pays for the parts it touches.
"""

from .lazy import attach

__version__ = "0.1.0"

_EXPORTS = {
    "registry": ["MODEL_NAMES", "ROAD_CLASSES", "METHODS", "make_estimator"],
    "vehicle.params": [
        "QuarterCarParams",
        "PitchParams",
        "RollParams",
        "FullCarParams",
        "scale_sprung_mass",
    ],
    "vehicle.models": [
        "Corner",
        "VehicleModel",
        "quarter_car",
        "pitch_model",
        "roll_model",
        "full_car",
        "build_model",
    ],
    "vehicle.modal": ["ModalResult", "modal_analysis", "frequency_response"],
    "vehicle.files": ["Vehicle", "read_vehicle", "vehicle_template", "linear_vehicle"],
    "road": ["RoadProfile", "generate_road", "classify_road", "paper_excitation", "iri"],
    "simulation": ["simulate", "SimulationResult"],
    "nonlinear_simulation": ["simulate_nonlinear"],
    "drive_simulation": ["simulate_drive", "Drive"],
    "sensors": ["SensorData", "observation_set", "read_sensor_csv"],
    "scenario": ["DriveSettings", "drive", "evaluate"],
    "estimate": ["RoadICA", "RobustICA", "make_ica", "KalmanRoadEstimator"],
    "pipeline": ["estimate_road", "RoadEstimate"],
    "identification": ["identify_vehicle", "Identification"],
    "metrics": ["mac", "er", "ef", "compare"],
    "reproduction": ["PAPER_TABLE2_HZ"],
}
__getattr__, __dir__, __all__ = attach(__name__, _EXPORTS)
