"""roadss: road profile estimation from vehicle responses."""

from .estimate import RoadICA, RobustICA, make_ica
from .metrics import compare, ef, er, mac
from .modal import PAPER_TABLE2_HZ, ModalResult, frequency_response, modal_analysis
from .models import MODEL_NAMES, Corner, VehicleModel, build_model, full_car, pitch_model, quarter_car, roll_model
from .params import FullCarParams, PitchParams, QuarterCarParams, RollParams, scale_sprung_mass
from .road import RoadProfile, classify_road, generate_road, paper_excitation
from .sensors import SensorData, observation_set, read_sensor_csv
from .simulation import SimulationResult, simulate

__version__ = "0.1.0"

__all__ = [
    "QuarterCarParams", "PitchParams", "RollParams", "FullCarParams", "scale_sprung_mass",
    "Corner", "VehicleModel", "quarter_car", "pitch_model", "roll_model", "full_car", "build_model",
    "MODEL_NAMES", "ModalResult", "modal_analysis", "frequency_response", "PAPER_TABLE2_HZ",
    "RoadProfile", "generate_road", "classify_road", "paper_excitation",
    "simulate", "SimulationResult", "SensorData", "observation_set", "read_sensor_csv",
    "RoadICA", "RobustICA", "make_ica", "mac", "er", "ef", "compare",
]
