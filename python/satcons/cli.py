"""The ``satcons`` command line: reproduce the paper, run, predict, validate
and sweep scenario files."""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import sys
import time
from pathlib import Path
from typing import Any, List, Optional

import numpy as np

from . import _satcons
from ._api import predict
from ._repr import bytes_text
from ._scenario import load_scenario, validate_scenario

FORMAT_HELP = """\
Scenario files are TOML: model, t_span, a [graph] or [schedule], [saturation],
[initial], and optional [solver] and [output] sections. See README.md
("Scenario files") or the shipped examples (a SCENARIO may be one's name):
  satcons examples
"""


EXIT_CODES = """\
exit status:
  0    success
  1    a run failed or disagrees with the theory (paper, run), or a file has
       problems (validate)
  2    bad input: a wrong option or scenario, a file that cannot be read or
       written, a size above the memory budget (the message says which)
  130  interrupted (Ctrl-C); domain writes and counts only the runs that finished
"""


class UsageError(Exception):
    """A command-line value that cannot be used (exit status 2)."""


class Interrupted(Exception):
    """A command stopped by Ctrl-C after reporting what it had done (exit status 130)."""


def _formatter(prog: str) -> argparse.RawDescriptionHelpFormatter:
    return argparse.RawDescriptionHelpFormatter(prog, max_help_position=28)


def _out_dir(path: str, flag: str = "--out") -> Path:
    """The output folder given by ``flag``, created if needed; a clear error if it cannot be."""
    if not path:
        raise UsageError(f"{flag}: an empty path (give a folder, '.' for this one)")
    out = Path(path)
    if out.exists() and not out.is_dir():
        raise UsageError(f"{flag} {path}: exists and is not a folder")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise UsageError(f"{flag} {path}: cannot create the folder: {e.strerror or e}") from None
    return out


def _output(out: Path, base: str, suffix: str) -> Path:
    """The file ``base + suffix`` in ``out``, the scenario's name kept whole
    (``a.b.toml`` writes ``a.b.csv``, not ``a.csv``), refused at once if
    something other than a regular file is there (a symlink, a FIFO, a
    folder, a device; see :func:`satcons._io._check_output`)."""
    from ._io import _check_output

    path = out / (base + suffix)
    _check_output(str(path))
    return path


def _write_text(path: Path, replace_link: bool = False) -> Any:
    """``path`` opened for writing UTF-8 text through the one checked
    opener (:func:`satcons._io._open_output`)."""
    from ._io import _open_output

    return _open_output(str(path), replace_link, text=True)


def _write_binary(path: Path, replace_link: bool = False) -> Any:
    """``path`` opened for writing bytes through the one checked opener."""
    from ._io import _open_output

    return _open_output(str(path), replace_link)


def _save_png(fig: Any, path: Path) -> None:
    from ._io import _save_png as save

    save(fig, str(path), dpi=120)


def _finite(x: Any) -> Optional[float]:
    """``x`` as a float, or None where it is not finite (JSON has no Infinity or NaN)."""
    if x is None:
        return None
    x = float(x)
    return x if math.isfinite(x) else None


def _json_safe(v: Any) -> Any:
    """``v`` with every non-finite float replaced by None, for strict JSON."""
    if isinstance(v, dict):
        return {k: _json_safe(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_json_safe(x) for x in v]
    if isinstance(v, np.ndarray):
        return _json_safe(v.tolist())
    if isinstance(v, (float, np.floating)):
        return _finite(v)
    if isinstance(v, np.integer):
        return int(v)
    if isinstance(v, np.bool_):
        return bool(v)
    return v


def _dumps(v: Any, **kw: Any) -> str:
    return json.dumps(_json_safe(v), allow_nan=False, **kw)


def _shipped() -> dict:
    """The scenarios shipped in the package, ``{name: path}``, paper order first."""
    from ._scenario import shipped_scenarios

    return shipped_scenarios()


def _scenario_path(arg: str) -> str:
    """``arg`` if it is a file; else ``arg.toml``; else the shipped scenario
    of that name (``fig5a`` or ``fig5a.toml``; a bare name only, so nothing
    outside the package's folder can be reached); else a clear error
    listing them (as :func:`satcons.load_scenario` finds them)."""
    from ._scenario import resolve_scenario, shipped_scenarios

    try:
        path = resolve_scenario(arg)
    except _satcons.SatconsError as e:
        raise UsageError(f"{e}; see satcons examples") from None
    if not os.path.exists(path):
        raise UsageError(f"{arg}: no such file, and no shipped scenario of that name "
                         f"(shipped: {', '.join(shipped_scenarios())}; see satcons examples)")
    return path


def _load(args: argparse.Namespace):
    return load_scenario(_scenario_path(args.scenario), allow_outside=args.allow_outside_files)


def cmd_examples(args: argparse.Namespace) -> int:
    shipped = _shipped()
    if args.copy is None:
        from . import paper

        panels = {k: (panel, section) for k, section, panel in paper.CASES}
        for name, path in shipped.items():
            sc = load_scenario(path)
            panel = f"{panels[name][0]}: " if name in panels else ""
            print(f"{name:<7} {panel}{sc.description}")
        print(f"\nrun one with: satcons run {next(iter(shipped))} --plot; copy them with: satcons examples --copy DIR")
        return 0
    out = _out_dir(args.copy, "--copy")
    # lexists: a symlink, dangling or not, is a name already taken; it is
    # never written through (--force replaces the link itself).
    clash = [p.name for p in shipped.values() if os.path.lexists(out / p.name)]
    if clash and not args.force:
        raise UsageError(f"--copy {args.copy}: {', '.join(clash)} already there (--force overwrites)")
    for p in shipped.values():
        with _write_binary(out / p.name, replace_link=args.force) as f:
            f.write(p.read_bytes())
    print(f"copied {len(shipped)} scenarios to {out}/")
    return 0


def cmd_paper(args: argparse.Namespace) -> int:
    from . import paper

    if args.list:
        for key, section, panel in paper.CASES:
            print(f"{panel:<11} Section {section}: {paper.scenario_dir() / (key + '.toml')}")
        return 0
    _need_matplotlib()
    out = _out_dir(args.out)
    t = time.perf_counter()
    say = (lambda s: None) if args.quiet else (lambda s: print(s, flush=True))
    cases = paper.run(out, say)
    print(paper.markdown_table(cases))
    bad = [c.panel for c in cases if not c.agrees]
    print(f"\n{len(cases) - len(bad)}/{len(cases)} observations agree with the theory "
          f"({time.perf_counter() - t:.1f} s); figures and summary in {out}/")
    if bad:
        print("disagreements: " + ", ".join(bad), file=sys.stderr)
        return 1
    return 0


def _need_matplotlib() -> None:
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        raise SystemExit("error: this command draws figures and needs matplotlib: pip install 'satcons[plot]'")


def _prediction_text(model, x0) -> str:
    p = predict(model, x0)
    lines = [f"theorem:        {p.theorem or 'none applies'}",
             f"consensus:      {({True: 'yes', False: 'no', None: 'the theory does not say'})[p.consensus]}"]
    if p.decision_value is not None:
        lines.append(f"decision value: {p.decision_value:.6g}")
    if p.decision_values is not None:
        lines.append("decision value: (" + ", ".join(f"{v:.6g}" for v in p.decision_values) + ") per component")
    if p.limit is not None and p.consensus is False:
        lim = ", ".join("open" if not np.isfinite(v) else f"{v:.6g}" for v in np.ravel(p.limit))
        lines.append(f"limits:         [{lim}]")
    lines.append(f"reason:         {p.reason}")
    return "\n".join(lines)


def cmd_predict(args: argparse.Namespace) -> int:
    sc = _load(args)
    if args.json:
        p = predict(sc.model, sc.x0)
        d: dict = {"theorem": p.theorem, "consensus": p.consensus, "decision_value": _finite(p.decision_value)}
        if p.decision_value is not None and d["decision_value"] is None:
            d["decision_value_note"] = f"not finite ({p.decision_value})"
        if p.decision_values is not None:
            d["decision_values"] = [_finite(v) for v in p.decision_values]
        d["limit"] = None if p.limit is None else [_finite(v) for v in np.ravel(p.limit)]
        if p.limit is not None and any(v is None for v in d["limit"]):
            d["limit_note"] = "null entries are open (not finite)"
        d["reason"] = p.reason
        print(_dumps(d, indent=2))
    else:
        print(f"{sc.name}: {sc.description}")
        print(_prediction_text(sc.model, sc.x0))
    return 0


def cmd_validate(args: argparse.Namespace) -> int:
    status = 0
    for path in args.scenario:
        problems = validate_scenario(_scenario_path(path), allow_outside=args.allow_outside_files)
        if problems:
            status = 1
            print(f"{path}: {len(problems)} problem(s)")
            for p in problems:
                print(f"  {path}: {p}")
        else:
            print(f"{path}: ok")
    return status


def _columns(model) -> List[str]:
    n = model.n
    if isinstance(model, _satcons.DoubleIntegrator):
        return [f"x{i}" for i in range(n)] + [f"v{i}" for i in range(n)]
    if model.agent_dim > 1:  # agent-major, as the state
        return [f"x{i}_{k}" for i in range(n) for k in range(model.agent_dim)]
    return [f"x{i}" for i in range(n)]


def cmd_run(args: argparse.Namespace) -> int:
    sc = _load(args)
    fmt = args.format or sc.output["format"]
    out = _out_dir(args.out)
    base = Path(args.scenario).stem
    plot = args.plot if args.plot is not None else sc.output["plot"]
    for suffix in ("." + fmt, ".png") if plot else ("." + fmt,):
        _output(out, base, suffix)  # refused before the run, not after it
    try:
        res = sc.simulate(**_method_override(args))
    except KeyboardInterrupt as e:
        part = getattr(e, "partial_result", None)
        at = "" if part is None or len(part.t) == 0 else f" at t = {part.t[-1]:.6g}"
        raise Interrupted(f"interrupted{at}; nothing written") from None
    cols = _columns(sc.model)
    if fmt in TABLE_FORMATS:
        path = _write_table(out, base, {"t": res.t, **dict(zip(cols, res.y))}, fmt)
    elif fmt == "npz":
        path = _output(out, base, ".npz")
        res.save(path)
    else:
        path = _output(out, base, ".json")
        with _write_text(path) as f:
            f.write(_dumps({"name": sc.name, "columns": cols, "t": res.t, "y": res.y,
                            "status": res.status, "message": res.message, "nfev": res.nfev,
                            "invariants": res.invariants}))
    print(f"{sc.name}: {res.message}; {res.nfev} evaluations, {res.naccept} steps; wrote {path}")
    print(_prediction_text(sc.model, sc.x0))
    j = res.verdict()
    print(f"observed:       {j.verdict.value}, final spread {j.spread:.3g} (tolerance {j.tol:.3g})"
          + ("" if res.decision_value() is None else f", value {res.decision_value():.6g}"))
    _print_convergence(res)
    for w in res.warnings:
        print(f"warning: {w}", file=sys.stderr)
    if plot:
        _need_matplotlib()
        import matplotlib

        matplotlib.use("Agg")
        from . import plot

        ax = plot.trajectories(res, sc.model, title=sc.output["title"] or sc.name)
        fig = (ax[0] if isinstance(ax, list) else ax).figure
        png = _output(out, base, ".png")
        _save_png(fig, png)
        print(f"wrote {png}")
    return 0 if res.success else 1


def _sweep_args(args: argparse.Namespace, dim: int) -> None:
    """Refuses sweep options that cannot be used, naming the option."""
    if args.samples < 1:
        raise UsageError(f"--samples {args.samples}: must be at least 1")
    # The initial states and the final states, plus about 128 bytes of outcome columns a run.
    need = args.samples * (2 * dim * 8 + 128)
    budget = _satcons.memory_budget()
    if need > budget:
        raise UsageError(f"--samples {args.samples}: {args.samples} runs of {dim} states would need "
                         f"{bytes_text(need)} (initial and final states, outcomes), above the memory budget of "
                         f"{bytes_text(budget)}")
    if not 0 <= args.seed < 2**64:
        raise UsageError(f"--seed {args.seed}: must be an integer in 0 .. 2**64 - 1")
    lo, hi = args.box
    if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi and math.isfinite(hi - lo)):
        raise UsageError(f"--box {lo:g} {hi:g}: needs finite LO < HI (with HI - LO finite)")
    if args.threads is not None and not 1 <= args.threads <= 1024:
        raise UsageError(f"--threads {args.threads}: must be between 1 and 1024")


def _cell(v: Any) -> str:
    """A CSV cell; floats as the shortest text that reads back exactly (``repr``)."""
    return repr(float(v)) if isinstance(v, (float, np.floating)) else str(v)


#: The formats of the command line's tables (``satcons run``, ``satcons domain``).
TABLE_FORMATS = ("csv", "parquet")


def _write_table(out: Path, base: str, cols: dict, fmt: str) -> Path:
    """Writes ``cols`` (name: 1-D array, all of one length) to ``base`` in
    ``out`` with the suffix of ``fmt``, the one writer of every table the
    command line writes: CSV with a header row and each float as the shortest
    text that reads back exactly, or Parquet (needs pyarrow; never chosen for
    the user). Only a regular file is written (see :func:`_output`)."""
    if fmt == "parquet":
        try:
            import pyarrow as pa
            import pyarrow.parquet as pq
        except ImportError:
            raise UsageError("--format parquet needs pyarrow (pip install pyarrow); or use --format csv") from None
        path = _output(out, base, ".parquet")
        table = pa.table({k: (np.asarray(v).astype(str) if np.asarray(v).dtype == object else v)
                          for k, v in cols.items()})
        with _write_binary(path) as f:
            pq.write_table(table, f)
        return path
    path = _output(out, base, ".csv")
    rows = len(next(iter(cols.values()))) if cols else 0
    with _write_text(path) as f:
        f.write(",".join(cols) + "\n")
        for r in range(rows):
            f.write(",".join(_cell(cols[k][r]) for k in cols) + "\n")
    return path


def cmd_sweep(args: argparse.Namespace) -> int:
    from ._sweep import domain_of_attraction

    sc = _load(args)
    _sweep_args(args, sc.model.dim)
    out = _out_dir(args.out)
    base = Path(args.scenario).stem + "_domain"
    import importlib.util

    drawn = importlib.util.find_spec("matplotlib") is not None
    for suffix in ("." + args.format, ".png") if drawn else ("." + args.format,):
        _output(out, base, suffix)  # refused before the runs, not after them
    lo, hi = args.box
    t = time.perf_counter()
    try:
        solver = {k: v for k, v in sc.options.items() if k != "t_eval"}
        solver.update(_method_override(args))
        d = domain_of_attraction(sc.model, args.samples, box=(lo, hi), seed=args.seed, t_span=sc.t_span,
                                 threads=args.threads, **solver)
    except KeyboardInterrupt as e:
        # Ctrl-C: write and count the runs that finished, then exit 130.
        d = getattr(e, "partial_result", None)
        if d is None:
            raise
    wall = time.perf_counter() - t
    sw = d.sweep
    # Runs that ended (finished, or stopped with a status such as max_steps);
    # interrupted and cancelled ones are neither written nor counted.
    done = ~np.isin(sw.status, ["interrupted", "cancelled"])
    finished = int(done.sum())
    # The runs that ended, each with its initial state (DomainResult.table).
    path = _write_table(out, base, d.table(), args.format)
    a, away = d.agreement(), d.agreement(margin=0.05)
    rate = f" ({finished / wall:.0f} runs/s)" if wall > 0 else ""
    print(f"{finished} runs in {wall:.2f} s{rate}; wrote {path}")
    print(f"agree {a['agree']}, disagree {a['disagree']}, undecided {a['undecided']}, "
          f"no prediction {a['no_prediction']}, "
          f"not finished {a['not_finished'] - (len(sw) - finished)}")
    if d.theorem is None:
        print(f"no theorem applies to this model, so no bounds are predicted and every run is a measurement "
              f"({d.decision_name} is set against {d.bounds} for reference only)")
    else:
        print(f"farther than 0.05 from Theorem {d.theorem}'s bounds {d.bounds} (where a finite span can decide): "
              f"agree {away['agree']}, disagree {away['disagree']}")
    if sw.interrupted:
        raise Interrupted(f"interrupted: {finished} of {args.samples} runs finished; "
                          f"{args.samples - finished} interrupted or cancelled and not written")
    try:
        import matplotlib

        matplotlib.use("Agg")
        from . import plot

        axs = plot.domain_of_attraction(d, title=f"{sc.name}: {args.samples} sampled initial states")
        fig = (axs[0] if isinstance(axs, list) else axs).figure
        png = _output(out, base, ".png")
        _save_png(fig, png)
        print(f"wrote {png}")
    except ImportError:
        print("(matplotlib not installed: no picture)")
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="satcons", formatter_class=_formatter,
        description="Consensus networks with output saturations (Lim & Ahn): simulate scenario files, "
                    "predict their outcome from the paper's theorems, and reproduce the paper's Section 6.",
        epilog="examples:\n  satcons paper --out paper-figures\n  satcons examples\n  satcons run fig6b --plot\n"
               "  satcons run examples/scenarios/fig6b.toml --plot\n"
               "  satcons predict examples/scenarios/fig2b.toml\n  satcons validate my.toml\n"
               "  satcons domain examples/scenarios/fig2a.toml --samples 2000\n\n" + FORMAT_HELP + "\n" + EXIT_CODES)
    from importlib.metadata import PackageNotFoundError, version

    try:
        v = version("satcons")
    except PackageNotFoundError:  # a source tree on sys.path, not installed
        v = "unknown"
    p.add_argument("--version", action="version", version=f"satcons {v}")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")

    q = sub.add_parser("paper", formatter_class=_formatter, help="reproduce Section 6 (figures and summary)",
                       description="Run the twelve simulations of the paper's Section 6, draw one PNG per panel "
                                   "of Figs. 2, 3, 5, 6, 7, 8 and 10 and the graphs of Figs. 4 and 9, and write "
                                   "summary.md and summary.csv comparing each theorem's prediction with the "
                                   "simulation. Exits with status 1 if any observation disagrees.",
                       epilog="example:\n  satcons paper --out paper-figures")
    q.add_argument("--out", default="paper-figures", metavar="DIR", help="output folder (default: paper-figures)")
    q.add_argument("--quiet", action="store_true", help="print only the final table")
    q.add_argument("--list", action="store_true", help="list the scenario files and exit")
    q.set_defaults(func=cmd_paper)

    q = sub.add_parser("examples", formatter_class=_formatter, help="list the shipped scenarios, or copy them",
                       description="List the scenario files shipped with satcons (the paper's Section 6 runs), "
                                   "one line each with what it shows, or copy them into a folder to edit. "
                                   "Every command that takes a SCENARIO also takes a shipped one by name.",
                       epilog="examples:\n  satcons examples\n  satcons examples --copy my-scenarios\n"
                              "  satcons run fig5a --plot")
    q.add_argument("--copy", metavar="DIR", help="copy the scenario files into DIR (created if needed)")
    q.add_argument("--force", action="store_true", help="with --copy: overwrite files already in DIR")
    q.set_defaults(func=cmd_examples)

    q = sub.add_parser("run", formatter_class=_formatter, help="simulate a scenario file",
                       description="Simulate SCENARIO and write its trajectory (t and every state component) "
                                   "as CSV, NPZ or JSON, optionally with a plot; prints the theory's prediction "
                                   "next to what was observed. Exits with status 1 if the run failed.",
                       epilog="example:\n  satcons run examples/scenarios/fig6b.toml --out runs --format npz --plot\n\n"
                              + FORMAT_HELP)
    q.add_argument("scenario", metavar="SCENARIO", help="a scenario TOML file, or a shipped one's name (fig5a)")
    _outside_flag(q)
    q.add_argument("--out", default=".", metavar="DIR", help="output folder (default: current)")
    q.add_argument("--format", choices=["csv", "parquet", "npz", "json"],
                   help="output format (default: the file's); npz holds the whole result, read back with "
                        "sc.load_result; parquet needs pyarrow")
    q.add_argument("--plot", dest="plot", action="store_true", default=None, help="draw the trajectories (PNG)")
    q.add_argument("--no-plot", dest="plot", action="store_false", help="do not draw")
    _method_flag(q)
    q.set_defaults(func=cmd_run)

    q = sub.add_parser("predict", formatter_class=_formatter, help="what the theory says for a scenario",
                       description="Print the theorem that applies to SCENARIO, whether consensus is predicted, "
                                   "the decision value and any closed-form limits (Section 4.3).",
                       epilog="example:\n  satcons predict examples/scenarios/fig6b.toml --json")
    q.add_argument("scenario", metavar="SCENARIO", help="a scenario TOML file, or a shipped one's name (fig5a)")
    _outside_flag(q)
    q.add_argument("--json", action="store_true", help="print JSON")
    q.set_defaults(func=cmd_predict)

    q = sub.add_parser("validate", formatter_class=_formatter, help="check scenario files",
                       description="Check each SCENARIO and report every problem in it with its line and key "
                                   "(unknown keys, wrong types, missing fields, invalid values). Exits with "
                                   "status 1 if any file has a problem.",
                       epilog="example:\n  satcons validate examples/scenarios/*.toml")
    q.add_argument("scenario", nargs="+", metavar="SCENARIO", help="scenario TOML files (or shipped names)")
    _outside_flag(q)
    q.set_defaults(func=cmd_validate)

    q = sub.add_parser("domain", formatter_class=_formatter,
                       help="sample initial states, compare with the theory (domain of attraction)",
                       description="Sample initial states uniformly in a box, run SCENARIO's model from each in "
                                   "parallel, compare the outcomes with the theorem's region (what "
                                   "sc.domain_of_attraction does), and write a table (SCENARIO_domain.csv, or "
                                   ".parquet with --format parquet) and a picture. The table has one row per run: its "
                                   "decision value, prediction, verdict, status, and its initial state as "
                                   "columns x0_0, x0_1, ... (and v0_0, ... for double integrators), so any "
                                   "run can be repeated with sc.simulate.",
                       epilog="example:\n  satcons domain examples/scenarios/fig2a.toml --samples 2000 --seed 1")
    q.add_argument("scenario", metavar="SCENARIO",
                   help="a scenario TOML file or a shipped one's name (its model, span and tolerances)")
    _outside_flag(q)
    q.add_argument("--samples", type=int, required=True, metavar="M", help="number of initial states")
    q.add_argument("--seed", type=int, default=0, help="sampling seed (default 0)")
    q.add_argument("--format", choices=list(TABLE_FORMATS), default="csv",
                   help="the table's format (default csv; parquet needs pyarrow)")
    q.add_argument("--box", type=float, nargs=2, default=(-10.0, 10.0), metavar=("LO", "HI"),
                   help="sampling box (default -10 10)")
    q.add_argument("--threads", type=int, default=None, help="worker threads (default: one per core)")
    q.add_argument("--out", default=".", metavar="DIR", help="output folder (default: current)")
    _method_flag(q)
    q.set_defaults(func=cmd_sweep)
    _rates_parser(sub)
    _negative_numbers_are_values(p, sub)
    return p


#: What argparse should take for a negative number, not an option: ``-0.5``,
#: ``-1e308``, ``-0.5,0.5`` (a list), ``-inf`` (argparse's own test takes
#: only ``-5`` and ``-.5``). No option of the CLI starts with a digit.
_NEGATIVE = re.compile(r"^-(\d|\.\d|inf(inity)?\b|nan\b)", re.IGNORECASE)


def _negative_numbers_are_values(p: argparse.ArgumentParser, sub: Any) -> None:
    for q in [p, *sub.choices.values()]:
        q._negative_number_matcher = _NEGATIVE


def _method_flag(q: argparse.ArgumentParser) -> None:
    q.add_argument("--method", choices=["auto", "dopri5", "rkc", "rodas"], default=None,
                   help="the integrator, over the scenario's [solver] method (default: the file's, else auto)")


def _method_override(args: argparse.Namespace) -> dict:
    """``{"method": ...}`` when ``--method`` was given, else nothing."""
    return {} if getattr(args, "method", None) is None else {"method": args.method}


def _outside_flag(q: argparse.ArgumentParser) -> None:
    q.add_argument("--allow-outside-files", action="store_true",
                   help="let the scenario read files outside its folder (absolute paths, '..')")


# The speed of convergence: `run`'s table and the `rates` study (docs/convergence.md).

#: Above this many agents `run` leaves lambda_2 out of its table (a sparse
#: eigenvalue solve can take longer than the run).
_RUN_REFERENCE_LIMIT = 3000


def _print_convergence(res: Any) -> None:
    """The convergence table of a run, indented under a heading."""
    try:
        rep = res.convergence(reference=res.model.n <= _RUN_REFERENCE_LIMIT)
    except _satcons.SatconsError as e:
        print(f"convergence: not measured ({e})")
        return
    print("convergence (measured from the samples; docs/convergence.md):")
    for line in rep.table().splitlines():
        print("  " + line)


def _csv_list(kind: type, option: str):
    """An argparse type: comma-separated values of ``kind``, named by ``option`` when bad."""
    def parse(text: str) -> list:
        try:
            values = [kind(v) for v in text.split(",") if v.strip()]
        except ValueError:
            raise argparse.ArgumentTypeError(f"{option} {text}: expected comma-separated "
                                             f"{'integers' if kind is int else 'numbers'}") from None
        if not values:
            raise argparse.ArgumentTypeError(f"{option} {text!r}: give at least one value")
        if kind is float and not all(math.isfinite(v) for v in values):
            raise argparse.ArgumentTypeError(f"{option} {text}: values must be finite")
        return values
    return parse


def cmd_rates(args: argparse.Namespace) -> int:
    from ._convergence import convergence_study

    _need_matplotlib()
    out = _out_dir(args.out)
    for name in ("sizes", "seeds"):
        bad = [v for v in getattr(args, name) if v < (2 if name == "sizes" else 0)]
        if bad:
            raise UsageError(f"--{name} {bad[0]}: must be at least {2 if name == 'sizes' else 0}")
    if any(w < 0 for w in args.widths):
        raise UsageError(f"--widths: must be at least 0, got {min(args.widths):g}")
    if not (args.level > 0 and math.isfinite(args.level)):
        raise UsageError(f"--level {args.level:g}: must be positive and finite")
    if not (args.eps > 0 and math.isfinite(args.eps)):
        raise UsageError(f"--eps {args.eps:g}: must be positive and finite")
    if args.threads is not None and not 1 <= args.threads <= 1024:
        raise UsageError(f"--threads {args.threads}: must be between 1 and 1024")
    t = time.perf_counter()
    try:
        st = convergence_study(args.family, args.sizes, args.means, widths=args.widths, seeds=args.seeds,
                               level=args.level, k=args.k, d=args.d, p=args.p,
                               graph_seed=args.graph_seed, eps=args.eps, samples=args.samples,
                               threads=args.threads, max_agent_steps=args.max_agent_steps,
                               **_method_override(args))
    except KeyboardInterrupt as e:
        st = getattr(e, "partial_result", None)
        if st is None:
            raise
        raise Interrupted(f"interrupted: {int((st.status != 'cancelled').sum())} of {len(st)} runs started; "
                          "nothing written") from None
    import matplotlib

    matplotlib.use("Agg")
    from ._plot_rates import rates_figures

    paths = rates_figures(st, out, stem=args.stem)
    reached = int(np.isfinite(st.t_consensus).sum())
    print(f"{len(st)} runs in {time.perf_counter() - t:.1f} s; {reached} reached spread {args.eps:g}")
    print("measurements, not theorems (mean and width in units of the level s):")
    head = ("n", "lambda_2", "mean", "width", "seed", f"time to {args.eps:g}", "T_lin", "rate / lambda_2")
    rows = []
    for r in range(len(st)):
        ratio = st.rate[r] / st.lambda_2[r] if st.lambda_2[r] > 0 else float("nan")
        rows.append((str(st.n[r]), f"{st.lambda_2[r]:.4g}", f"{st.mean[r]:g}", f"{st.width[r]:g}", str(st.seed[r]),
                     f"{st.t_consensus[r]:.4g}", f"{st.t_lin[r]:.4g}", f"{ratio:.4f}"))
    widths = [max(len(h), *(len(row[k]) for row in rows)) for k, h in enumerate(head)]
    for row in [head, *rows]:
        print("  " + "  ".join(cell.rjust(w) for cell, w in zip(row, widths)))
    for p in paths:
        print(f"wrote {p}")
    return 0


def _rates_parser(sub: Any) -> None:
    from ._convergence import FAMILIES

    q = sub.add_parser("rates", formatter_class=_formatter, help="measure the speed of convergence over a graph family",
                       description="Run single integrators with Saturation(level) on a family of graphs, from "
                                   "initial states of given means (in units of the level) and widths, and measure "
                                   "each run's time to consensus, T_lin (when every agent is linear for good) and "
                                   "final rate (docs/convergence.md). Draws time against lambda_2, time against "
                                   "the mean, and T_lin against the initial spread, each PNG with its CSV. These "
                                   "are measurements, not theorems. Families: "
                                   + "; ".join(f"{k}: {v}" for k, v in FAMILIES.items()) + ".",
                       epilog="example:\n  satcons rates --family ring --sizes 10,20,40,80 "
                              "--means 0,0.5,0.8,0.9,0.95 --widths 1,2,4 --out rates")
    q.add_argument("--family", required=True, choices=list(FAMILIES), help="the graph generator")
    q.add_argument("--sizes", required=True, type=_csv_list(int, "--sizes"), metavar="N,N,...",
                   help="sizes (agents; the side for grid)")
    q.add_argument("--means", required=True, type=_csv_list(float, "--means"), metavar="M,M,...",
                   help="mean x0 / level (consensus needs |mean| <= 1)")
    q.add_argument("--widths", type=_csv_list(float, "--widths"), default=[2.0], metavar="W,W,...",
                   help="half-widths of the initial draw, in units of the level (default 2)")
    q.add_argument("--seeds", type=_csv_list(int, "--seeds"), default=[0], metavar="S,S,...",
                   help="seeds of the initial draws (default 0)")
    q.add_argument("--level", type=float, default=1.0, help="the saturation level s (default 1)")
    q.add_argument("--k", type=int, default=None,
                   help="ring: neighbours per side (default 1); watts_strogatz: neighbours in all, as networkx's k "
                        "(default 2)")
    q.add_argument("--d", type=int, default=None, help="degree: random_regular (default 4)")
    q.add_argument("--p", type=float, default=None,
                   help="erdos_renyi: edge probability (default min(1, 2 ln(n)/n)); watts_strogatz: rewiring probability "
                        "(default 0.2)")
    q.add_argument("--graph-seed", type=int, default=0, help="seed of the random graphs (default 0)")
    q.add_argument("--eps", type=float, default=1e-3, help="consensus: spread at most eps (default 1e-3)")
    q.add_argument("--samples", type=int, default=2000, help="output times per run (default 2000)")
    q.add_argument("--threads", type=int, default=None, help="worker threads (default: one per core)")
    q.add_argument("--max-agent-steps", type=float, default=1e10,
                   help="refuse a study whose estimated work is above this (default 1e10)")
    q.add_argument("--out", default=".", metavar="DIR", help="output folder (default: current)")
    q.add_argument("--stem", default="rates", help="prefix of the files written (default rates)")
    _method_flag(q)
    q.set_defaults(func=cmd_rates)


def _error(msg: object, code: int) -> int:
    print(f"error: {msg}", file=sys.stderr)
    return code


def main(argv: Optional[List[str]] = None) -> int:
    """Runs one command; the exit status follows EXIT_CODES (never a traceback)."""
    try:
        parser = build_parser()
        if not (sys.argv[1:] if argv is None else argv):
            parser.print_help()  # a bare `satcons`: what it can do
            return 0
        args = parser.parse_args(argv)
        return args.func(args)
    except SystemExit as e:
        # argparse (status 2 on a bad option, 0 for --help) and _need_matplotlib.
        if isinstance(e.code, str):
            print(e.code, file=sys.stderr)
            return 2
        return 0 if e.code is None else int(e.code)
    except (UsageError, _satcons.SatconsError) as e:
        return _error(e, 2)
    except Interrupted as e:
        print(e, file=sys.stderr)
        return 130
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # Output piped into `head` and the like: stop quietly.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except OSError as e:
        where = f" {e.filename}" if getattr(e, "filename", None) else ""
        return _error(f"cannot read or write{where}: {e.strerror or e}", 2)
    except MemoryError:
        return _error("out of memory (lower the sizes, or set satcons.set_memory_budget)", 2)
    except (ValueError, TypeError, OverflowError) as e:
        return _error(e, 2)
    except Exception as e:  # noqa: BLE001 - a bug; still no traceback on the user's terminal
        return _error(f"internal error ({type(e).__name__}: {e}); please report it", 1)


if __name__ == "__main__":
    sys.exit(main())
