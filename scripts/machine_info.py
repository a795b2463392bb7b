#!/usr/bin/env python3
"""Print what the reproduction scripts record about this machine, as JSON (or only the
name under results/ that its sweeps use, with --name).

Usage: machine_info.py [--build build] [--machine NAME] [--name]"""
import argparse
import json
import sys

from sbvhlib import machine


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", default="build")
    ap.add_argument("--machine", help="name to use instead of the CPU-model slug")
    ap.add_argument("--name", action="store_true", help="print only the machine name")
    args = ap.parse_args()
    if args.name:
        print(machine.machine_name(args.machine))
        return 0
    print(json.dumps(machine.collect(args.build, ["gcc", "clang"], args.machine), indent=1, sort_keys=True))
    return 0


if __name__ == "__main__":
    sys.exit(main())
