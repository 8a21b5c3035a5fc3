"""Figure of a Campbell diagram (matplotlib, Agg, imported lazily; no physics computed here).

What the figure shows, and how its labels are kept apart:

- every eigenfrequency as a horizontal line, labelled on the line (at the left edge, or at the right where
  the left holds a crossing) with its mode number, frequency and dominant element (``5: 569.4 Hz, k_mesh``);
- every excitation line, labelled at its right end in the margin beside the axes, or where it leaves the
  frequency range;
- every crossing (resonance) as a red circle with its Roman numeral, every near miss (a line within the
  margin of an eigenfrequency that does not cross it) as an orange triangle at the line's closest approach;
- where crossings crowd (three or more crossing or near-miss markers, each closer than ``CROWD_PT`` points
  to another), a zoom panel beside the diagram with that region, its numerals and near misses, and a
  rectangle in the diagram marking it.

Labels are placed in points on the page: a one-dimensional spreading for the stacks of labels at the edges,
and for the numerals the first of a few offsets that overlaps neither a placed label nor a marker.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:  # pragma: no cover
    from ..analysis.campbell import CampbellResult

__all__ = ["CROWD_PT", "crowded_cluster", "plot_campbell", "spread"]

_STYLE = {"pwm-torque": "-", "pwm-current": "--", "harmonic": ":", "mesh": "-."}
_COLOURS = {0: "tab:green", 1: "tab:blue", 2: "tab:orange", 3: "tab:purple"}
#: colours of the lines of a family (no carrier multiple), by kind
_KIND_COLOURS = {"mesh": "tab:red", "dc-link": "tab:olive", "sensor": "tab:cyan"}
#: Markers (crossings and near misses) closer than this on the page (points), about four numerals wide, count
#: as crowded: their numerals and the lines converging there cannot be told apart.
CROWD_PT = 48.0
_FONT_LINE, _FONT_MODE, _FONT_NUM = 6.5, 7.5, 8.5


def spread(wanted: list[float], gap: float, lo: float, hi: float) -> list[float]:
    """Positions as close as possible to ``wanted`` (sorted ascending) with at least ``gap`` between
    neighbours, inside ``[lo, hi]`` where there is room (a forward and a backward pass)."""
    out = list(wanted)
    for j in range(len(out)):
        out[j] = max(out[j], lo if j == 0 else out[j - 1] + gap)
    for j in range(len(out) - 1, -1, -1):
        out[j] = min(out[j], hi if j == len(out) - 1 else out[j + 1] - gap)
    for j in range(len(out)):
        out[j] = max(out[j], lo if j == 0 else out[j - 1] + gap)
    return out


def crowded_cluster(points: list[tuple[float, float]], gap: float = CROWD_PT) -> list[int]:
    """Indices of the largest group of points (page coordinates, points) linked by distances below ``gap``;
    empty unless it has three members or more."""
    n = len(points)
    parent = list(range(n))

    def find(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    for i in range(n):
        for j in range(i + 1, n):
            if np.hypot(points[i][0] - points[j][0], points[i][1] - points[j][1]) < gap:
                parent[find(i)] = find(j)
    groups: dict[int, list[int]] = {}
    for i in range(n):
        groups.setdefault(find(i), []).append(i)
    best = max(groups.values(), key=len, default=[])
    return sorted(best) if len(best) >= 3 else []


class _Page:
    """Data <-> page coordinates (points) of one axes whose position on the page is fixed."""

    def __init__(self, fig: Any, rect: tuple[float, float, float, float], xlim, ylim) -> None:
        w, h = fig.get_size_inches() * 72.0
        self.x0, self.y0 = rect[0] * w, rect[1] * h
        self.w, self.h = rect[2] * w, rect[3] * h
        self.xlim, self.ylim = xlim, ylim

    def to_page(self, x: float, y: float) -> tuple[float, float]:
        (a, b), (c, d) = self.xlim, self.ylim
        return self.x0 + (x - a) / (b - a) * self.w, self.y0 + (y - c) / (d - c) * self.h

    def dy(self, pts: float) -> float:
        """A height in points as a frequency span (Hz)."""
        return pts / self.h * (self.ylim[1] - self.ylim[0])

    def inside(self, x: float, y: float) -> bool:
        return self.xlim[0] <= x <= self.xlim[1] and self.ylim[0] <= y <= self.ylim[1]


def _overlap_area(box: tuple[float, float, float, float], boxes: list[tuple[float, float, float, float]]) -> float:
    """Summed area of the intersections of ``box`` with ``boxes`` (points²)."""
    x0, y0, x1, y1 = box
    return sum(max(0.0, min(x1, b) - max(x0, a)) * max(0.0, min(y1, d) - max(y0, c)) for a, c, b, d in boxes)


def _label_cost(box: tuple[float, float, float, float], others: list[tuple[float, float, float, float]],
                frame: tuple[float, float, float, float]) -> float:
    """Area of ``box`` overlapped by ``others`` plus its area outside ``frame`` (points²)."""
    inside = (max(0.0, min(box[2], frame[2]) - max(box[0], frame[0]))
              * max(0.0, min(box[3], frame[3]) - max(box[1], frame[1])))
    return _overlap_area(box, others) + (box[2] - box[0]) * (box[3] - box[1]) - inside


def _text_box(x: float, y: float, dx: float, dy: float, text: str, size: float) -> tuple[float, float, float, float]:
    """Page box (points) of a text anchored at its lower left corner at (x + dx, y + dy)."""
    w, h = 0.62 * size * len(text), 1.15 * size
    return x + dx, y + dy, x + dx + w, y + dy + h


def _draw(ax: Any, page: _Page, result: CampbellResult, v_kmh: np.ndarray, *, zoom: bool,
          skip_numerals: set[int], side_labels: bool) -> None:
    """Eigenfrequencies, lines, crossings and near misses on one axes, with their labels."""
    (x_lo, x_hi), (f_lo, f_hi) = page.xlim, page.ylim
    # eigenfrequencies, labelled at the left edge (spread vertically)
    modes = [(fe, num, el) for num, fe, el in zip(result.mode_numbers, result.eigenfrequencies_hz, result.elements)
             if f_lo <= fe <= f_hi]
    for fe, _, _ in modes:
        ax.axhline(fe, color="0.35", lw=1.2, zorder=1)
    placed: list[tuple[float, float, float, float]] = []
    spots = [page.to_page(r.speed * 3.6, r.frequency_hz) for r in result.resonances]
    spots += [page.to_page(m.speed * 3.6, m.closest_frequency_hz) for m in result.near_misses]
    sides: dict[str, list[tuple[float, str]]] = {"left": [], "right": []}
    for fe, num, el in modes:
        text = f"{num}: {fe:.1f} Hz, {el}"
        w = 0.66 * _FONT_MODE * len(text)  # bold
        y = page.to_page(x_lo, fe)[1]
        hits = {
            side: sum(1 for px, py in spots if x0 - 4 <= px <= x0 + w + 4 and abs(py - y) <= _FONT_MODE)
            for side, x0 in (("left", page.x0 + 2.0), ("right", page.x0 + page.w - w - 2.0))
        }
        side = "right" if hits["right"] < hits["left"] else "left"  # left unless the right is freer
        # on its line; just above it where markers lie on the line there (their numerals then go below)
        sides[side].append((y + (1.1 * _FONT_MODE if hits[side] else 0.0), text))
    for side, items in sides.items():
        items.sort()
        ys = spread([y for y, _ in items], 1.3 * _FONT_MODE, page.y0 + 0.7 * _FONT_MODE,
                    page.y0 + page.h - 0.7 * _FONT_MODE)
        for (_, text), y in zip(items, ys):
            w = 0.66 * _FONT_MODE * len(text)
            x0 = page.x0 + 2.0 if side == "left" else page.x0 + page.w - w - 2.0
            placed.append((x0, y - 0.6 * _FONT_MODE, x0 + w, y + 0.6 * _FONT_MODE))
            x_data = x_lo + (x0 - page.x0) / page.w * (x_hi - x_lo)
            y_data = f_lo + (y - page.y0) / page.h * (f_hi - f_lo)
            # centred on its own line, the white box hiding the line under the text
            ax.text(x_data, y_data, text, fontsize=_FONT_MODE, color="0.15", fontweight="bold", va="center",
                    ha="left", zorder=5, bbox={"boxstyle": "square,pad=0.15", "fc": "white", "ec": "none",
                                               "alpha": 0.85})
    # excitation lines; labels at the right end (in the margin) or where a line leaves the range
    right: list[tuple[float, str, str]] = []
    for ln, fr in zip(result.lines, result.line_frequencies_hz):
        m = getattr(ln, "carrier_multiple", None)
        colour = _COLOURS.get(m, "tab:brown") if m is not None else _KIND_COLOURS.get(ln.kind, "tab:brown")
        ax.plot(v_kmh, fr, _STYLE.get(ln.kind, "-."), color=colour, lw=0.9, zorder=2)
        inside = (v_kmh >= x_lo) & (v_kmh <= x_hi) & (fr >= f_lo) & (fr <= f_hi)
        if not inside.any():
            continue
        y_end = float(np.interp(x_hi, v_kmh, fr))
        if side_labels and f_lo <= y_end <= f_hi:
            right.append((y_end, ln.label, colour))
            continue
        # the line leaves through the top or the bottom: label it there, inside the axes
        j = int(np.flatnonzero(inside)[-1])
        top = fr[min(j + 1, len(fr) - 1)] > f_hi or fr[j] > 0.5 * (f_lo + f_hi)
        edge = f_hi if top else f_lo
        x_exit = float(v_kmh[j])
        if j + 1 < len(v_kmh) and fr[j + 1] != fr[j]:
            x_exit = float(v_kmh[j] + (edge - fr[j]) / (fr[j + 1] - fr[j]) * (v_kmh[j + 1] - v_kmh[j]))
            x_exit = min(max(x_exit, x_lo), x_hi)
        ax.annotate(ln.label, (x_exit, edge), xytext=(-2, -2 if top else 2), textcoords="offset points",
                    fontsize=_FONT_LINE, color=colour, ha="right", va="top" if top else "bottom", zorder=4)
    if right:
        right.sort()
        ys = spread([page.to_page(x_hi, y)[1] for y, _, _ in right], 1.15 * _FONT_LINE,
                    page.y0 - 0.5 * _FONT_LINE, page.y0 + page.h + 0.5 * _FONT_LINE)
        for (y, label, colour), yp in zip(right, ys):
            placed.append(_text_box(page.x0 + page.w, yp - 0.5 * _FONT_LINE, 0.0, 0.0, label, _FONT_LINE))
            y_text = f_lo + (yp - page.y0) / page.h * (f_hi - f_lo)
            ax.annotate(label, (x_hi, y), xytext=(x_hi + 0.012 * (x_hi - x_lo), y_text), textcoords="data",
                        fontsize=_FONT_LINE, color=colour, va="center", ha="left", annotation_clip=False,
                        arrowprops={"arrowstyle": "-", "color": colour, "lw": 0.4, "shrinkA": 0, "shrinkB": 0})
    # crossings and near misses; numerals placed where they overlap nothing placed before
    marks = [page.to_page(r.speed * 3.6, r.frequency_hz) for r in result.resonances]
    markers = [(x - 4, y - 4, x + 4, y + 4) for x, y in marks]
    frame = (page.x0, page.y0, page.x0 + page.w, page.y0 + page.h)
    for k, r in enumerate(result.resonances):
        x, y = r.speed * 3.6, r.frequency_hz
        if not page.inside(x, y):
            continue
        ax.plot([x], [y], "o", ms=6, mfc="none", mec="red", mew=1.5, zorder=6, clip_on=False)
        if k in skip_numerals:
            continue
        px, py = marks[k]
        width = 0.62 * _FONT_NUM * len(r.label)
        candidates = ((4, -12), (4, 3), (-6 - width, -12), (-6 - width, 3), (4, 10), (-6 - width, 10), (4, -20))
        others = placed + [b for i, b in enumerate(markers) if i != k]
        costs = [_label_cost(_text_box(px, py, dx, dy, r.label, _FONT_NUM), others, frame) for dx, dy in candidates]
        dx, dy = candidates[int(np.argmin(costs))]  # the first of the least costly
        placed.append(_text_box(px, py, dx, dy, r.label, _FONT_NUM))
        ax.annotate(r.label, (x, y), xytext=(dx, dy), textcoords="offset points", fontsize=_FONT_NUM,
                    color="red", fontweight="bold", zorder=7)
    misses = sorted((m for m in result.near_misses if page.inside(m.speed * 3.6, m.closest_frequency_hz)),
                    key=lambda m: m.closest_frequency_hz)
    for m in misses:
        x, y = m.speed * 3.6, m.closest_frequency_hz
        ax.plot([x], [y], "^" if y < m.frequency_hz else "v", ms=6, mfc="none", mec="darkorange", mew=1.3,
                zorder=6, clip_on=False)
    if zoom and misses:
        # labels stacked beside the markers, with a leader to each: they sit where the lines converge
        ys = spread([page.to_page(m.speed * 3.6, m.closest_frequency_hz)[1] - 6.0 * len(misses) for m in misses],
                    1.25 * _FONT_LINE, page.y0 + 2.0, page.y0 + page.h - 2.0)
        for m, yp in zip(misses, ys):
            x, y = m.speed * 3.6, m.closest_frequency_hz
            xp = page.to_page(x, y)[0] + 0.3 * page.w
            xt = x_lo + (xp - page.x0) / page.w * (x_hi - x_lo)
            yt = f_lo + (yp - page.y0) / page.h * (f_hi - f_lo)
            ax.annotate(f"{m.line.label}: {m.closest_frequency_hz:.1f} Hz at {x:.0f} km/h, "
                        f"{m.relative_distance:.1%} off", (x, y), xytext=(xt, yt), textcoords="data",
                        fontsize=_FONT_LINE, color="darkorange", va="center", ha="left", zorder=7,
                        bbox={"boxstyle": "square,pad=0.1", "fc": "white", "ec": "none", "alpha": 0.8},
                        arrowprops={"arrowstyle": "-", "color": "darkorange", "lw": 0.4})


def plot_campbell(
    result: CampbellResult,
    path: str | os.PathLike[str],
    f_range: tuple[float, float] = (0.0, 2500.0),
    speed_range_kmh: tuple[float, float] | None = None,
    dpi: int = 150,
    zoom: bool = True,
) -> Path:
    """Draw a Campbell diagram and write it as PNG, PDF or SVG (by the extension), atomically.

    Parameters
    ----------
    result : CampbellResult
        From :func:`raildrive.analysis.campbell.campbell_diagram`.
    path : path-like
        Output file; written to a temporary file in the same folder, then renamed.
    f_range : (float, float)
        Frequency axis range (Hz); narrow it to look at one eigenfrequency.
    speed_range_kmh : (float, float), optional
        Speed axis range (km/h); default the result's whole range.
    dpi : int
        Resolution (dots per inch) of a PNG.
    zoom : bool
        Add the zoom panel where crossings crowd (see the module docstring); it is left out when nothing
        crowds.

    Returns
    -------
    Path
        The written file.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D
    from matplotlib.patches import Rectangle

    out = Path(path)
    v_kmh = result.speeds * 3.6
    x_lo, x_hi = speed_range_kmh if speed_range_kmh is not None else (float(v_kmh[0]), float(v_kmh[-1]))
    f_lo, f_hi = f_range

    fig = Figure(figsize=(14.0, 7.5))
    FigureCanvasAgg(fig)
    # fixed positions on the page, so that labels can be spread in points before drawing
    main_rect = (0.055, 0.12, 0.575, 0.80)
    page = _Page(fig, main_rect, (x_lo, x_hi), (f_lo, f_hi))
    # crowding: crossings and near misses together (near misses as indices after the crossings)
    spots = [(r.speed * 3.6, r.frequency_hz) for r in result.resonances]
    spots += [(m.speed * 3.6, m.closest_frequency_hz) for m in result.near_misses]
    inside = [k for k, (x, y) in enumerate(spots) if page.inside(x, y)]
    group = [inside[i] for i in crowded_cluster([page.to_page(*spots[k]) for k in inside])] if zoom else []
    cluster = [k for k in group if k < len(result.resonances)]
    if not cluster:
        group = []
    if not cluster:
        main_rect = (0.055, 0.12, 0.84, 0.80)
        page = _Page(fig, main_rect, (x_lo, x_hi), (f_lo, f_hi))
    ax = fig.add_axes(main_rect)
    _draw(ax, page, result, v_kmh, zoom=False, skip_numerals=set(cluster), side_labels=True)
    ax.set_xlim(x_lo, x_hi)
    ax.set_ylim(f_lo, f_hi)
    ax.set_xlabel("vehicle speed [km/h]")
    ax.set_ylabel("frequency [Hz]")
    ax.set_title(f"Campbell diagram, {result.params_name}, f_PWM = {result.f_carrier:g} Hz, "
                 f"near misses within {result.margin:.0%}")
    ax.grid(True, lw=0.3, alpha=0.5)

    if cluster:
        rs = [result.resonances[k] for k in cluster]
        sp = [spots[k][0] for k in group]
        fq = [spots[k][1] for k in group]
        pad_v = 0.15 * (max(sp) - min(sp)) + 1.0
        zx = (max(x_lo, min(sp) - pad_v), min(x_hi, max(sp) + pad_v))
        pad_f = max(0.01 * max(fq), max(fq) - min(fq))
        zy = (max(0.0, min(fq) - pad_f), max(fq) + pad_f)  # no negative frequencies
        zoom_rect = (0.745, 0.30, 0.185, 0.62)
        zpage = _Page(fig, zoom_rect, zx, zy)
        zax = fig.add_axes(zoom_rect)
        _draw(zax, zpage, result, v_kmh, zoom=True, skip_numerals=set(range(len(result.resonances))) - set(cluster),
              side_labels=True)
        zax.set_xlim(*zx)
        zax.set_ylim(*zy)
        zax.set_xlabel("vehicle speed [km/h]")
        zax.set_ylabel("frequency [Hz]")
        labels = f"{rs[0].label}–{rs[-1].label}" if len(rs) > 1 else rs[0].label
        zax.set_title(f"zoom: crossings {labels}", fontsize=9)
        zax.grid(True, lw=0.3, alpha=0.5)
        ax.add_patch(Rectangle((zx[0], zy[0]), zx[1] - zx[0], zy[1] - zy[0], fill=False, ec="k", lw=0.8,
                               ls="-", zorder=8))
        ax.annotate(f"{labels}: zoom →", (zx[1], zy[1]), xytext=(3, 3), textcoords="offset points",
                    fontsize=_FONT_NUM, color="red", fontweight="bold", zorder=8)

    handles = [
        Line2D([], [], ls=_STYLE.get(k, "-."), color="k", label=lab)
        for k, lab in (
            ("pwm-torque", "torque lines"),
            ("pwm-current", "current sidebands (Eq. 18/19)"),
            ("harmonic", "harmonics of f1"),
            ("mesh", "gear mesh k·z1·f_pinion"),
            ("dc-link", "DC link"),
            ("sensor", "sensors"),
        )
        if any(ln.kind == k for ln in result.lines)
    ]
    handles.append(Line2D([], [], ls="", marker="o", mfc="none", mec="red", label="resonance (crossing)"))
    if result.near_misses:
        handles.append(Line2D([], [], ls="", marker="^", mfc="none", mec="darkorange",
                              label=f"near miss (closest approach within {result.margin:.0%})"))
    handles.append(Line2D([], [], color="0.35", lw=1.2, label="eigenfrequency: mode, Hz, dominant element"))
    # at most four entries a row, so that a legend of every family stays inside the figure
    fig.legend(handles=handles, loc="lower center", ncols=min(len(handles), 4), fontsize=8, frameon=False)

    from ..io.figures import save_figure

    save_figure(fig, out, dpi=dpi)  # the format follows the extension (PNG, PDF, SVG)
    return out
