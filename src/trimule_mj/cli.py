"""The ``trimule`` command line: exit 0 on success, 2 on bad input, 1 on a failed computation."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Sequence
from pathlib import Path

from trimule_mj.errors import InputError, TriMuleError


def _cmd_path(args: argparse.Namespace) -> int:
    from trimule_mj.path import load_path, s_path
    from trimule_mj.path_outputs import write_path_outputs

    traj = s_path() if args.file is None else load_path(args.file)
    summary = write_path_outputs(traj, Path(args.out))
    print(f"wrote {args.out}: path length {summary['length_mm']:.3f} mm, "
          f"duration {summary['duration_s']:.2f} s")
    margins = summary["joint_limit_margins"]
    print("smallest joint-limit margins: " + ", ".join(f"{k} {v:.4g}" for k, v in margins.items()))
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``trimule`` and its subcommands."""
    parser = argparse.ArgumentParser(
        prog="trimule", description="TriMule hybrid robot: S-path reproduction of Zhao et al. 2024."
    )
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("path", help="sample the reference trajectory, write CSV and plots")
    p.add_argument("--out", default="out/path", help="output directory (default out/path)")
    p.add_argument("--file", default=None, help="a TOML path file instead of the paper's S path")
    p.set_defaults(func=_cmd_path)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``trimule`` console script."""
    parser = build_parser()
    args = parser.parse_args(argv)
    func: Callable[[argparse.Namespace], int] = args.func
    try:
        return func(args)
    except InputError as exc:
        print(f"trimule {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except TriMuleError as exc:
        print(f"trimule {args.command}: failed: {exc}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
