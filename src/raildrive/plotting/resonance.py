"""Figures of ``raildrive reproduce resonance`` (the study's Figures 11-17 and the evidence figures).

Matplotlib (Agg, imported lazily); every PNG is written atomically (temporary file, fsync, rename,
mode 0644). No physics here: everything is drawn from a
:class:`~raildrive.reproduce.resonance_record.ResonanceReproduction`. Units at this edge: km/h, N·m, Hz, s.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..design.excitation import FIGURE14_LINES

if TYPE_CHECKING:  # pragma: no cover
    from ..reproduce.resonance_record import ResonanceReproduction

__all__ = ["plot_all", "save_png"]

DPI = 130
FIG16_RATIOS = (0.85, 0.90, 1.00, 1.05, 1.20, 1.50, 2.05)


def _figure(width: float, height: float, rows: int = 1, cols: int = 1, **kw: Any):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(rows, cols, squeeze=False, **kw)
    return fig, axes


def save_png(fig: Any, path: str | Path, dpi: int = DPI) -> Path:
    """Write a figure as PNG atomically; returns the path."""
    from ..io._atomic import atomic_output

    path = Path(path)
    with atomic_output(path) as tmp:
        with open(tmp, "wb") as fh:
            fig.savefig(fh, format="png", dpi=dpi)
    return path


def _minmax(t: np.ndarray, x: np.ndarray, bin_s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Lower and upper envelope per bin: what a dense oscillation looks like at figure resolution."""
    n = max(1, round(bin_s / (t[1] - t[0])))
    m = (x.size // n) * n
    xb = x[:m].reshape(-1, n)
    tb = t[:m].reshape(-1, n).mean(axis=1)
    return tb, xb.min(axis=1), xb.max(axis=1)


def fig11(rep: ResonanceReproduction, out: Path) -> list[Path]:
    from .campbell import plot_campbell

    a = plot_campbell(rep.campbell, out / "fig11-campbell.png", f_range=(0.0, 2500.0))
    b = plot_campbell(
        rep.campbell,
        out / "fig11-campbell-zoom.png",
        f_range=(450.0, 720.0),
        speed_range_kmh=(40.0, float(rep.campbell.speeds[-1]) * 3.6),
    )
    return [a, b]


def fig12(rep: ResonanceReproduction, out: Path) -> Path:
    r = rep.nominal_result
    w = rep.nominal.window
    t = np.asarray(r.time)
    x = np.asarray(r["torque_k_R"])
    fig, ax = _figure(10.0, 8.0, 3, 1)
    ax[0, 0].plot(t, np.asarray(r["v"]) * 3.6, color="tab:blue")
    ax[0, 0].set_ylabel("vehicle speed [km/h]")
    ax[0, 0].set_xlabel("time [s]")
    ax[0, 0].grid(True, lw=0.3)
    tb, lo, hi = _minmax(t, x, 0.005)
    ax[1, 0].fill_between(tb, lo / 1e3, hi / 1e3, color="tab:gray", lw=0)
    ax[1, 0].plot(tb, 0.5 * (lo + hi) / 1e3, color="k", lw=0.6)
    inside = (t >= w.t_start) & (t <= w.t_end)
    y0, y1 = float(x[inside].min()) / 1e3, float(x[inside].max()) / 1e3
    pad = 0.1 * (y1 - y0)
    from matplotlib.patches import Rectangle

    ax[1, 0].add_patch(
        Rectangle((w.t_start, y0 - pad), w.t_end - w.t_start, y1 - y0 + 2 * pad, fill=False, ec="red", lw=1.5)
    )
    ax[1, 0].annotate(
        f"resonance window {w.t_start:.2f}-{w.t_end:.2f} s",
        (w.t_start, y1 + pad),
        xytext=(-5, 2),
        textcoords="offset points",
        ha="right",
        va="bottom",
        color="red",
        fontsize=8,
    )
    ax[1, 0].set_ylabel("pinion torque torque_k_R [kN·m]")
    ax[1, 0].set_xlabel("time [s]")
    ax[1, 0].grid(True, lw=0.3)
    near = (t >= w.t_peak - 0.025) & (t <= w.t_peak + 0.025)
    ax[2, 0].plot(t[near], x[near] / 1e3, color="k", lw=0.8)
    ax[2, 0].set_ylabel("pinion torque [kN·m]")
    ax[2, 0].set_xlabel(f"time [s] (50 ms around the peak at {w.t_peak:.2f} s, {rep.nominal.speed * 3.6:.1f} km/h)")
    ax[2, 0].grid(True, lw=0.3)
    start = "66 km/h (--quick)" if rep.quick else "standstill"
    fig.suptitle(
        f"Figure 12: acceleration from {start} to {rep.nominal.v_end * 3.6:.0f} km/h "
        f"(8 kN·m, 1 kN·m/s), f_PWM = {rep.params.inverter.f_carrier:g} Hz"
    )
    return save_png(fig, out / "fig12-acceleration.png")


def fig13(rep: ResonanceReproduction, out: Path) -> Path:
    nom = rep.nominal
    spec = nom.window.spectrum
    fig, ax = _figure(10.0, 6.5, 2, 1)
    keep = spec.f <= 1500.0
    ax[0, 0].semilogy(spec.f[keep], np.maximum(spec.value[keep], 1e-3), color="k", lw=0.7)
    ax[0, 0].set_xlim(0, 1500)
    ax[0, 0].set_xlabel("frequency [Hz]")
    ax[0, 0].set_ylabel("amplitude [N·m]")
    ax[0, 0].grid(True, lw=0.3)
    ax[0, 0].set_title(
        f"Figure 13: FFT of the pinion torque over the resonance window "
        f"{nom.window.t_start:.2f}-{nom.window.t_end:.2f} s (Hann, linear detrend)"
    )
    zoom = (spec.f >= 500.0) & (spec.f <= 640.0)
    ax[1, 0].plot(spec.f[zoom], spec.value[zoom], color="k", lw=1.0)
    ax[1, 0].axvline(
        nom.eigenfrequency_hz,
        color="tab:green",
        ls="--",
        lw=1,
        label=f"5th eigenfrequency {nom.eigenfrequency_hz:.1f} Hz",
    )
    ax[1, 0].axvline(
        nom.line_frequency_hz,
        color="tab:red",
        ls=":",
        lw=1.2,
        label=f"{nom.line.label} at {nom.time_s:.2f} s: {nom.line_frequency_hz:.1f} Hz",
    )
    cur, fcur = nom.nearest_current
    ax[1, 0].axvline(
        fcur, color="tab:purple", ls="-.", lw=1, label=f"nearest current sideband {cur.label}: {fcur:.1f} Hz"
    )
    ax[1, 0].plot([nom.window.f_peak], [nom.window.magnitude], "o", mfc="none", mec="red")
    ax[1, 0].annotate(
        f"{nom.window.f_peak:.1f} Hz, {nom.window.magnitude:.0f} N·m",
        (nom.window.f_peak, nom.window.magnitude),
        xytext=(6, 0),
        textcoords="offset points",
        fontsize=9,
    )
    ax[1, 0].set_xlabel("frequency [Hz]")
    ax[1, 0].set_ylabel("amplitude [N·m]")
    ax[1, 0].legend(fontsize=8, loc="upper left")
    ax[1, 0].grid(True, lw=0.3)
    return save_png(fig, out / "fig13-fft.png")


def fig14(rep: ResonanceReproduction, out: Path) -> Path:
    pts = rep.harmonics
    v = np.array([p.speed * 3.6 for p in pts])
    fig, ax = _figure(10.0, 7.0, 2, 1, sharex=True)
    labels = [lab for lab in FIGURE14_LINES if any(ln.label == lab for ln in pts[0].lines)]
    for lab in labels:
        kind = next(ln.kind for ln in pts[0].lines if ln.label == lab)
        style = {"pwm-torque": "-o", "pwm-current": "--x", "harmonic": ":s", "mesh": "-.d"}[kind]
        for row, ch in ((0, "torque_k_R"), (1, "M_e")):
            y = np.array([p.of(lab, ch) for p in pts])
            ax[row, 0].semilogy(v, np.maximum(y, 1e-3), style, ms=4, label=f"{lab} ({kind})")
    ax[0, 0].set_ylabel("pinion torque torque_k_R [N·m]")
    ax[1, 0].set_ylabel("motor air-gap torque M_e [N·m]")
    ax[1, 0].set_xlabel("vehicle speed [km/h] (constant-speed runs at full torque)")
    for a in ax[:, 0]:
        a.grid(True, which="both", lw=0.3)
        a.set_ylim(1e-3, 3e3)
    ax[0, 0].legend(fontsize=7, ncols=3, loc="lower right")
    ax[0, 0].set_title(
        "Figure 14: magnitudes of the excitation lines against speed (values at 1e-3 are below the plot: absent)"
    )
    return save_png(fig, out / "fig14-harmonics-vs-speed.png")


def fig15(rep: ResonanceReproduction, out: Path) -> Path:
    cs = rep.stiffness
    r = np.array([c.ratio for c in cs]) * 100
    fig, ax = _figure(8.0, 5.0)
    a = ax[0, 0]
    a.plot(r, [c.eigenfrequency_5_hz for c in cs], "o-", color="tab:blue", label="5th eigenfrequency")
    a.axhline(560.0, color="tab:red", ls="--", lw=1, label="560 Hz (the study's limit)")
    f_end = rep.nominal.line_frequency_hz
    a.axhline(
        f_end,
        color="tab:gray",
        ls=":",
        lw=1,
        label=f"{rep.nominal.line.label} at the resonance: {f_end:.1f} Hz",
    )
    a.set_xlabel("k_R / k_R,nominal [%]")
    a.set_ylabel("frequency [Hz]")
    a.grid(True, lw=0.3)
    a.legend(fontsize=8)
    a.set_title("Figure 15: 5th eigenfrequency against the rotor-shaft stiffness")
    return save_png(fig, out / "fig15-eigenfrequency-vs-stiffness.png")


def fig16(rep: ResonanceReproduction, out: Path) -> Path:
    from ..simulation import Result

    chosen = [c for c in rep.stiffness if any(abs(c.ratio - q) < 1e-9 for q in FIG16_RATIOS) and c.result_file]
    fig, ax = _figure(
        12.0, 1.5 + 1.5 * len(chosen), len(chosen), 2, sharex="col", sharey="col",
        gridspec_kw={"width_ratios": [1.0, 1.4]},
    )
    t_zoom = None
    y_lo, y_hi = np.inf, -np.inf
    for row, c in enumerate(chosen):
        r = rep.nominal_result if abs(c.ratio - 1.0) < 1e-9 else Result.load(c.result_file)
        t = np.asarray(r.time)
        t_zoom = max(float(t[0]) + 0.5, float(t[-1]) - 10.0) if t_zoom is None else t_zoom
        tb, lo, hi = _minmax(t, np.asarray(r["torque_k_R"]), 0.005)
        colour = "tab:red" if abs(c.ratio - 1.0) < 1e-9 else "tab:gray"
        for col in (0, 1):
            ax[row, col].fill_between(tb, lo / 1e3, hi / 1e3, color=colour, lw=0)
            ax[row, col].grid(True, lw=0.3)
        sel = tb >= t_zoom
        ax[row, 1].set_xlim(t_zoom, float(t[-1]))
        y_lo, y_hi = min(y_lo, float(lo[sel].min()) / 1e3), max(y_hi, float(hi[sel].max()) / 1e3)
        ax[row, 1].text(
            0.01,
            0.95,
            f"k_R {c.ratio:.0%}: f5 = {c.eigenfrequency_5_hz:.1f} Hz, largest amplitude "
            f"{c.envelope:.0f} N·m at {c.speed * 3.6:.1f} km/h",
            transform=ax[row, 1].transAxes,
            fontsize=8,
            va="top",
        )
        ax[row, 0].set_ylabel(f"k_R {c.ratio:.0%}\npinion torque [kN·m]", fontsize=8)
        ax[row, 1].set_ylabel("[kN·m]", fontsize=8)
    if np.isfinite(y_lo):
        pad = 0.05 * (y_hi - y_lo)
        ax[0, 1].set_ylim(y_lo - pad, y_hi + 2 * pad)  # shared by the column: amplitudes compare directly
    ax[-1, 0].set_xlabel("time [s]")  # shared by the column
    ax[-1, 1].set_xlabel("time [s] (last part of the run, zoomed)")
    fig.suptitle("Figure 16: pinion driving torque torque_k_R for rotor-shaft stiffnesses 85-205 % of nominal")
    return save_png(fig, out / "fig16-torque-vs-stiffness.png")


def fig17(rep: ResonanceReproduction, out: Path) -> Path:
    cs = rep.stiffness
    r = np.array([c.ratio for c in cs]) * 100
    ref = rep.reference
    fig, ax = _figure(8.0, 5.0)
    a = ax[0, 0]
    a.plot(
        r,
        [c.fft_magnitude for c in cs],
        "o-",
        color="tab:blue",
        label="FFT magnitude of the resonance window",
    )
    a.plot(r, [c.envelope for c in cs], "s--", color="tab:orange", label="largest amplitude (band envelope)")
    a.axhline(0.5 * ref.fft_magnitude, color="tab:blue", ls=":", lw=0.8, label="half of the nominal FFT magnitude")
    a.axhline(0.5 * ref.envelope, color="tab:orange", ls=":", lw=0.8, label="half of the nominal amplitude")
    a.set_xlabel("k_R / k_R,nominal [%]")
    a.set_ylabel("pinion torque near f5 [N·m]")
    a.set_ylim(bottom=0)
    a.grid(True, lw=0.3)
    a.legend(fontsize=8)
    a.set_title("Figure 17: resonant component of the 5th eigenfrequency against k_R")
    return save_png(fig, out / "fig17-magnitude-vs-stiffness.png")


def evidence(rep: ResonanceReproduction, out: Path) -> Path:
    """Phase current against motor torque at the top speed: sidebands f_PWM ± 2f1 versus f_PWM ± 3f1."""
    pt = rep.harmonics[-1]
    f_c = rep.params.inverter.f_carrier
    fig, ax = _figure(10.0, 6.5, 2, 1, sharex=True)
    for row, ch, unit in ((0, "i_1alpha", "A"), (1, "M_e", "N·m")):
        s = pt.spectra[ch]
        keep = (s.f >= 350.0) & (s.f <= 1100.0)
        ax[row, 0].semilogy(s.f[keep], np.maximum(s.value[keep], 1e-3), color="k", lw=0.7)
        for n, style, colour in (
            (2, "--", "tab:purple"),
            (-2, "--", "tab:purple"),
            (3, "-", "tab:red"),
            (-3, "-", "tab:red"),
        ):
            ax[row, 0].axvline(f_c + n * pt.f1_hz, ls=style, color=colour, lw=0.8, alpha=0.7)
        ax[row, 0].set_ylabel(f"{ch} amplitude [{unit}]")
        ax[row, 0].grid(True, which="both", lw=0.3)
    ax[1, 0].set_xlabel("frequency [Hz]")
    ax[0, 0].set_title(
        f"{pt.speed * 3.6:.0f} km/h, f1 = {pt.f1_hz:.2f} Hz: dashed f_PWM ± 2f1 (current sidebands, "
        "study Eq. 18), solid f_PWM ± 3f1 (torque lines)",
        fontsize=9,
    )
    return save_png(fig, out / "evidence-current-vs-torque.png")


def damping_figure(rep: ResonanceReproduction, out: Path) -> Path | None:
    if not rep.damping:
        return None
    fig, ax = _figure(8.0, 5.0)
    a = ax[0, 0]
    groups: dict[tuple[float, float], dict[float, Any]] = {}
    for c in rep.damping:
        groups.setdefault((c.extra["zeta_k_G2C2"], c.extra["zeta_k_mesh"]), {})[c.ratio] = c
    rows = []
    for by_ratio in groups.values():
        if 1.0 in by_ratio:
            z5 = by_ratio[1.0].extra["zeta_5"]
            rows.append((z5, {q: by_ratio[q].envelope / by_ratio[1.0].envelope for q in by_ratio}))
    rows.sort()
    z = np.array([r[0] for r in rows]) * 100
    for q, style in ((0.85, "o-"), (1.20, "s--")):
        a.plot(z, [r[1].get(q, np.nan) for r in rows], style, label=f"k_R {q:.0%}: amplitude / nominal amplitude")
    a.axhline(0.5, color="tab:red", ls=":", lw=1, label="half")
    a.set_xlabel("damping ratio of the 5th mode ζ5 [%] (k_G2C2 2-5 %, k_mesh 3-7 %)")
    a.set_ylabel("relative resonant amplitude [-]")
    a.set_ylim(0, 1.1)
    a.grid(True, lw=0.3)
    a.legend(fontsize=8)
    a.set_title("Damping sensitivity of the stiffness study")
    return save_png(fig, out / "damping-sensitivity.png")


def plot_all(rep: ResonanceReproduction, out: str | Path) -> list[Path]:
    """Draw every figure into ``out``; returns the files written."""
    out = Path(out)
    paths = fig11(rep, out)
    paths += [
        fig12(rep, out),
        fig13(rep, out),
        fig14(rep, out),
        fig15(rep, out),
        fig16(rep, out),
        fig17(rep, out),
        evidence(rep, out),
    ]
    extra = damping_figure(rep, out)
    if extra is not None:
        paths.append(extra)
    return paths
