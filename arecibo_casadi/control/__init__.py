"""The telescope in operation (issue 26): where the instruments point over a run, the tiedown jacks and the
controllers that move them.

* :mod:`.track`: a pointing schedule (waypoints of azimuth and zenith angle, within the observatory's slew rates)
  and the night's temperature ramp;
* :mod:`.jacks`: the jacks' limits and the measurements the controllers read;
* :mod:`.tietrk`: the observatory's focus loop as it ran it;
* :mod:`.mpc`: a model-predictive controller built with CasADi;
* :mod:`.registry`: the controllers' contract and their names (a new controller is one registration);
* :mod:`.estimator`: the observatory's sensors (distomats, load cells) and the Kalman filter a controller reads
  them through (issue 36 item 3);
* :mod:`.bound`: the best any jack controller can do on a scenario (issue 36);
* :mod:`.inputs`: what a run's :class:`~arecibo_casadi.simulate.run.RunLoop` asks at every chunk: the model
  parameters at its start and their rates (the instruments' angles, the temperature, the jacks' strokes).
"""

from arecibo_casadi.control.jacks import Jacks
from arecibo_casadi.control.track import TemperatureRamp, Track

__all__ = ["Jacks", "TemperatureRamp", "Track"]
