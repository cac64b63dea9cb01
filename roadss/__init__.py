"""roadss: road profile estimation from vehicle responses.

The public names below are loaded on first use, so ``import roadss`` (and the command line)
only pays for the parts it touches.
"""

from roadss._lazy import attach

__version__ = "0.1.0"

_EXPORTS = {
    "core.registry": ["MODEL_NAMES", "ROAD_CLASSES", "METHODS"],
    "estimate.factory": ["make_estimator"],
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
    "simulation.linear": ["simulate", "SimulationResult"],
    "simulation.nonlinear": ["simulate_nonlinear"],
    "simulation.drives": ["simulate_drive", "Drive"],
    "io.sensors": ["SensorData", "observation_set", "read_sensor_csv"],
    "simulation.scenario": ["DriveSettings", "drive", "evaluate"],
    "estimate": ["RoadICA", "RobustICA", "make_ica", "KalmanRoadEstimator"],
    "workflows.pipeline": ["estimate_road", "RoadEstimate"],
    "identify": ["identify_vehicle", "Identification"],
    "core.metrics": ["mac", "er", "ef", "compare"],
    "workflows.reproduction": ["PAPER_TABLE2_HZ"],
}
__getattr__, __dir__, __all__ = attach(__name__, _EXPORTS)
