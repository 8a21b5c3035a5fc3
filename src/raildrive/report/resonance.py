"""The Markdown report of ``raildrive reproduce resonance``: study vs raildrive, figures, disagreements.

Only formatting and comparison here: every number comes from the
:class:`~raildrive.reproduce.resonance_record.ResonanceReproduction` (units converted at this edge), and every
verdict compares a number of the run with the study's value (:data:`~raildrive.reproduce.resonance_record.STUDY`)
under a tolerance of :data:`TOLERANCE`, which the report states next to the verdict.

One measure decides every verdict on the stiffness study: the **largest amplitude** of the pinion torque in the
band of the 5th eigenfrequency (√2 × the largest band RMS). The study's own measure, the FFT magnitude of the
resonance window, is shown beside it; it depends on the window's length, which differs from case to case
(a window that holds a sweeping line spreads its energy over more bins as it grows).
"""

from __future__ import annotations

import itertools
import math
from datetime import UTC, datetime
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .. import __version__
from ..design.excitation import FIGURE14_LINES
from ..parameters import DEFAULT_SET
from ..reproduce.resonance_record import CHANNEL, STUDY
from .markdown import Markdown, fmt

if TYPE_CHECKING:  # pragma: no cover
    from ..reproduce.resonance_record import ResonanceReproduction

__all__ = ["MEASURE", "TOLERANCE", "study_rows", "write_report"]

#: The measure of every verdict on the stiffness study (a key of ``ResonanceReproduction.criteria()``).
MEASURE = "envelope"

#: Tolerances of the verdicts against the study.
TOLERANCE = {
    # "close to 568 Hz": within 1 %, which a change of k_R by about 7 % makes (the k_R table of
    # docs/theory/drivetrain.md: +5 % of k_R gives +0.7 % of f5)
    "eigenfrequency_rel": 0.01,
    # FFT peak against 568 Hz and the line against 570 Hz: a few bins of the window's spectrum (0.8 Hz each),
    # and the response follows the line as it sweeps through the resonance
    "frequency_hz": 5.0,
    "time_s": 1.0,  # "around 27 s"
    "speed_kmh": 0.5,  # "86 km/h", printed to the km/h
    "omega_rel": 0.01,  # "165 rad/s", printed to three digits
    "half": 0.5,  # "removed": at most half the nominal amplitude
    # current sidebands in the torque and torque lines in the current, relative to the other family: below
    # these the two families are separated (the least-squares fit resolves lines 100 times weaker)
    "sideband_in_torque": 0.01,
    "torque_line_in_current": 0.05,
}


def _rel(a: float, b: float) -> str:
    return fmt(a / b if b else math.nan, ".2f")


def _hz(x: float) -> str:
    return f"{x:.1f} Hz"


def _agree(ok: bool, why: str) -> str:
    return f"{'agrees' if ok else 'disagrees'} ({why})"


def _cmp(ok: bool) -> str:
    return "≤" if ok else ">"


def _strongest(pt: Any, channel: str) -> tuple[str, float]:
    """The strongest line of ``channel`` at one speed: (label, magnitude)."""
    best = ("–", -1.0)
    for j, ln in enumerate(pt.lines):
        m = float(pt.magnitude[channel][j])
        if math.isfinite(m) and m > best[1]:
            best = (ln.label, m)
    return best


def _params_note(rep: ResonanceReproduction) -> str:
    """What the parameters are: the calibrated default, another shipped set, or changed by the user."""
    if rep.shipped_set == DEFAULT_SET:
        return (
            f"the shipped set `{DEFAULT_SET}`, whose chain was calibrated to the study's eigenfrequencies "
            "(docs/theory/drivetrain.md)"
        )
    if rep.shipped_set is not None:
        return f"the shipped set `{rep.shipped_set}`"
    return "parameters changed by --params/--set: the calibration of the shipped set does not apply"


def _span(cases: list[Any]) -> str:
    """``105 %–205 %`` of the ratios of ``cases`` (one ratio alone if there is one)."""
    lo, hi = cases[0].ratio, cases[-1].ratio
    return f"{lo:.0%}" if abs(hi - lo) < 1e-9 else f"{lo:.0%}–{hi:.0%}"


def _high(rep: ResonanceReproduction) -> list[Any]:
    """The stiffness cases above nominal."""
    return [c for c in rep.stiffness if c.ratio > 1.0 + 1e-9]


def _envelope_text(crit: dict[str, Any], rep: ResonanceReproduction) -> tuple[bool, bool, str]:
    """(falls, halved at every ratio >= 120 %, a sentence) for the amplitude above nominal."""
    m = crit[MEASURE]
    high = {r: v for r, v in m["relative"].items() if r >= 1.2 - 1e-9}
    falls, halved = bool(m["falls_with_stiffness_above_nominal"]), bool(m["half_at_120_and_above"])
    if not high:
        return falls, halved, "no ratio ≥ 120 % simulated"
    r_max = max(high, key=lambda r: high[r])
    text = (
        f"amplitude falls with stiffness above nominal: {'yes' if falls else 'no'}; at most half the nominal at "
        f"every ratio ≥ 120 %: {'yes' if halved else 'no'} (largest {high[r_max]:.2f} at {r_max:.0%}, "
        f"limit {TOLERANCE['half']:.1f})"
    )
    return falls, halved, text


def study_rows(rep: ResonanceReproduction) -> list[list[str]]:
    """The rows of the table "study vs raildrive": quantity, study, raildrive, agreement (with its tolerance)."""
    tol = TOLERANCE
    nom = rep.nominal
    ref = rep.reference
    crit = rep.criteria()
    rows: list[list[str]] = []

    f5, s5 = nom.eigenfrequency_hz, STUDY["eigenfrequency_5_hz"]
    lim = tol["eigenfrequency_rel"] * s5
    ok = abs(f5 - s5) <= lim
    rows.append(
        [
            "5th eigenfrequency of the torsion system",
            f"close to {s5:g} Hz (the resonance's {STUDY['resonance_hz']:g} Hz)",
            f"{_hz(f5)} (undamped, free-free; rigid rotation = 1st)",
            _agree(ok, f"|{f5:.1f} − {s5:g}| = {abs(f5 - s5):.1f} Hz {_cmp(ok)} {tol['eigenfrequency_rel']:.0%} "
                       f"= {lim:.1f} Hz") + f"; parameters: {_params_note(rep)}",
        ]
    )

    fp, sp = nom.window.f_peak, STUDY["resonance_hz"]
    ok = abs(fp - sp) <= tol["frequency_hz"]
    rows.append(
        [
            "Frequency of the resonance (FFT of the resonance window)",
            f"{sp:g} Hz",
            f"{_hz(fp)}, window {nom.window.t_start:.2f}–{nom.window.t_end:.2f} s found from the band RMS",
            _agree(ok, f"|{fp:.1f} − {sp:g}| = {abs(fp - sp):.1f} Hz {_cmp(ok)} {tol['frequency_hz']:g} Hz"),
        ]
    )

    fl, sl = nom.line_frequency_hz, STUDY["excitation_hz"]
    ok = abs(fl - sl) <= tol["frequency_hz"]
    kind = (
        "the line agrees: a current sideband"
        if nom.line.kind == "pwm-current"
        else f"the line differs: {nom.line.label} is a {nom.line.kind} line, not a current sideband (below)"
    )
    rows.append(
        [
            "Excitation line at the resonance",
            f"sideband of f_PWM at {sl:g} Hz (current sideband, Eq. 18)",
            f"{nom.line.label} ({nom.line.kind} line) = {_hz(fl)} at {nom.time_s:.2f} s (f1 = {nom.f1_hz:.2f} Hz); "
            f"nearest current sideband {nom.nearest_current[0].label} = {_hz(nom.nearest_current[1])}",
            f"frequency {'agrees' if ok else 'disagrees'} (|{fl:.1f} − {sl:g}| = {abs(fl - sl):.1f} Hz "
            f"{_cmp(ok)} {tol['frequency_hz']:g} Hz); {kind}",
        ]
    )

    st = STUDY["resonance_time_s"]
    start = "from 66 km/h (--quick)" if rep.quick else "from standstill"
    if rep.quick:
        verdict = "not comparable: --quick starts the run at 66 km/h"
    else:
        ok = abs(nom.time_s - st) <= tol["time_s"]
        verdict = _agree(ok, f"|{nom.time_s:.2f} − {st:g}| = {abs(nom.time_s - st):.2f} s {_cmp(ok)} "
                             f"{tol['time_s']:g} s")
    rows.append(
        [
            "Time of the resonance in the 0 → 86 km/h run",
            f"around {st:g} s",
            f"{nom.time_s:.2f} s at {nom.speed * 3.6:.1f} km/h (run {start}, trailing load "
            f"{rep.trailing_mass / 1e3:g} t per driven wheelset, ends at {nom.t_end:.2f} s, "
            f"{nom.v_end * 3.6:.1f} km/h)",
            verdict,
        ]
    )

    sv, sw = STUDY["top_speed_kmh"], STUDY["omega_R_top"]
    v_end, w_end = nom.v_end * 3.6, nom.omega_R_end
    ok_v = abs(v_end - sv) <= tol["speed_kmh"]
    ok_w = math.isfinite(w_end) and abs(w_end - sw) <= tol["omega_rel"] * sw
    rows.append(
        [
            "Top speed, rotor speed",
            f"{sv:g} km/h, ω_R ≈ {sw:g} rad/s",
            f"{v_end:.1f} km/h, ω_R = {w_end:.1f} rad/s",
            f"{'agrees' if ok_v and ok_w else 'disagrees'} (speed within {tol['speed_kmh']:g} km/h: "
            f"{'yes' if ok_v else 'no'}; ω_R within {tol['omega_rel']:.0%}: {'yes' if ok_w else 'no'})",
        ]
    )

    c85 = rep.case(0.85)
    if c85 is not None:
        s85 = STUDY["eigenfrequency_5_at_85_hz"]
        rows.append(
            [
                "5th eigenfrequency at 85 % of k_tR",
                f"under {s85:g} Hz",
                _hz(c85.eigenfrequency_5_hz),
                _agree(c85.eigenfrequency_5_hz < s85, f"{c85.eigenfrequency_5_hz:.1f} "
                       f"{'<' if c85.eigenfrequency_5_hz < s85 else '≥'} {s85:g} Hz"),
            ]
        )
        r_env = c85.envelope / ref.envelope
        ok = r_env <= tol["half"]
        rows.append(
            [
                "Resonance at 85 % of k_tR",
                'removed ("equivalent results" to 105–205 %)',
                f"amplitude {c85.envelope:.0f} N·m ({_rel(c85.envelope, ref.envelope)} of nominal); FFT "
                f"{c85.fft_magnitude:.0f} N·m ({_rel(c85.fft_magnitude, ref.fft_magnitude)}, for reference)",
                _agree(ok, f"amplitude {r_env:.2f} of nominal {_cmp(ok)} {tol['half']:.1f}"),
            ]
        )
    stiff = _high(rep)
    if stiff:
        text = "; ".join(
            f"{c.ratio:.0%}: amplitude {_rel(c.envelope, ref.envelope)}, FFT {_rel(c.fft_magnitude, ref.fft_magnitude)}"
            for c in stiff
        )
        falls, halved, what = _envelope_text(crit, rep)
        verdict = "agrees" if falls and halved else ("partly" if falls else "disagrees")
        rows.append(
            [
                f"Resonance at {_span(stiff)} of k_tR (relative to nominal)",
                "significantly reduced; magnitude falls with increasing stiffness",
                text,
                f"{verdict} ({what})",
            ]
        )
    if rep.harmonics:
        first, last = rep.harmonics[0], rep.harmonics[-1]
        lab, mag = _strongest(last, CHANNEL)
        want = STUDY["dominant_harmonic"]
        rows.append(
            [
                "Dominant harmonic of the driving torque (Figure 14)",
                f"the third multiple of f1 ({want})",
                f"{want}: {last.of(want, CHANNEL):.2f} N·m at {last.speed * 3.6:.0f} km/h; strongest "
                f"{lab} = {mag:.0f} N·m",
                _agree(lab == want, f"strongest line of {CHANNEL} at {last.speed * 3.6:.0f} km/h: {lab}"),
            ]
        )
        line = nom.line.label
        mags = [pt.of(line, "M_e") for pt in rep.harmonics]
        grows = all(b > a for a, b in itertools.pairwise(mags))
        rows.append(
            [
                "Magnitudes grow with speed (Figure 14)",
                "increasing magnitudes, as expected",
                f"{line} in the motor torque: "
                + ", ".join(f"{m:.3g}" for m in mags)
                + f" N·m at {', '.join(f'{pt.speed * 3.6:.0f}' for pt in rep.harmonics)} km/h",
                _agree(grows, f"rises at every step from {first.speed * 3.6:.0f} to {last.speed * 3.6:.0f} km/h: "
                              f"{'yes' if grows else 'no'}"),
            ]
        )
    return rows


def _exponent(rep: ResonanceReproduction, label: str) -> float:
    """Exponent n of M_e ∝ v^n of a line between the two highest speeds of the harmonic runs."""
    if len(rep.harmonics) < 2:
        return math.nan
    a, b = rep.harmonics[-2], rep.harmonics[-1]
    return math.log(b.of(label, "M_e") / a.of(label, "M_e")) / math.log(b.speed / a.speed)


def _stiffness_table(doc: Markdown, rep: ResonanceReproduction) -> None:
    ref = rep.reference
    rows = []
    for c in rep.stiffness:
        cross = rep.crossings_kmh.get(c.ratio) or []
        qs = rep.quasi_static.get(c.ratio)
        rows.append(
            [
                f"{c.ratio:.0%}",
                fmt(c.stiffness, ".3g"),
                fmt(c.eigenfrequency_5_hz, ".1f"),
                ", ".join(f"{v:.1f}" for v in cross) or "none",
                fmt(c.envelope, ".1f"),
                _rel(c.envelope, ref.envelope),
                fmt(c.fft_frequency_hz, ".1f"),
                fmt(c.fft_magnitude, ".1f"),
                _rel(c.fft_magnitude, ref.fft_magnitude),
                fmt(c.time_s, ".2f"),
                fmt(c.speed * 3.6, ".1f"),
                fmt(qs.amplitude if qs else None, ".1f"),
            ]
        )
    doc.table(
        [
            "k_R ratio",
            "k_R [N·m/rad]",
            "f5 [Hz]",
            f"Campbell crossing with {rep.nominal.line.label} [km/h]",
            "largest amplitude [N·m]",
            "amplitude rel.",
            "FFT peak [Hz]",
            "FFT magnitude [N·m]",
            "FFT rel.",
            "at [s]",
            "at [km/h]",
            "quasi-static estimate [N·m]",
        ],
        rows,
        "lrrlrrrrrrrr",
    )


def _harmonics_table(doc: Markdown, rep: ResonanceReproduction) -> None:
    present = {ln.label for ln in rep.harmonics[0].lines} if rep.harmonics else set()
    labels = [lab for lab in FIGURE14_LINES if lab in present]
    rows = []
    for pt in rep.harmonics:
        for ch, unit in ((CHANNEL, "N·m"), ("M_e", "N·m"), ("i_1alpha", "A")):
            rows.append(
                [f"{pt.speed * 3.6:.0f}", f"{pt.f1_hz:.2f}", f"{ch} [{unit}]"]
                + [fmt(pt.of(lab, ch), ".3g") for lab in labels]
            )
    doc.table(["km/h", "f1 [Hz]", "channel", *labels], rows, "rrl" + "r" * len(labels))


def _current_vs_torque(rep: ResonanceReproduction) -> str | None:
    """Current sidebands against torque lines at the top speed; None if the run does not separate them."""
    last = rep.harmonics[-1]

    def of(label: str, ch: str) -> float:
        return last.of(label, ch)

    side, line = "f_PWM-2f1", "f_PWM-3f1"
    in_torque = of(side, "M_e") / of(line, "M_e")
    in_current = of(line, "i_1alpha") / of(side, "i_1alpha")
    tol = TOLERANCE
    numbers = (
        f"at {last.speed * 3.6:.0f} km/h the phase current carries f_PWM − 2f1 = {of(side, 'i_1alpha'):.1f} A and "
        f"f_PWM + 2f1 = {of('f_PWM+2f1', 'i_1alpha'):.1f} A but only {of(line, 'i_1alpha'):.2f} A at f_PWM − 3f1 "
        f"({in_current:.1%} of the sideband); the motor torque has {of(line, 'M_e'):.0f} N·m at f_PWM − 3f1 and "
        f"{of('f_PWM+3f1', 'M_e'):.0f} N·m at f_PWM + 3f1 but {of(side, 'M_e'):.2f} N·m at f_PWM − 2f1 "
        f"({in_torque:.2%}) (`evidence-current-vs-torque.png`)"
    )
    if not (in_torque < tol["sideband_in_torque"] and in_current < tol["torque_line_in_current"]):
        return (
            "**Current sidebands and torque lines are not separated in this run** (separated would be: the "
            f"sideband below {tol['sideband_in_torque']:.0%} in the torque and the torque line below "
            f"{tol['torque_line_in_current']:.0%} in the current): {numbers}."
        )
    text = (
        "**Current sidebands are not torque lines.** The study takes its excitation frequencies from Eq. 18/19, "
        "the sidebands of the phase voltage and current (f_PWM ± 2f1, …); a symmetric three-phase machine turns "
        f"them into torque at f_PWM ± 3f1 (docs/theory/inverter.md). This run shows it: {numbers}. "
    )
    if rep.nominal.line.kind == "pwm-current":
        return text + (
            f"The resonance of this run is nevertheless excited by the current sideband {rep.nominal.line.label}."
        )
    return text + (
        f"The study's {STUDY['excitation_hz']:g} Hz excitation is therefore reproduced by the {rep.nominal.line.kind} "
        f"line {rep.nominal.line.label} of a {rep.params.inverter.f_carrier:g} Hz carrier, not by a current sideband."
    )


def _no_3f1(rep: ResonanceReproduction) -> str | None:
    """3f1 in the torque at the top speed, if it is not the strongest line (the study's Figure 14 says it is)."""
    last = rep.harmonics[-1]
    want = STUDY["dominant_harmonic"]
    lab, mag = _strongest(last, CHANNEL)
    if lab == want:
        return None
    return (
        f"**3f1 is not the dominant torque harmonic.** The study finds 3f1 the dominant component of Figure 14; "
        f"here 3f1 is {last.of(want, CHANNEL):.2f} N·m in the pinion torque and {last.of(want, 'M_e'):.2f} N·m in "
        f"the motor torque at {last.speed * 3.6:.0f} km/h, against {mag:.0f} N·m of {lab} in the pinion torque. "
        "A balanced machine fed by symmetric PWM produces torque harmonics of f1 at 6k·f1 only "
        f"(6f1 here: {last.of('6f1', 'M_e'):.1f} N·m in the motor torque; docs/theory/inverter.md); a 3f1 torque "
        "needs an asymmetry (unequal phases, a DC offset of the current measurement) that the study does not "
        "describe."
    )


def _stiffening(rep: ResonanceReproduction) -> str | None:
    nom, ref = rep.nominal, rep.reference
    hi = [c for c in rep.stiffness if c.ratio >= 1.2 - 1e-9]
    if not hi:
        return None
    crit = rep.criteria()
    falls, halved, _ = _envelope_text(crit, rep)
    c12 = min(hi, key=lambda c: c.ratio)
    q12, q10 = rep.quasi_static.get(c12.ratio), rep.quasi_static.get(1.0)
    cross12, cross10 = rep.crossings_kmh.get(c12.ratio, []), rep.crossings_kmh.get(1.0, [])
    cross = ", ".join(f"{v:.1f}" for v in cross12) or "no crossing"
    earlier = bool(cross12 and cross10 and cross12[0] < cross10[0])
    head = (
        "**Stiffening moves the resonance to a lower speed instead of out of the excitation range.**"
        if earlier
        else "**Stiffening and the crossing speed.**"
    )
    text = (
        f"{head} The line {nom.line.label} crosses f5 at {', '.join(f'{v:.1f}' for v in cross10) or 'no speed'} "
        f"km/h with the nominal stiffness and at {cross} km/h with {c12.ratio:.0%} (largest amplitude "
        f"{c12.envelope:.0f} N·m = {_rel(c12.envelope, ref.envelope)} of nominal). Its motor-torque magnitude "
        f"grows as v^{_exponent(rep, nom.line.label):.1f} between the two highest speeds of Figure 14."
    )
    if q12 is not None and q10 is not None:
        dev = max(
            abs(c.envelope / rep.quasi_static[c.ratio].amplitude - 1.0)
            for c in rep.stiffness
            if c.ratio in rep.quasi_static
        )
        sweep = max(q.sweep_ratio for q in rep.quasi_static.values())
        m_ratio = q12.excitation / q10.excitation
        rest = (q12.amplitude / q10.amplitude) / m_ratio
        text += (
            " A single-mode quasi-static estimate, T = |k_R (φ_R − φ_G1) φ_R| · M_e(v) / "
            "|ω5² − ω² + 2iζ5ω5ω| with the line magnitude M_e(v) of the constant-speed runs "
            f"(`raildrive.design.forced`), gives every simulated amplitude of the table within {dev:.0%} "
            f"(sweep rate / (ζ5ω5)² ≤ {sweep:.2g}: the response follows the line). At {c12.ratio:.0%} the "
            f"line magnitude is {q12.excitation:.0f} N·m against {q10.excitation:.0f} N·m at the nominal "
            f"crossing ({m_ratio:.2f}), and the modal gain and damping change the rest by {rest:.2f}"
        )
        if q12.speed != q10.speed and not halved:
            text += (
                ": halving the amplitude would need a line whose magnitude halves between these two speeds (an "
                f"exponent of about {math.log(0.5) / math.log(q12.speed / q10.speed):.0f})."
            )
        else:
            text += "."
    fft12, env12 = c12.fft_magnitude / ref.fft_magnitude, c12.envelope / ref.envelope
    cut = nom.window.t_end >= nom.t_end - 0.05
    text += (
        f" The FFT magnitude falls {'faster' if fft12 < env12 else 'slower'} ({fft12:.2f} at {c12.ratio:.0%}), "
        "partly because the windows differ in length: the response follows the sweeping line, whose energy "
        "spreads over more bins in a longer window"
        + (f", and the nominal window ({nom.window.t_end - nom.window.t_start:.2f} s) is cut by the end of the run"
           if cut else "")
        + "."
    )
    odd = [c for c in rep.stiffness if c.ratio < 1.0 and c.fft_magnitude > ref.fft_magnitude
           and c.envelope < ref.envelope]
    if odd:
        c = odd[-1]
        text += (
            f" At {c.ratio:.0%} the FFT measure even gives {_rel(c.fft_magnitude, ref.fft_magnitude)} of nominal "
            f"where the amplitude gives {_rel(c.envelope, ref.envelope)}: this report therefore judges by the "
            "amplitude."
        )
    if falls and halved:
        text += " The study's statement is reproduced in direction and in size."
    elif falls:
        text += (
            " The study's statement is reproduced in direction (the amplitude falls with stiffness above nominal) "
            "but not in size: stiffening does not halve the resonance at every ratio ≥ 120 %."
        )
    else:
        text += " The amplitude does not fall monotonically with stiffness above nominal: the study's statement "
        text += "is not reproduced."
    return text


def _damping_groups(rep: ResonanceReproduction) -> list[tuple[float, tuple[float, float], dict[float, Any]]]:
    """(ζ5, (ζ_k_G2C2, ζ_mesh), cases by ratio) of the damping sweep, by ζ5."""
    groups: dict[tuple[float, float], dict[float, Any]] = {}
    for c in rep.damping:
        groups.setdefault((c.extra["zeta_k_G2C2"], c.extra["zeta_k_mesh"]), {})[c.ratio] = c
    out = [(g[1.0].extra["zeta_5"], key, g) for key, g in groups.items() if 1.0 in g]
    return sorted(out, key=lambda x: x[0])


def _damping_item(rep: ResonanceReproduction) -> str | None:
    c85 = rep.case(0.85)
    if not rep.damping or c85 is None or not rep.harmonics:
        return None
    last = rep.harmonics[-1]
    f_end = float(rep.nominal.line.frequency(last.f1_hz, rep.params.inverter.f_carrier))
    pts = [(z5, g[0.85].envelope / g[1.0].envelope) for z5, _, g in _damping_groups(rep) if 0.85 in g]
    half = TOLERANCE["half"]
    yes = [z for z, r in pts if r <= half]
    no = [z for z, r in pts if r > half]
    if yes and no and max(yes) < min(no):
        found = (
            f"the amplitude at 85 % falls to at most half for ζ5 ≤ {max(yes):.2%} and not for ζ5 ≥ {min(no):.2%}"
        )
    elif yes and not no:
        found = f"the amplitude at 85 % falls to at most half for every damping of the sweep (ζ5 up to {max(yes):.2%})"
    elif no and not yes:
        found = f"the amplitude at 85 % stays above half for every damping of the sweep (ζ5 from {min(no):.2%})"
    else:
        found = "the amplitude at 85 % is halved at ζ5 = " + ", ".join(f"{z:.2%}" for z in yes) + " and not at " + (
            ", ".join(f"{z:.2%}" for z in no)
        )
    s = rep.params.drivetrain.springs
    return (
        f"**The 85 % result depends on the damping of the 5th mode.** At 85 % the line stops "
        f"{f_end - c85.eigenfrequency_5_hz:.0f} Hz above f5 at {last.speed * 3.6:.0f} km/h, so the response there "
        "is a forced oscillation off resonance, ≈ 1/√(1 + (Δf/(ζ5 f5))²) of the resonant one. In the damping sweep "
        f"(the literature ranges of the two dampers, docs/theory/drivetrain.md) {found}; these parameters have "
        f"ζ5 = {rep.zeta_5:.2%} (k_G2C2 {s['k_G2C2'].damping_ratio:.0%}, mesh {s['k_mesh'].damping_ratio:.0%})."
    )


def write_report(rep: ResonanceReproduction, path: str | Path) -> Path:
    """Write ``report.md`` for a reproduction; returns its path."""
    p = rep.params
    nom = rep.nominal
    crit = rep.criteria()
    doc = Markdown()
    doc.heading("Reproduction of section 3.1: the PWM resonance of the 5th eigenfrequency and its removal by k_tR")
    mode = (
        "**--quick** (3 stiffness points, accelerations from 66 km/h, short constant-speed runs)"
        if rep.quick
        else "full run"
    )
    doc.paragraph(
        f"`{rep.command or 'raildrive reproduce resonance'}` — raildrive {__version__}, parameter set "
        f"`{p.name}` ({'as shipped' if rep.shipped_set else 'changed by --params/--set'}), "
        f"f_PWM = {p.inverter.f_carrier:g} Hz ({p.inverter.modulation}), {mode}, "
        f"{datetime.now(UTC).isoformat(timespec='seconds')}, "
        f"{rep.timing.get('total', math.nan):.0f} s wall time."
    )
    doc.heading("Result", 2)
    mean_torque = float(abs(rep.nominal_result[CHANNEL][-1])) / 1e3
    env, fft = crit["envelope"], crit["fft"]
    doc.bullets(
        [
            f"Resonance of the pinion torque at **{nom.window.f_peak:.1f} Hz** (5th eigenfrequency "
            f"{nom.eigenfrequency_hz:.1f} Hz) at **{nom.time_s:.2f} s**, {nom.speed * 3.6:.1f} km/h; largest "
            f"amplitude {nom.envelope:.0f} N·m on a mean torque of about {mean_torque:.1f} kN·m; FFT magnitude of "
            f"the window {nom.window.magnitude:.0f} N·m.",
            f"Excited by the line **{nom.line.label}** ({nom.line.kind}), {nom.line_frequency_hz:.1f} Hz at that "
            f"moment from the run's own supply frequency f1 = {nom.f1_hz:.2f} Hz.",
            "Measure of the verdicts below: the largest amplitude (√2 × the largest band RMS). The study's FFT "
            "magnitude is shown beside it; it depends on the length of each case's window.",
            f"At most half the nominal amplitude at 85 % of k_R: {fmt(env['half_at_85'])}; at every ratio ≥ 120 %: "
            f"{fmt(env['half_at_120_and_above'])}; falling with stiffness above nominal: "
            f"{fmt(env['falls_with_stiffness_above_nominal'])}. (FFT measure: {fmt(fft['half_at_85'])}, "
            f"{fmt(fft['half_at_120_and_above'])}, {fmt(fft['falls_with_stiffness_above_nominal'])}.)",
        ]
    )
    doc.heading("Study vs raildrive", 2)
    doc.paragraph("Each verdict states the comparison and the tolerance that decides it.")
    doc.table(["quantity", "study (section 3.1)", "raildrive (this run)", "agreement"], study_rows(rep))

    doc.heading("Figures", 2)
    for f in rep.figures:
        doc.image(f.name, f.stem)

    sw = rep.sweeps.get("stiffness", {})
    doc.heading("Stiffness study (Figures 15–17)", 2)
    doc.paragraph(
        "A sweep (`raildrive.sweeps.run_study`, evaluator `simulate-resonance`) of the acceleration over "
        "k_R; every case's resonance is searched in the band f5·(1 ± 5 %) of its *own* 5th eigenfrequency. "
        "*Largest amplitude*: √2 × the largest band RMS, the amplitude of the oscillation itself (the measure of "
        "the verdicts). *FFT magnitude*: the peak of the amplitude spectrum over the automatically found window "
        f"(the study's measure). Sweep: {sw.get('cases')} cases in {fmt(sw.get('wall_s'), '.1f')} s "
        f"({fmt(sw.get('cases_per_min'), '.1f')} cases/min, {sw.get('executor', '')})."
    )
    _stiffness_table(doc, rep)

    doc.heading("Harmonic magnitudes against speed (Figure 14)", 2)
    doc.paragraph(
        "Constant-speed runs at full torque; all lines fitted jointly by least squares at the line "
        "frequencies computed from the run's mean f1 (motor torque and current on the 200 kHz record)."
    )
    _harmonics_table(doc, rep)

    if rep.whole_range is not None:
        _whole_range(doc, rep)

    doc.heading("Where the run differs from the study", 2)
    items = [_current_vs_torque(rep), _no_3f1(rep)] if rep.harmonics else []
    items += [_stiffening(rep), _damping_item(rep)]
    items = [t for t in items if t]
    if items:
        doc.bullets(items)
    else:
        doc.paragraph("Nothing: every verdict above agrees.")
    if rep.damping:
        doc.heading("Damping sensitivity", 2)
        headers = [
            "ζ_k_G2C2",
            "ζ_mesh",
            "ζ5 (modal)",
            "amplitude 85 % / 100 %",
            "amplitude 120 % / 100 %",
            "FFT 85 % / 100 %",
            "FFT 120 % / 100 %",
        ]
        doc.table(headers, _damping_rows(rep), "rrrrrrr")

    springs = p.drivetrain.springs
    doc.heading("Parameters of this run", 2)
    where = (
        f"The reasoning and the evidence of the calibration are in the comments of "
        f"`src/raildrive/parameters/sets/{rep.shipped_set}.toml`, in docs/theory/drivetrain.md and in "
        "docs/reproduce-resonance.md."
        if rep.shipped_set
        else "These parameters differ from every shipped set (`inputs/params.toml` holds them as run)."
    )
    doc.paragraph(
        f"Carrier f_PWM = {p.inverter.f_carrier:g} Hz, damping ratios k_G2C2 = {springs['k_G2C2'].damping_ratio} "
        f"and k_mesh = {springs['k_mesh'].damping_ratio} (ζ5 = {rep.zeta_5:.2%}), trailing load "
        f"{rep.trailing_mass / 1e3:g} t per driven wheelset in the `acceleration` scenario. {where}"
    )

    doc.heading("Run time", 2)
    doc.table(["stage", "wall time [s]"], [[k, fmt(v, ".1f")] for k, v in rep.timing.items()], "lr")
    return doc.write(path)


def _damping_rows(rep: ResonanceReproduction) -> list[list[str]]:
    nominal = (
        rep.params.drivetrain.springs["k_G2C2"].damping_ratio,
        rep.params.drivetrain.springs["k_mesh"].damping_ratio,
    )
    rows = []
    for z5, key, g in sorted(_damping_groups(rep), key=lambda x: (x[1] != nominal, x[1])):
        rows.append(
            [
                fmt(key[0], ".2f"),
                fmt(key[1], ".2f"),
                f"{z5:.2%}",
                _rel(g[0.85].envelope, g[1.0].envelope) if 0.85 in g else "–",
                _rel(g[1.2].envelope, g[1.0].envelope) if 1.2 in g else "–",
                _rel(g[0.85].fft_magnitude, g[1.0].fft_magnitude) if 0.85 in g else "–",
                _rel(g[1.2].fft_magnitude, g[1.0].fft_magnitude) if 1.2 in g else "–",
            ]
        )
    return rows


def _design_text(d: Any) -> str:
    if d is None:
        return "not computed"
    if d.recommended is None:
        return "no ratio of k_R in the scanned range keeps every mode clear of every active line"
    lo, hi = d.recommended
    return f"ratios {lo:.3f}–{hi:.3f} of the nominal k_R (suggested {d.suggested:.3f})"


def whole_range_bullets(rep: ResonanceReproduction) -> list[str]:
    """The whole-range findings as sentences, every number computed from this run's parameters."""
    w = rep.whole_range
    v_max = w.speed_max * 3.6
    study = STUDY["top_speed_kmh"]
    label = w.line.label
    out = []
    nominal = w.crossings_kmh.get(1.0, [])
    for q in sorted(w.crossings_kmh):
        if q >= 1.0:
            continue
        beyond = w.first_beyond_study(q)
        if beyond is None or w.crossings_study_kmh.get(q):
            continue
        nom = f" instead of {', '.join(f'{v:.1f}' for v in nominal)} km/h at the nominal stiffness" if nominal else ""
        out.append(
            f"With k_R at {q:.0%} of nominal, {label} crosses the {w.mode}th eigenfrequency at **{beyond:.1f} km/h**"
            f"{nom}: the study's run ends at {study:g} km/h, so its \"removed at {q:.0%}\" holds only up to "
            f"{study:g} km/h; over 0–{v_max:.0f} km/h the drive passes that resonance {beyond - study:.1f} km/h "
            "above the end of the study's run."
        )
    mesh = w.mesh_crossings()
    if mesh:
        items = ", ".join(f"{r.line.label} × mode {r.mode} ({r.frequency_hz:.0f} Hz, {r.element}) at "
                          f"{r.speed * 3.6:.1f} km/h" for r in mesh if r.speed * 3.6 >= study * 0.9)
        z = rep.params.drivetrain.gear_mesh
        teeth = f"{z.teeth_pinion}/{z.teeth_gear}" if z is not None else "?"
        out.append(f"Gear mesh ({teeth} teeth), crossings from {0.9 * study:.0f} km/h up: {items}.")
    band = [r for r in w.campbell.resonances if study - 3.0 <= r.speed * 3.6 <= study + 10.0 and r.mode >= 4]
    if band:
        out.append(
            f"Between {study - 3:.0f} and {study + 10:.0f} km/h the diagram collects "
            + ", ".join(f"{r.line.label} ({r.line.kind}) × mode {r.mode} at {r.speed * 3.6:.1f}" for r in band)
            + " km/h: inverter, harmonic and mesh excitations in one band just above the study's top speed."
        )
    out.append(
        f"The stiffness design tool (`raildrive design stiffness --element k_R`, lines active from "
        f"{w.design_whole.min_excitation:g} N·m in the motor torque, measured at the study's speeds and at "
        f"{', '.join(f'{h.speed * 3.6:.0f}' for h in w.harmonics) or 'no further'} km/h) recommends for "
        f"0–{study:g} km/h: {_design_text(w.design_study)}; for 0–{v_max:.0f} km/h: "
        f"**{_design_text(w.design_whole)}**. (The mesh lines are in the diagram but not in the tool's line "
        "set: their excitation, the transmission error, is not in the motor torque the tool measures.)"
        + (
            " Conflicts at the nominal stiffness over the whole range: "
            + "; ".join(f"mode {c.mode} ({c.frequency_hz:.0f} Hz) and {c.line.label} at {c.speed * 3.6:.1f} km/h"
                        for c in w.design_whole.nominal_conflicts)
            + "."
            if w.design_whole.nominal_conflicts
            else ""
        )
        if w.design_whole is not None
        else "The stiffness design over the whole range was not computed."
    )
    return out


def _whole_range(doc: Markdown, rep: ResonanceReproduction) -> None:
    w = rep.whole_range
    doc.heading(f"Over the whole speed range (0–{w.speed_max * 3.6:.0f} km/h)", 2)
    doc.paragraph(
        "The study's acceleration, and with it the stiffness study above, ends at 86 km/h. The vehicle runs to "
        f"{w.speed_max * 3.6:.0f} km/h (`vehicle.max_speed`). From this run's parameters: the Campbell diagram "
        "over the whole range with every line family (`raildrive campbell --json`), where the exciting line "
        "crosses the mode at each stiffness ratio, and the design tool's recommendation."
    )
    doc.bullets(whole_range_bullets(rep))
    rows = []
    for q in sorted(w.crossings_kmh):
        rows.append([f"{q:.0%}", ", ".join(f"{v:.1f}" for v in w.crossings_study_kmh.get(q, [])) or "none",
                     ", ".join(f"{v:.1f}" for v in w.crossings_kmh[q]) or "none"])
    doc.table(["k_R ratio", f"{w.line.label} × f{w.mode}, 0–86 km/h [km/h]",
               f"0–{w.speed_max * 3.6:.0f} km/h [km/h]"], rows, "lrr")
