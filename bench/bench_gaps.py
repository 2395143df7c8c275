"""Short dropouts bridged by prediction against restarts: R_z RMS, +-2 sigma coverage and share published.

Classes C, E and F, passive and active, evaluation seed 101 (``bench_rough.simulate``: 40 s at
1 kHz, sigma_L 0.05 mm, the nominal plant). In each drive 0.5 % of the samples start a dropout
of 1-5 samples (random, seed 7); the observer pipeline runs over what is left three times:
without the dropouts, with the default ``input.bridge_time`` (5 ms: bridged), and with
``bridge_time`` 0 (every dropout restarts). The figures count the published samples after a
2 s warm-up. Usage: ``python -m bench.bench_gaps``.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from bench import bench_rough
from rz_model.estimation.input_guard import InputLimits
from rz_model.estimation.observer import EstimatorParams
from rz_model.pipelines.observer_pipeline import ObserverPipeline, grid_stamps

WARM_UP = 2000  # samples


def score(series: bench_rough.Series, mode: str, limits: InputLimits,
          dropped: np.ndarray) -> tuple[float, float, float]:
    """(RMS [N], share within +-2 sigma, share of the received samples published) after the warm-up."""
    pipeline = ObserverPipeline(bench_rough.NOMINAL, mode, EstimatorParams(), series.rate_hz, limits, "fl_suspension")
    keep = np.ones(series.truth.size, dtype=bool)
    keep[dropped] = False
    keep_index = np.flatnonzero(keep)
    out = pipeline.run(grid_stamps(series.truth.size, series.rate_hz)[keep], series.travel[keep],
                       None if series.force is None else series.force[keep])
    counted = out.published & (keep_index >= WARM_UP)
    error = (out.r_z - series.truth[keep])[counted]
    return (float(np.sqrt(np.mean(error**2))), float(np.mean(np.abs(error) <= 2.0 * out.sigmas[counted])),
            float(counted.sum() / np.count_nonzero(keep_index >= WARM_UP)))


def run(duration: float = 40.0) -> dict[str, Any]:
    """Per class and mode: RMS, coverage and share published without dropouts, bridged and restarted."""
    rng = np.random.default_rng(7)
    rows = []
    for cls in ("C", "E", "F"):
        for mode in ("passive", "active"):
            series = bench_rough.simulate(cls, mode, 101, duration)
            n = series.truth.size
            starts = np.flatnonzero(rng.random(n) < 0.005)
            starts = starts[starts > WARM_UP + 100]
            dropped = np.unique(np.concatenate([s + np.arange(rng.integers(1, 6)) for s in starts]))
            dropped = dropped[dropped < n]
            cases = {"none": score(series, mode, InputLimits(), np.zeros(0, dtype=int)),
                     "bridged": score(series, mode, InputLimits(), dropped),
                     "restarted": score(series, mode, InputLimits(bridge_time=0.0), dropped)}
            rows.append({"terrain_class": cls, "mode": mode, "lost": int(dropped.size), "gaps": int(starts.size),
                         **{k: {"rms_n": v[0], "coverage": v[1], "published": v[2]} for k, v in cases.items()}})
    return {"duration_s": duration, "rows": rows}


def main() -> None:
    print("class mode     lost (gaps)  | none: RMS, coverage, published | bridged | restarted")
    for r in run()["rows"]:
        cells = " | ".join(f"{r[k]['rms_n']:6.1f} N {100 * r[k]['coverage']:5.1f} % {100 * r[k]['published']:5.1f} %"
                           for k in ("none", "bridged", "restarted"))
        print(f"{r['terrain_class']}     {r['mode']:<8} {r['lost']:4d} ({r['gaps']:3d})   | {cells}")


if __name__ == "__main__":
    main()
