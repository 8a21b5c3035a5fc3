"""Running the ``raildrive`` command line inside a test, without capsys (usable in module-scoped fixtures)."""

from __future__ import annotations

import contextlib
import io

from raildrive.cli.main import main


def run_cli(argv: list[str]) -> tuple[int, str, str]:
    """Run ``raildrive ARGV``; returns the exit code, stdout and stderr."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = main(argv)
        except SystemExit as exc:  # argparse rejects an option value: exit code 2
            code = exc.code
    return code, out.getvalue(), err.getvalue()


def unlabelled_axes(fig) -> list[str]:
    """The axes of a drawn matplotlib figure that show tick labels but no axis label.

    An axis counts when it is visible and at least one of its tick labels carries text (a shared axis
    whose tick labels are hidden needs no label). Each entry names the figure (its suptitle or the
    axes' title), the axes' index and the axis: ``"Figure 13 ...: axes 0 x"``.
    """
    title = fig._suptitle.get_text() if getattr(fig, "_suptitle", None) is not None else ""
    missing = []
    for index, ax in enumerate(fig.axes):
        if not ax.get_visible() or not ax.axison:
            continue
        for name, axis, label in (("x", ax.xaxis, ax.get_xlabel()), ("y", ax.yaxis, ax.get_ylabel())):
            shown = axis.get_visible() and any(t.get_visible() and t.get_text() for t in axis.get_ticklabels())
            if shown and not label.strip():
                missing.append(f"{title or ax.get_title() or '(untitled)'}: axes {index} {name}")
    return missing


def check_figure_labels(mp) -> dict:
    """From now on (until ``mp`` undoes it) every matplotlib figure saved is counted in the returned
    ``{"figures": n, "unlabelled": [...]}`` and adds its :func:`unlabelled_axes` to it."""
    from matplotlib.figure import Figure

    original = Figure.savefig

    def savefig(self, *args, **kwargs):
        out = original(self, *args, **kwargs)  # draws the figure: tick labels exist from here on
        found["figures"] += 1
        found["unlabelled"].extend(unlabelled_axes(self))
        return out

    found: dict = {"figures": 0, "unlabelled": []}
    mp.setattr(Figure, "savefig", savefig)
    return found
