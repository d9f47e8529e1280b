"""The figure of docs/guides/wind.md: config/wind.toml flown in both wind modes (batch simulator).

    python bench/wind_figure.py [OUT.png]     (default docs/img/wind-modes.png)

Left: ground tracks with the wind arrow; middle: ground distance / expected radius over time;
right: airspeed and ground speed of the slowest aircraft (3) in the last two laps.
"""

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from mission.plan import build_plan  # noqa: E402
from mission.scenario import load_scenario  # noqa: E402
from mission.sim.run import simulate  # noqa: E402
from mission.sim.wind_scenes import with_wind  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent


def main():
    out = Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT / "docs" / "img" / "wind-modes.png"
    base = load_scenario(ROOT / "config" / "wind.toml")
    w = base.wind
    fig, axes = plt.subplots(2, 3, figsize=(15, 9.5))
    for row, mode in enumerate(("ground", "air")):
        sc = with_wind(base, w.speed_mps, w.from_deg, w.turbulence, w.seed, mode)
        plan = build_plan(sc)
        summary, res = simulate(plan, sc.sim.duration_s, sc.sim.dt_s, traces=True)
        ax, ax_d, ax_v = axes[row]
        for k, v in enumerate(plan.vehicles):
            ax.plot(res.trace_x[:, k], res.trace_y[:, k], lw=0.7, label=f"{v.id} ({v.role})")
            ax_d.plot(res.trace_t, np.hypot(res.trace_x[:, k], res.trace_y[:, k]) / v.radius_expected, lw=0.8,
                      label=str(v.id))  # fmt: skip
        wx, wy = w.velocity_enu
        n = float(np.hypot(wx, wy)) or 1.0
        ax.annotate("", xy=(0.12 + 0.08 * wx / n, 0.88 + 0.08 * wy / n), xytext=(0.12, 0.88), xycoords="axes fraction",
                    arrowprops=dict(arrowstyle="->", lw=2, color="k"))  # fmt: skip
        ax.text(0.02, 0.96, f"wind {w.speed_mps:g} m/s from {w.from_deg:g} deg, {w.turbulence}", fontsize=8,
                transform=ax.transAxes)  # fmt: skip
        ax.plot(0, 0, "k*")
        ax.set_aspect("equal")
        ax.set_title(f'wind_mode = "{mode}": ground tracks')
        ax.legend(fontsize=7, loc="lower right")
        conv = sum(v["converged"] for v in summary["vehicles"])
        ax_d.set_title(f"ground distance / expected radius ({conv}/5 converged in wind)")
        ax_d.set_ylim(0.5, 1.6)
        ax_d.axhline(1.0, color="k", lw=0.5)
        ax_d.set_xlabel("t (s)")
        ax_d.legend(fontsize=7)
        k = 2  # aircraft 3, the slowest (22 m/s)
        last = res.trace_t >= res.trace_t[-1] - 150.0
        ax_v.plot(res.trace_t[last], res.trace_airspeed[last, k], label="airspeed")
        ax_v.plot(res.trace_t[last], res.trace_ground_speed[last, k], label="ground speed")
        ax_v.set_title("aircraft 3: airspeed and ground speed (m/s)")
        ax_v.set_xlabel("t (s)")
        ax_v.legend(fontsize=8)
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=90)
    print(out)


if __name__ == "__main__":
    main()
