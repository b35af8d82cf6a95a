"""What an exported controller was evolved and scored under, as its header states it.

A gait is only as good as the simulation that scored it: the model version, the control period the
formulas were sampled at and the latency before their targets acted. ``Provenance`` carries them from
the run's world configuration (``WorldConfig``), with the run's validation figures when it was validated
(``RUN/validation.json``); a gait exported without a run gets the default ``WorldConfig``'s figures, and
the header says that they are the default's.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

from ._errors import ExportError

__all__ = ["Provenance", "Validation", "default_provenance", "world_provenance"]


@dataclass(frozen=True)
class Validation:
    """A hall-of-fame rank's figures on a run's validation worlds (``symgait validate``)."""

    rank: int
    walked: int
    episodes: int
    mean_velocity: float | None
    seed: int
    duration: float
    terrain: str = ""  # what the worlds drew beyond the model's randomisation, e.g. "slopes drawn in [-10, +10] degrees"

    def describe(self) -> str:
        velocity = "no mean velocity" if self.mean_velocity is None else f"mean velocity {self.mean_velocity:.4f} m/s"
        terrain = f", {self.terrain}" if self.terrain else ""
        return (f"walked {self.walked} of {self.episodes} randomised {self.duration:g} s validation worlds "
                f"(seed {self.seed}{terrain}), {velocity} (rank {self.rank})")


@dataclass(frozen=True)
class Provenance:
    """model: the simulation model version; control_period, latency: s; source: where they come from
    (a run, or the default world configuration); tilt_tau: the time constant (s) of the complementary
    filter whose roll and pitch the gait read, None where it read the simulator's true angles (a world
    without a sensor model); validation: the gait's validation figures, if any."""

    model: str
    control_period: float
    latency: float
    source: str
    tilt_tau: float | None = 0.5
    validation: Validation | None = None

    def __post_init__(self):
        if not isinstance(self.model, str) or not self.model:
            raise ExportError(f"the simulation model version must be a non-empty string, got {self.model!r}")
        for name in ("control_period", "latency"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) \
                    or value < 0 or (name == "control_period" and value == 0):
                raise ExportError(f"{name} = {value!r} s is not a usable time; take it from a WorldConfig")
        if self.tilt_tau is not None and not (isinstance(self.tilt_tau, (int, float)) and self.tilt_tau > 0):
            raise ExportError(f"tilt_tau = {self.tilt_tau!r} s must be > 0, or None for the true angles")

    def tilt_source(self) -> str:
        """Where the roll and pitch the gait read came from, for the headers."""
        if self.tilt_tau is None:
            return ("the simulator's true Euler angles (a world without a sensor model): on the robot, an "
                    "attitude estimate in their place")
        return (f"a complementary filter, gyro integrated and pulled towards the accelerometer's tilt with "
                f"time constant {float(self.tilt_tau)!r} s at the control period (symgait/sim/_sensing.py)")

    def to_dict(self) -> dict:
        return {"model": self.model, "control_period": self.control_period, "latency": self.latency,
                "source": self.source, "tilt_tau": self.tilt_tau,
                "validation": None if self.validation is None else asdict(self.validation)}

    def lines(self, stride_duration: float) -> list[str]:
        """The header's account of the gait's simulation, one statement per line."""
        lines = [f"Evolved and scored in simulation model {self.model} ({self.source}):",
                 f"control period {self.control_period!r} s, latency {self.latency!r} s from a tick's sensor "
                 "reading to its targets acting,",
                 f"stride duration {float(stride_duration)!r} s."]
        if self.validation is None:
            lines.append("Not validated (symgait validate RUN scores a run's gaits on held-out worlds).")
        else:
            lines.append(f"Validation: {self.validation.describe()}.")
        return lines


def world_provenance(world, source: str, validation: Validation | None = None) -> Provenance:
    """The provenance of a gait scored in ``world`` (a ``symgait.sim.WorldConfig``)."""
    tilt_tau = None if world.sensors is None else float(world.sensors.tilt_tau)
    return Provenance(model=world.model_version, control_period=float(world.control_period),
                      latency=float(world.latency), source=source, tilt_tau=tilt_tau, validation=validation)


def default_provenance() -> Provenance:
    """A gait exported without its run: the default WorldConfig's figures, said to be the default's."""
    from symgait.sim import WorldConfig  # DART loads only when no provenance was given

    return world_provenance(WorldConfig(), "not from a run: the default WorldConfig's figures")
