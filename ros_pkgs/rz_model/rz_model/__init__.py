"""The corner model of the paper as a typed numpy library (no ROS imports), in rooms.

Each room imports only from the floors below it (``tests/packaging/test_import_graph.py``):

1. :mod:`rz_model.errors`, :mod:`rz_model.levels`: the error types and the diagnostic levels.
2. :mod:`rz_model.parameters`: the validated dataclasses, the ``ros__parameters`` reader, the
   sign conventions (stated once, in :mod:`rz_model.parameters.conventions`).
3. :mod:`rz_model.soil`: sinkage (eqs 6-9), bearing capacity (eqs 10-11), traction (eqs 12-13),
   the soil library (Table 2).
4. :mod:`rz_model.physics`: the two-mass corner (eqs 1-5, 17-18) with unilateral contact, the
   terrain (ISO 8608), the plant's departures from the model, the sensors, scenarios and drives,
   and the inverse dynamics (eqs 14-16, 19-20).
5. :mod:`rz_model.estimation`: the observer (estimators, the Kalman bank, fusion, the input
   guard, the static load); and :mod:`rz_model.config`, a scenario from a parameter file.
6. :mod:`rz_model.monitoring`: the boundaries of R_z, the alarms, the monitor, the load balance.
7. :mod:`rz_model.pipelines`: one per-sample pipeline per role, and the vehicle-level steps.
8. :mod:`rz_model.reference`: static figures, metrics, spectra, sweeps and the reference database.
"""

__all__: list[str] = []
