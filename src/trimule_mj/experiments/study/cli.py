"""``trimule study SPEC [--out DIR] [--scheduler ADDRESS] [--workers N]``."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

from trimule_mj.errors import InputError, TriMuleError
from trimule_mj.experiments.study.execution import execute_study
from trimule_mj.experiments.study.spec import load_study

# ----------------------------------------------------------------------------- command line


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of ``trimule study SPEC [--out DIR] [--scheduler ADDRESS] [--workers N]``."""
    from trimule_mj.argtypes import int_at_least
    from trimule_mj.experiments.study.spec import bundled_studies_dir

    bundled = ", ".join(sorted(p.stem for p in bundled_studies_dir().glob("*.toml")))
    parser.add_argument(
        "spec", metavar="SPEC", help=f"study spec (TOML), or the name of a bundled study: {bundled}"
    )
    parser.add_argument(
        "--out",
        default=None,
        help="study directory (default out/studies/<name>); re-running into "
        "it runs only the points not yet finished",
    )
    parser.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help="address of a running Dask scheduler, e.g. tcp://10.0.0.5:8786 "
        "(default: a local cluster on 127.0.0.1)",
    )
    parser.add_argument(
        "--workers",
        type=int_at_least(1),
        default=None,
        metavar="N",
        help="worker processes of the local cluster (default: one per CPU)",
    )
    parser.add_argument(
        "--model",
        default=None,
        metavar="FILE",
        help="the laws' analytic model: trimule identify's identified.toml (in place of the "
        "spec's model; default: the spec's, or the nominal model)",
    )
    parser.add_argument(
        "--friction-ff",
        action="store_true",
        help="add the identified friction as feedforward from the reference rate (needs a model)",
    )
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")


def main_study(args: argparse.Namespace) -> int:
    """``trimule study``: 2 on bad input, 1 if the study could not run, if no point succeeded,
    or if some points could not be run by a worker; 0 otherwise, even when some points
    failed (their rows say why)."""
    try:
        spec = load_study(args.spec)
        out = Path(args.out) if args.out else Path("out") / "studies" / spec.name
        result = execute_study(
            args.spec,
            out,
            scheduler=args.scheduler,
            workers=args.workers,
            progress=not getattr(args, "no_progress", False),
            model=getattr(args, "model", None),
            friction_ff=getattr(args, "friction_ff", False),
        )
    except InputError as exc:
        print(f"trimule study: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(
            "trimule study: interrupted; the finished points are kept, re-run the same "
            "command to run the others",
            file=sys.stderr,
        )
        return 130
    except (TriMuleError, OSError) as exc:
        print(f"trimule study: failed: {exc}", file=sys.stderr)
        return 1
    print(
        f"study {spec.name}: {result.points} points, {result.ok} ok, {result.failed} failed "
        f"({result.ran} run now, {result.skipped} already finished)"
    )
    if result.failed:
        print(f"{result.failed} points failed; see {out / 'worst.md'}")
    print(f"wrote {result.table} and {out / 'results.csv'}")
    if result.points and result.ok == 0 and not result.unfinished:
        print(
            f"trimule study: failed: none of the {result.points} point"
            f"{'s' if result.points != 1 else ''} succeeded; the first error: "
            f"{result.first_error}",
            file=sys.stderr,
        )
        return 1
    if result.unfinished:
        print(
            f"trimule study: failed: {result.unfinished} points could not be run by a worker; "
            "re-run the same command to retry them",
            file=sys.stderr,
        )
        return 1
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m trimule_mj.experiments.study SPEC ...`` (the same as ``trimule study``)."""
    parser = argparse.ArgumentParser(prog="trimule study", description=__doc__.splitlines()[0])
    add_arguments(parser)
    return main_study(parser.parse_args(argv))
