"""The plots ``aarwake plot`` writes: which files a set of plot names makes, and writing them.

:func:`write_plots` takes the plot names (:data:`PLOT_CHOICES`), refuses before any work a PNG
that already exists (unless ``force``) and writes each one through :mod:`aarwake.plots` and
:mod:`aarwake.trust_plots`. The study's own figures are redrawn in the study's folder (the study
made them) and copied into ``out_dir`` when that is another folder.

The span loading is the tanker's, not the table's: :func:`table_tanker` finds the tanker file a
table was made from through the file name its meta records (``tanker_file``, with the run's
``overrides``), so that a plot of another tanker's table draws that tanker, or says that it
cannot and asks for the file.
"""

from __future__ import annotations

from pathlib import Path

from .errors import UsageError

__all__ = ["PLOT_CHOICES", "EVERY_PLOT", "STUDY_FIGURES", "expand_choices", "table_tanker", "write_plots"]

#: the names ``aarwake plot --which`` takes ("all": every one; "study" only with a study's results)
PLOT_CHOICES = ("fig1", "sections", "tip", "oyz", "span-loading", "axes", "study", "trust", "positions", "all")
#: what "all" means, "study" added when the study folder holds a study's results
EVERY_PLOT = ("fig1", "sections", "tip", "oyz", "span-loading", "axes", "trust", "positions")
#: the study's figures that "study" redraws (span_ratio.png only when the study made it)
STUDY_FIGURES = ("fig4_rolling_moment.png", "dCl_map.png", "span_ratio.png")
_OTHER_FILES = {"span-loading": "span_loading.png", "axes": "axes_and_signs.png"}


def expand_choices(which, study_dir):
    """``which`` (names of :data:`PLOT_CHOICES`, None for all) with "all" expanded."""
    which = list(which or ["all"])
    if "all" in which:
        which = list(EVERY_PLOT) + (["study"] if (Path(study_dir) / "study.csv").is_file() else [])
    return which


def _tanker_matches(tanker, meta):
    """Whether a loaded tanker file is the one ``meta`` was made from: same aircraft name, span and condition."""
    same = tanker.aircraft.name == meta.get("tanker")
    for value, key in ((tanker.span_m, "span_m"), (tanker.flight.mach, "mach"), (tanker.flight.CL, "CL")):
        same = same and key in meta and abs(value - float(meta[key])) <= 1e-9 * max(1.0, abs(value))
    return same


def table_tanker(table_path):
    """The tanker file a table was made from, loaded with the overrides of its run (a
    :class:`aarwake.tanker.model.TankerFile`), or a UsageError asking for ``--tanker FILE``.

    The table's meta records the tanker file's name (``tanker_file``) but not its folder: it is
    looked for beside the table, in the current folder and among the shipped aircraft
    (aarwake/aircraft/), and taken where its aircraft name, span, Mach number and CL (with the
    meta's ``overrides``) are the table's.
    """
    from .runtime.table import read_table_meta
    from .shipped import default_tanker_path
    from .tanker.tablegen import read_tanker

    table_path = Path(table_path)
    meta = read_table_meta(table_path)
    # (tables regenerated with --set before the generator recorded the bare name carry the overrides after it)
    name = str(meta.get("tanker_file") or "").split(" (with overrides ")[0]
    ask = "give the tanker file the table was made from with --tanker FILE (or leave span-loading out of --which)"
    if not name:
        raise UsageError(f"the table {table_path} does not name the tanker file it was made from (meta); {ask}")
    folders = dict.fromkeys((table_path.parent, Path.cwd(), default_tanker_path().parent))
    found = []
    for folder in folders:
        candidate = folder / name
        if candidate.is_file():
            tanker = read_tanker(candidate, meta.get("overrides") or None)
            if _tanker_matches(tanker, meta):
                return tanker
            found.append(str(candidate))
    where = ", ".join(str(f) for f in folders)
    if found:
        raise UsageError(
            f"the table {table_path} was made from a tanker file {name} (meta) of the {meta.get('tanker')}; "
            f"{' and '.join(found)} describe another aircraft or condition (edited since?); {ask}"
        )
    raise UsageError(
        f"the table {table_path} was made from a tanker file {name} (meta), found in none of {where}; {ask}"
    )


def write_plots(which, out_dir, *, table_path, tanker, study_dir, x_spans, b_receiver_m, force=False):
    """Write the plots ``which`` (expanded names) into ``out_dir``; returns the paths written.

    ``table_path`` is the table of the wake plots, ``tanker`` the tanker of "span-loading" (a tanker
    file's path or a :class:`~aarwake.tanker.model.TankerFile`, e.g. :func:`table_tanker`'s),
    ``study_dir`` the study folder of "study"; ``x_spans`` the station of fig1, oyz and trust
    (tanker spans, negative behind the apex); ``b_receiver_m`` the receiver's span of "trust", m.
    An existing PNG of these names is refused before any work unless ``force``.
    """
    from . import plots
    from .files import atomic_output, refuse_existing

    out_dir = Path(out_dir)
    study_dir = Path(study_dir)
    wake = [w for w in which if w in plots.WAKE_PLOTS]
    names = [plots.WAKE_PLOTS[w][1] for w in wake]
    names += [name for w, name in _OTHER_FILES.items() if w in which]
    if "study" in which and study_dir.resolve() != out_dir.resolve():
        names += list(STUDY_FIGURES)
    # the study's own figures in study_dir are redrawn there: the study made them
    refuse_existing([out_dir / name for name in names], force)

    written = []
    if wake:
        table = plots.load_or_default(table_path)
        try:
            written += plots.plot_wake(table, out_dir, wake, x_spans=x_spans)
        except ValueError as exc:
            raise UsageError(str(exc)) from None
    if "span-loading" in which:
        from .tanker.model import TankerFile, load_tanker, solve_tanker

        solved = solve_tanker(tanker if isinstance(tanker, TankerFile) else load_tanker(tanker))
        written.append(plots.plot_span_loading(solved, out_dir / _OTHER_FILES["span-loading"]))
    if "axes" in which:
        written.append(plots.plot_axes_drawing(out_dir / _OTHER_FILES["axes"]))
    if "trust" in which or "positions" in which:
        from . import trust_plots

        table = plots.load_or_default(table_path)
        if "trust" in which:
            lo, hi = (-b / table.span_m for b in table.bounds_m[0][::-1])
            if not lo <= -x_spans <= hi:
                raise UsageError(f"--x-spans {-x_spans:g} is outside the table's grid ({lo:g} to {hi:g} spans behind)")
            written.append(trust_plots.plot_trust_region(table, out_dir / "trust_region.png", x_spans, b_receiver_m))
        if "positions" in which:
            written.append(trust_plots.plot_refuelling_positions(table, out_dir / "refuelling_positions.png"))
    if "study" in which:
        for made in map(Path, plots.plot_study(study_dir)):
            written.append(made)
            if made.parent.resolve() != out_dir.resolve():
                with atomic_output(out_dir / made.name) as fh:  # a copy, written as every file is
                    fh.write(made.read_bytes())
                written.append(out_dir / made.name)
    return written
