"""Identify an airframe's response at trim: short open-loop steps on a throwaway model.

At a trim point (true airspeed, altitude) the bridge needs one or two numbers per axis to tune
its loops (:mod:`sim_bridge.tuning`): how hard a unit of surface accelerates the axis, and how
the axis damps itself. Each is measured by a small step or doublet about the trimmed surfaces
and a least-squares fit of a linear model to the recorded response, one axis at a time:

- roll:  ``p' = Lp*p + La*da``                     (aileron doublet, 2 x 0.4 s)
- yaw:   ``beta_ss = Kb*dr``: steady sideslip per unit rudder (rudder step, mean of 1.0–1.5 s)
- pitch: ``q' = Mq*q + Ma*(alpha - alpha0) + Me*de`` (elevator doublet, 2 x 0.4 s)
- speed: ``V' + g*(theta - theta0) = Xt*dt`` over the first second of a throttle step (elevator at
  trim; the speed has barely moved then, so the drag change is left out)
- lift: ``alpha - alpha_zero_lift`` from the trimmed alpha at two speeds (CL ~ 1/V²), for the
  pitch lead a bank needs (``1/cos(phi)`` of the lift)

``d*`` are commands relative to the trimmer's (normalised JSBSim units), so actuator lags are
part of what is measured, as the loops see them. Signs are JSBSim's body axes (p + right wing
down, q + nose up, beta + wind from the right). A model that does not trim raises
:class:`SimulatorError` in one line (that is the envelope check).
"""

import json
import math
import os
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from vehicles.limits import G_MPS2

from . import airframes, c172x
from .errors import SimulatorError

RATE_HZ = 120.0
# Doublet sizes: large enough to stand out of the model's own noise (rotary engines, gusty
# trims), small enough that the aircraft stays near the trim point and the fit stays linear.
AILERON_STEP = 0.08
RUDDER_STEP = 0.1
ELEVATOR_STEP = 0.04
THROTTLE_STEP = 0.15


@dataclass(frozen=True)
class Response:
    """Linear response at one trim point (SI, rad, normalised surfaces; JSBSim body signs)."""

    tas_mps: float
    alt_m: float
    roll_damping: float  # Lp, 1/s (negative: the roll mode damps itself)
    roll_authority: float  # La, rad/s² per unit aileron
    sideslip_per_rudder: float  # Kb, rad of steady sideslip per unit rudder (its sign: which way)
    pitch_damping: float  # Mq, 1/s
    pitch_stiffness: float  # Ma, 1/s² per rad of alpha (negative: statically stable)
    pitch_authority: float  # Me, rad/s² per unit elevator (negative on JSBSim's + nose-down elevator)
    speed_authority: float  # Xt, m/s² per unit throttle
    trim_throttle: float
    trim_aileron: float
    trim_rudder: float
    trim_pitch_rad: float
    alpha_margin_rad: float  # alpha above zero lift at trim, from alpha at two trimmed speeds

    def to_dict(self) -> dict:
        return asdict(self)


def _fit(rows: list[list[float]], ydot: list[float]) -> np.ndarray:
    a, y = np.asarray(rows, float), np.asarray(ydot, float)
    coef, *_ = np.linalg.lstsq(a, y, rcond=None)
    return coef


class _Probe:
    """One throwaway model re-trimmed before each experiment; ``run`` records named properties."""

    PROPS = {
        "p": "velocities/p-rad_sec",
        "q": "velocities/q-rad_sec",
        "beta": "aero/beta-rad",
        "alpha": "aero/alpha-rad",
        "theta": "attitude/theta-rad",
        "vt": "velocities/vtrue-fps",
    }

    def __init__(self, aircraft: str, tas_mps: float, alt_m: float, terrain_m: float):
        self.aircraft, self.tas, self.alt, self.terrain = aircraft, tas_mps, alt_m, terrain_m
        self.fdm = airframes.load_model(aircraft, 1.0 / RATE_HZ)
        self.fdm["ic/lat-geod-deg"] = 47.0
        self.fdm["ic/long-gc-deg"] = 8.0

    def trim(self) -> dict:
        if not airframes.trims(self.fdm, self.tas, self.alt, self.terrain):
            raise SimulatorError(
                f"{self.aircraft} does not trim at {self.tas:g} m/s, {self.alt:g} m (see `mission aircraft`)"
            )
        f = self.fdm
        return {
            k: f[v]
            for k, v in {
                "aileron": "fcs/aileron-cmd-norm",
                "elevator": "fcs/elevator-cmd-norm",
                "rudder": "fcs/rudder-cmd-norm",
                "throttle": "fcs/throttle-cmd-norm",
                "theta": "attitude/theta-rad",
                "alpha": "aero/alpha-rad",
            }.items()
        }

    def run(self, surface: str, trim_value: float, schedule: list[tuple[float, float]]) -> dict[str, np.ndarray]:
        """Fly ``schedule`` ([(seconds, offset)]) on ``fcs/<surface>-cmd-norm`` about its trim;
        return each property sampled every step, and the applied offset ``u``."""
        f = self.fdm
        out: dict[str, list[float]] = {k: [] for k in (*self.PROPS, "u")}
        backlash = self.aircraft == "c172x" and surface in ("elevator", "aileron")
        for seconds, offset in schedule:
            f[f"fcs/{surface}-cmd-norm"] = trim_value + offset
            for _ in range(int(round(seconds * RATE_HZ))):
                if backlash and surface == "elevator":  # as the backend flies it: dead bands compensated
                    f["fcs/elevator-cmd-norm"] = c172x.elevator_command(
                        trim_value + offset, f["fcs/pitch-trim-cmd-norm"], f["fcs/elevator-pos-rad"]
                    )
                elif backlash:
                    f["fcs/aileron-cmd-norm"] = c172x.aileron_command(
                        trim_value + offset, f["fcs/left-aileron-pos-rad"]
                    )
                f.run()
                for k, prop in self.PROPS.items():
                    out[k].append(f[prop])
                out["u"].append(offset)
        f[f"fcs/{surface}-cmd-norm"] = trim_value
        arrays = {k: np.asarray(v) for k, v in out.items()}
        arrays["vt"] = arrays["vt"] * airframes.FT_M
        return arrays


def _derivative(x: np.ndarray) -> np.ndarray:
    return np.gradient(x, 1.0 / RATE_HZ)


def _alpha_margin(probe: _Probe, alpha_rad: float) -> float:
    """alpha - alpha_zero_lift at the probe's speed V: level flight needs CL ~ 1/V², so with
    alpha2 trimmed at k*V, ``alpha - alpha0 = (alpha - alpha2) / (1 - 1/k²)``. Tries a faster
    then a slower second speed (the trim range may end at V); 0 if neither trims."""
    v = probe.tas
    for k in (1.15, 0.9):
        probe.tas = v * k
        try:
            other = probe.trim()["alpha"]
        except SimulatorError:
            continue
        finally:
            probe.tas = v
        return max((alpha_rad - other) / (1.0 - 1.0 / k**2), 0.0)
    return 0.0


def identify(aircraft: str, tas_mps: float, alt_m: float, terrain_m: float) -> Response:
    """Measure ``aircraft``'s :class:`Response` at ``tas_mps`` (true) and ``alt_m`` (above sea)."""
    airframes.inspect(aircraft)
    probe = _Probe(aircraft, tas_mps, alt_m, terrain_m)

    trim = probe.trim()
    alpha_margin = _alpha_margin(probe, trim["alpha"])
    trim = probe.trim()
    roll = probe.run("aileron", trim["aileron"], [(0.4, AILERON_STEP), (0.4, -AILERON_STEP), (0.4, 0.0)])
    lp, la = _fit(np.column_stack([roll["p"], roll["u"]]).tolist(), _derivative(roll["p"]).tolist())

    trim = probe.trim()
    beta0 = probe.fdm["aero/beta-rad"]
    yaw = probe.run("rudder", trim["rudder"], [(1.5, RUDDER_STEP)])
    kb = (float(np.mean(yaw["beta"][int(1.0 * RATE_HZ) :])) - beta0) / RUDDER_STEP

    trim = probe.trim()
    pitch = probe.run("elevator", trim["elevator"], [(0.4, ELEVATOR_STEP), (0.4, -ELEVATOR_STEP), (0.4, 0.0)])
    mq, ma, me = _fit(
        np.column_stack([pitch["q"], pitch["alpha"] - trim["alpha"], pitch["u"]]).tolist(),
        _derivative(pitch["q"]).tolist(),
    )

    trim = probe.trim()
    # Step toward the side with room (a trim near full throttle steps down).
    step = THROTTLE_STEP if trim["throttle"] + THROTTLE_STEP <= 1.0 else -THROTTLE_STEP
    speed = probe.run("throttle", trim["throttle"], [(1.0, step)])
    gained = speed["vt"][-1] - tas_mps + G_MPS2 * float(np.sum(speed["theta"] - trim["theta"])) / RATE_HZ
    xt = gained / (1.0 * step)

    resp = Response(
        tas_mps=float(tas_mps),
        alt_m=float(alt_m),
        roll_damping=float(lp),
        roll_authority=float(la),
        sideslip_per_rudder=float(kb),
        pitch_damping=float(mq),
        pitch_stiffness=float(ma),
        pitch_authority=float(me),
        speed_authority=float(xt),
        trim_throttle=float(trim["throttle"]),
        trim_aileron=float(trim["aileron"]),
        trim_rudder=float(trim["rudder"]),
        trim_pitch_rad=float(trim["theta"]),
        alpha_margin_rad=float(alpha_margin),
    )
    bad = [k for k, v in resp.to_dict().items() if not math.isfinite(v)]
    if bad:
        raise SimulatorError(f"{aircraft}: identification at {tas_mps:g} m/s gave no finite {', '.join(bad)}")
    return resp


# -- cache ------------------------------------------------------------------------------------
# Identification is cheap (~0.1 s) but runs at every vehicle start; results are kept per
# (airframe, speed, altitude) in the user's cache. Never required: any failure to read or write
# it just identifies again. Bump CACHE_VERSION when the experiments or Response change.
CACHE_VERSION = 3


def cache_path() -> Path:
    root = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(root) / "circumnav" / f"identify-v{CACHE_VERSION}.json"


def _cache_key(aircraft: str, tas_mps: float, alt_m: float, terrain_m: float) -> str:
    import jsbsim

    return f"{jsbsim.__version__}|{aircraft}|{tas_mps:.2f}|{alt_m:.1f}|{terrain_m:.1f}"


def identify_cached(aircraft: str, tas_mps: float, alt_m: float, terrain_m: float) -> Response:
    """:func:`identify`, through the user cache (see :func:`cache_path`)."""
    path, key = cache_path(), _cache_key(aircraft, tas_mps, alt_m, terrain_m)
    try:
        table = json.loads(path.read_text())
        return Response(**table[key])
    except (OSError, ValueError, KeyError, TypeError):
        table = None
    resp = identify(aircraft, tas_mps, alt_m, terrain_m)
    try:
        if not isinstance(table, dict):
            try:
                table = json.loads(path.read_text())
            except (OSError, ValueError):
                table = {}
        table = table if isinstance(table, dict) else {}
        table[key] = resp.to_dict()
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(f".{os.getpid()}.tmp")
        tmp.write_text(json.dumps(table, indent=0, sort_keys=True))
        os.replace(tmp, path)  # atomic: concurrent vehicle starts never read half a file
    except OSError:
        pass
    return resp
