"""The observer's accelerometer statuses on ``/diagnostics``: what the pipeline's optional sensors give it.

* "accelerometer input" (fusion): OK while fusing, WARN while the estimate is from the travel alone.
* "suspension identification" (a body accelerometer): each identified value with its 1-sigma, and
  whether they are in use; WARN while the body accelerometer is silent.
"""

from __future__ import annotations

import math
from typing import Any, Protocol

from rz_model.estimation.fusion import ImuPairing
from rz_model.estimation.identification import IdentificationParams
from rz_model.estimation.observer import NormalReactionObserver
from rz_model.levels import Level

__all__ = ["SILENT_AFTER", "SensorInputs", "accelerometer_status", "identification_status"]


class SensorInputs(Protocol):
    """What the statuses read of a pipeline (:class:`rz_model.pipelines.observer_pipeline.ObserverPipeline`)."""

    observer: NormalReactionObserver
    identification: IdentificationParams | None
    pairing: ImuPairing[Any] | None
    body_pairing: ImuPairing[Any] | None
    imu_received: int
    imu_refused: int
    imu_at: float
    body_received: int
    body_malformed: int
    body_at: float

#: An accelerometer unheard for this long [s] counts as silent.
SILENT_AFTER = 0.5


def _silence(since: float) -> str:
    return "never heard" if math.isinf(since) else f"silent for {since:.1f} s"


def accelerometer_status(pipeline: SensorInputs, now: float) -> tuple[Level, str, dict[str, int]]:
    """(level, message, values) of the "accelerometer input" status."""
    observer = pipeline.observer
    values = {"accelerometer samples": pipeline.imu_received, "refused": pipeline.imu_refused,
              "fused estimates": observer.fused_samples,
              "unpaired travel samples": 0 if pipeline.pairing is None else pipeline.pairing.unpaired}
    silent = now - pipeline.imu_at
    if observer.last_fused:
        return Level.OK, "fusing the accelerometer", values
    if silent > SILENT_AFTER:
        return Level.WARN, f"accelerometer {_silence(silent)}: estimating from the travel alone", values
    return Level.OK, "accelerometer heard, fused estimate settling: travel alone meanwhile", values


def identification_status(pipeline: SensorInputs, now: float) -> tuple[Level, str, dict[str, float | int]]:
    """(level, message, values) of the "suspension identification" status: the values are SI, each with its
    1-sigma (inf before the first solve)."""
    result = pipeline.observer.identified
    if result is None:
        if pipeline.identification is not None:  # enabled, but a differentiator has no model to apply it to
            return (Level.WARN, f"identification off: estimator {pipeline.observer.estimator.name} has no model to "
                    "apply it to (adaptive and kalman do)", {})
        return Level.OK, "identification off", {}
    values: dict[str, float | int] = {
        "body accelerometer samples": pipeline.body_received, "refused": result.refused + pipeline.body_malformed,
        "unpaired travel samples": 0 if pipeline.body_pairing is None else pipeline.body_pairing.unpaired,
        "samples learnt": result.learnt, "converged": int(result.converged)}
    for name, value, sigma in zip(result.names, result.values, result.sigmas, strict=True):
        values[name] = value
        values[f"{name} 1-sigma"] = sigma
    kept = "identified" if result.converged else "nominal"
    silent = now - pipeline.body_at
    if silent > SILENT_AFTER:
        return Level.WARN, f"body accelerometer {_silence(silent)}: the {kept} suspension kept", values
    if result.converged:
        return Level.OK, "suspension identified, in use", values
    return Level.OK, "identifying: the nominal suspension until converged", values
