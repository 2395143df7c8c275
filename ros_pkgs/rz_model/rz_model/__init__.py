"""The corner model of the paper as a typed numpy library (no ROS imports).

Subpackage map, in the order data flows:

* :mod:`rz_model.params`, :mod:`rz_model.soils`, :mod:`rz_model.config`: parameters.
* :mod:`rz_model.terrain`: ISO 8608 profile and peak friction.
* :mod:`rz_model.dynamics`, :mod:`rz_model.scenario`, :mod:`rz_model.stream`,
  :mod:`rz_model.drive`: forward model (eqs 1-5, 17-18), a run block by block or whole;
  unilateral tire-ground contact by default (the wheel lifts off).
* :mod:`rz_model.plant`, :mod:`rz_model.sensor`: the simulated plant's departures from the
  observer's model (mass, stiffness and damping mismatch, asymmetric damper, bump stops) and
  the travel sensor (noise, quantisation, bias, drift, its own sample rate).
* :mod:`rz_model.inverse`: R_z from the suspension travel (eqs 14-16, 19-20).
* :mod:`rz_model.observer`, :mod:`rz_model.estimator_params`, :mod:`rz_model.static_load`: the
  observer (Kalman estimators, their tuning) and the static load (payload) found online.
* :mod:`rz_model.sinkage`, :mod:`rz_model.bearing`, :mod:`rz_model.traction`,
  :mod:`rz_model.boundaries`: the limits of R_z (eqs 6-13).
* :mod:`rz_model.spectrum`: frequency-domain reading.
* :mod:`rz_model.sweep`, :mod:`rz_model.reference_db`: reference values over a grid, and their database.

Sign conventions are stated once, in :mod:`rz_model.conventions`.
"""

__all__: list[str] = []
