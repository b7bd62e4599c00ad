"""The ``symfd`` command line.

Each subcommand is a small function that parses nothing itself: argparse
builds the options, the function calls the Python API and prints. Errors from
symfd (bad names, bad values) end the program with exit status 2 and a
one-line reason, never a traceback.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from symfd import __version__
from symfd.errors import SymfdError


def cmd_frames(args: argparse.Namespace) -> int:
    """Print the standard frame tree, one transformation matrix and one angular velocity."""
    from symfd.frames import standard_frames
    from symfd.printing import expression_text as _expr

    tree = standard_frames()
    a, b = args.to_frame, args.from_frame
    expressed = args.expressed_in or a
    matrix = tree.transform(a, b)
    omega = tree.angular_velocity(a, b, expressed_in=expressed)
    print("Standard reference frames (passive rotations; 3-2-1 Euler angles; NED; "
          "body x fwd, y right, z down; SI, rad)")
    print(tree.describe())
    print()
    print("Coordinates:")
    for c in tree.coordinates:
        print(f"  {c.name:8s} [{c.unit}]  {c.description}")
    print()
    print(f"T_{a}{b}: components in {b} -> components in {a}")
    for i in range(3):
        for j in range(3):
            print(f"  T[{i + 1},{j + 1}] = {_expr(matrix[i, j])}")
    print()
    print(f"Omega_{a}{b}: angular velocity of {a} relative to {b}, in {expressed} "
          "components [rad/s]")
    for i, axis in enumerate("xyz"):
        print(f"  {axis}: {_expr(omega[i])}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``symfd`` command."""
    parser = argparse.ArgumentParser(prog="symfd", description=__doc__.splitlines()[0])
    parser.add_argument("--version", action="version", version=f"symfd {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)

    frames = sub.add_parser("frames", help="print the frame tree and a symbolic transform",
                            description=cmd_frames.__doc__)
    frames.add_argument("--from", dest="from_frame", default="E",
                        help="frame whose components are transformed (default: E)")
    frames.add_argument("--to", dest="to_frame", default="b",
                        help="frame the components are transformed into (default: b)")
    frames.add_argument("--in", dest="expressed_in", default=None,
                        help="frame in which the angular velocity is expressed (default: --to)")
    frames.set_defaults(func=cmd_frames)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except SymfdError as err:
        print(f"symfd {args.command}: error: {err}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
