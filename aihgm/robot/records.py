"""The run's read-outs: per level and per tick of that level, written to ``records.npz``; ``free_energy.png``.

Keys of ``records.npz`` are ``LEVEL/QUANTITY``: ``LEVEL/time`` (s), ``LEVEL/free_energy``, ``LEVEL/complexity``,
``LEVEL/accuracy``, ``LEVEL/accuracy/MODALITY``, ``LEVEL/errors/MODALITY`` and ``LEVEL/weighted_errors/MODALITY``
(precision-weighted prediction errors, one row per tick), for the levels ``joint`` (500 Hz), ``stability`` (25 Hz)
and ``planning`` (0.5 Hz).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

PEAK_WINDOW = 0.5  # s after a perturbation's onset in which its peak free energy is read


class TickLog:
    """Read-outs appended one tick at a time."""

    def __init__(self):
        self.times: list[float] = []
        self.rows: list[dict] = []

    def add(self, time: float, reads: dict) -> None:
        self.times.append(time)
        self.rows.append(reads)

    def series(self) -> dict[str, np.ndarray]:
        out = {"time": np.array(self.times)}
        for key in (self.rows[0] if self.rows else {}):
            out[key] = np.array([np.asarray(r[key], float) for r in self.rows])
        return out


def joint_series(joint, dt: float) -> dict[str, np.ndarray]:
    reads = joint.readouts()
    reads["time"] = dt * np.arange(joint.ticks)
    return reads


def perturbation_times(perturbations) -> list[tuple[str, float]]:
    """(label, onset) of the perturbations that happen at a time (pushes); the others are there from the start."""
    out = []
    for p in perturbations:
        at = p.options.get("at") if isinstance(p.options, dict) else None
        if at is not None:
            out.append((f"{p.name}={p.value}" + (f" from {p.options['from']}" if "from" in p.options else ""), float(at)))
    return out


def summarise(reads: dict, perturbations) -> dict:
    """Per level: mean and max free energy, and its peak within ``PEAK_WINDOW`` s of each timed perturbation."""
    out = {}
    events = perturbation_times(perturbations)
    for level, r in reads.items():
        F, t = r.get("free_energy", np.zeros(0)), r.get("time", np.zeros(0))
        if len(F) == 0:
            out[level] = {"mean": None, "max": None, "median": None, "peaks": []}
            continue
        peaks = []
        for label, at in events:
            window = (t >= at) & (t <= at + PEAK_WINDOW)
            peaks.append({"perturbation": label, "at_s": at,
                          "peak": round(float(F[window].max()), 3) if window.any() else None})
        out[level] = {"mean": round(float(F.mean()), 3), "median": round(float(np.median(F)), 3),
                      "max": round(float(F.max()), 3), "peaks": peaks}
    return out


def write(out: Path, reads: dict, perturbations) -> dict:
    """Write ``records.npz`` and ``free_energy.png`` to ``out``; return the summary's ``free_energy`` field."""
    arrays = {f"{level}/{key}": value for level, r in reads.items() for key, value in r.items()}
    np.savez_compressed(out / "records.npz", **arrays)
    plot(out / "free_energy.png", reads, perturbations)
    return summarise(reads, perturbations)


def plot(path: Path, reads: dict, perturbations) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    levels = [lv for lv in ("planning", "stability", "joint") if lv in reads]
    fig, axes = plt.subplots(len(levels), 1, figsize=(8, 2.2 * len(levels)), sharex=True)
    for ax, level in zip(np.atleast_1d(axes), levels):
        r = reads[level]
        if len(r.get("free_energy", [])):
            ax.plot(r["time"], r["free_energy"], lw=0.8, label="free energy")
            ax.plot(r["time"], r["complexity"], lw=0.6, alpha=0.7, label="complexity")
        for label, at in perturbation_times(perturbations):
            ax.axvline(at, color="r", ls="--", lw=1)
            ax.text(at, ax.get_ylim()[1], f" {label}", color="r", fontsize=7, va="top")
        ax.set(ylabel="nats", title=f"{level} level")
        ax.legend(fontsize=7, loc="upper right")
    np.atleast_1d(axes)[-1].set_xlabel("time (s)")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
