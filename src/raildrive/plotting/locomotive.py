"""Figures of ``raildrive reproduce locomotive`` (the study's Fig. 22 on the locomotive in a curve)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from .timeseries import save_figure

AXLES = (1, 2, 3, 4)
#: Every n-th output sample drawn for the slow channels (motor torque ripple, slip, loads, speeds): 725 Hz at the
#: reproduction's 2900 Hz, far above what the eye resolves on a 20 s axis.
DECIMATE = 4
COLORS = {"standard": "tab:red", "improved": "tab:blue"}


def plot_fig22(comp: Any, path: str | Path) -> Path:
    """Per axle (rows): the axle twist (high-passed), the motor torque and its limit, ``i_1q`` (high-passed) with
    the detector's envelope and threshold; standard (red) and improved (blue) protection."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(15, 11), layout="constrained")
    axes = fig.subplots(4, 3, sharex=True, squeeze=False)
    thr = comp.improved.params.detector.threshold
    for i, a in enumerate(AXLES):
        for run in (comp.standard, comp.improved):
            s = run.panels[a]
            c = COLORS[run.name]
            axes[i, 0].plot(s["t"], s["twist_hp"] * 1e3, color=c, lw=0.5, label=run.name)
            axes[i, 1].plot(s["t_out"][::DECIMATE], s["M_e"][::DECIMATE] * 1e-3, color=c, lw=0.3, alpha=0.5)
            axes[i, 1].plot(s["t_out"], s["M_lim"] * 1e-3, color=c, lw=1.2, label=f"{run.name}: limit")
            axes[i, 2].plot(s["t"], s["iq_hp"], color=c, lw=0.4, alpha=0.6)
            axes[i, 2].plot(s["t_c"], s["envelope"], color=c, lw=1.2, label=f"{run.name}: detector envelope")
        axes[i, 2].axhline(thr, color="k", ls="--", lw=0.8, label="threshold")
        axes[i, 2].set_ylim(-3 * thr, 3 * thr)
        t_ev = comp.standard.values["event_s"] if a == comp.standard.focus else None
        for j in range(3):
            if t_ev is not None:
                axes[i, j].axvline(t_ev, color="0.5", ls=":", lw=0.8)
            axes[i, j].grid(alpha=0.3)
        axes[i, 0].set_ylabel(f"axle {a}\naxle twist (mrad)")
        axes[i, 1].set_ylabel("motor torque (kN·m)")
        axes[i, 2].set_ylabel("i_1q high-passed (A)")
    axes[0, 0].legend(loc="upper left", fontsize=8)
    axes[0, 1].legend(loc="lower left", fontsize=8)
    axes[0, 2].legend(loc="upper left", fontsize=8)
    for j in range(3):
        axes[3, j].set_xlabel("time (s)")
    c = comp.case
    fig.suptitle(f"Fig. 22 on the locomotive: R {c.radius:g} m, cant {c.cant * 1e3:g} mm, {c.speed * 3.6:.0f} km/h, "
                 f"'{c.condition}' on the {c.rail} rail (dotted: the oscillating axle reaches the zone)")
    return save_figure(fig, path)


def plot_overview(comp: Any, path: str | Path) -> Path:
    """Slip velocity and wheel loads of every axle (standard run), speed and reference speed."""
    from matplotlib.figure import Figure

    r = comp.standard.result
    fig = Figure(figsize=(11, 8), layout="constrained")
    ax = fig.subplots(3, 1, sharex=True)
    k = DECIMATE
    t = r.time[::k]
    for a in AXLES:
        ax[0].plot(t, r[f"slip_W1_{a}"][::k], lw=0.7, label=f"axle {a} W1 (inner)")
        ax[1].plot(t, r[f"Q_W1_{a}"][::k] * 1e-3, lw=0.5, label=f"axle {a} W1")
        ax[1].plot(t, r[f"Q_W2_{a}"][::k] * 1e-3, lw=0.5, ls="--", label=f"axle {a} W2")
    ax[2].plot(t, r["v"][::k] * 3.6, "k", label="vehicle")
    ax[2].plot(t, r["v_ref_1"][::k] * 3.6, "tab:orange", lw=0.8, label="protection's reference")
    ax[0].set_ylabel("slip velocity (m/s)")
    ax[1].set_ylabel("wheel load (kN)")
    ax[2].set_ylabel("speed (km/h)")
    ax[2].set_xlabel("time (s)")
    for x in ax:
        x.grid(alpha=0.3)
        x.legend(fontsize=7, ncol=4)
    fig.suptitle("The standard protection's run: slip of the inner wheels, wheel loads, speeds")
    return save_figure(fig, path)


def plot_all_axles(both: dict[str, Any], path: str | Path) -> Path:
    """All axles on the leaf film: the reference speed against the true speed, the wheel speeds, the limits."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(11, 8), layout="constrained")
    ax = fig.subplots(3, 1, sharex=True)
    for name, s in both["_series"].items():
        c = COLORS[name]
        t = s["t"]
        ax[0].plot(t, s["reference_error"], color=c, label=f"{name}: reference - true speed")
        for a in AXLES:
            ax[1].plot(t, s["wheel_slip"][a], color=c, lw=0.5, alpha=0.4 + 0.15 * a)
            ax[2].plot(t, s["M_lim"][a] * 1e-3, color=c, lw=0.8)
    ax[0].set_ylabel("m/s")
    ax[1].set_ylabel("rotor's wheel speed - true speed (m/s)")
    ax[2].set_ylabel("torque limit (kN·m)")
    ax[2].set_xlabel("time (s)")
    for x in ax:
        x.grid(alpha=0.3)
    ax[0].legend(fontsize=8)
    fig.suptitle("All axles on the leaf film (both rails): the minimum-speed reference follows the slipping axles")
    return save_figure(fig, path)


def plot_sweep(sweep: dict[str, Any], path: str | Path) -> Path:
    """Peak axle torsion and tractive-effort loss per case, standard against improved."""
    from matplotlib.figure import Figure

    rows = sweep["cases"]
    labels = sorted({(r["radius_m"], r["condition"], r["trailing_mass_t"]) for r in rows})
    x = np.arange(len(labels))
    fig = Figure(figsize=(12, 7), layout="constrained")
    ax = fig.subplots(2, 1, sharex=True)
    for k, prot in enumerate(("standard", "improved")):
        by = {(r["radius_m"], r["condition"], r["trailing_mass_t"]): r for r in rows if r["protection"] == prot}
        tw = [by[lab]["peak:torsion"] * 1e3 if lab in by else np.nan for lab in labels]
        lo = [by[lab]["loss:tractive_effort"] * 1e-3 if lab in by else np.nan for lab in labels]
        ax[0].bar(x + (k - 0.5) * 0.4, tw, 0.4, color=COLORS[prot], label=prot)
        ax[1].bar(x + (k - 0.5) * 0.4, lo, 0.4, color=COLORS[prot], label=prot)
    ax[0].set_ylabel("peak axle twist amplitude (mrad)")
    ax[1].set_ylabel("tractive-effort loss (kN·s)")
    ax[1].set_xticks(x, [f"R{r:g}\n{c}\n{m:g} t" for r, c, m in labels], fontsize=7)
    for a in ax:
        a.grid(alpha=0.3, axis="y")
        a.legend(fontsize=8)
    fig.suptitle("Sweep: radius x friction condition (inner rail) x train mass")
    return save_figure(fig, path)
