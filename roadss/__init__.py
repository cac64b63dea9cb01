"""roadss: road profile estimation from vehicle responses.

The public names below are loaded on first use, so ``import roadss`` (and the command line)
only pays for the parts it touches.
"""

from .lazy import attach

__version__ = "0.1.0"

_EXPORTS = {
    "params": ["QuarterCarParams", "PitchParams", "RollParams", "FullCarParams", "scale_sprung_mass"],
    "models": ["Corner", "VehicleModel", "quarter_car", "pitch_model", "roll_model", "full_car", "build_model",
               "MODEL_NAMES"],
    "modal": ["ModalResult", "modal_analysis", "frequency_response", "PAPER_TABLE2_HZ"],
    "road": ["RoadProfile", "generate_road", "classify_road", "paper_excitation", "iri"],
    "simulation": ["simulate", "SimulationResult"],
    "sensors": ["SensorData", "observation_set", "read_sensor_csv"],
    "estimate": ["RoadICA", "RobustICA", "make_ica", "KalmanRoadEstimator"],
    "estimation": ["estimate_road", "RoadEstimate"],
    "metrics": ["mac", "er", "ef", "compare"],
}
__getattr__, __dir__, __all__ = attach(__name__, _EXPORTS)
