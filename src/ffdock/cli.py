"""The ``ffdock`` command line."""

from __future__ import annotations

import argparse
import sys


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="ffdock", description=__doc__)
    sub = parser.add_subparsers(dest="command")
    sub.add_parser("model", help="print the robot's model summary")
    args = parser.parse_args(argv)
    if args.command == "model":
        from .dynamics import load_robot

        print(load_robot().summary())
        return 0
    parser.print_help()
    return 0


if __name__ == "__main__":
    sys.exit(main())
