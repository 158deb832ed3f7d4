"""The model and its wind fit (paper section II and III-B): the vessel file, the 3-DOF dynamics, the wind
coefficient curves and their identification, and the sliding-window prediction everything downstream uses."""

from .dynamics import Model, simulate
from .vessel import Vessel, load_vessel
from .windcoef import Blendermann, FourierWind
from .windfit import WindFit, WindFitConfig, WindPrior, fit_wind
from .windows import Drive, mode_residuals, predict

__all__ = ["Blendermann", "Drive", "FourierWind", "Model", "Vessel", "WindFit", "WindFitConfig", "WindPrior",
           "fit_wind", "load_vessel", "mode_residuals", "predict", "simulate"]
