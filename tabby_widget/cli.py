"""Command line: build saved designs headlessly.

tabby-widget build design.tabby.json -o out.3mf
tabby-widget code design.tabby.json          # the Python that replays it
tabby-widget samples                         # built-in meshes
tabby-widget sample cylinder_grip -o grip.stl
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

from .errors import TabbyError


def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="tabby-widget", description=__doc__.split("\n")[1].strip())
    sub = ap.add_subparsers(dest="command", required=True)
    b = sub.add_parser("build", help="replay a saved design and export the textured solid")
    b.add_argument("design", type=Path, help="a .tabby.json file saved by Design.save")
    b.add_argument("-o", "--output", type=Path, required=True, help="out.stl | out.3mf | out.obj")
    c = sub.add_parser("code", help="print Python that replays a saved design")
    c.add_argument("design", type=Path)
    sub.add_parser("samples", help="list the built-in sample meshes")
    s = sub.add_parser("sample", help="export a built-in sample mesh")
    s.add_argument("name")
    s.add_argument("-o", "--output", type=Path, required=True)
    return ap


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point; returns the exit status (2 for a designer-facing error)."""
    args = _parser().parse_args(argv)
    try:
        if args.command == "build":
            from .design import Design

            design = Design.load(args.design)
            out = design.export(args.output)
            solid = design.build()
            print(
                f"wrote {out} ({len(design.placements)} elements, "
                f"{design.texture_settings.kind}, volume {solid.volume:.1f} mm^3, watertight)"
            )
        elif args.command == "code":
            from .design import Design

            sys.stdout.write(Design.load(args.design).to_code())
        elif args.command == "samples":
            from . import samples

            print("\n".join(samples.names()))
        elif args.command == "sample":
            from . import samples
            from .io import write_solid

            if args.name not in samples.names():
                raise TabbyError(
                    f"unknown sample {args.name!r}; known: {', '.join(samples.names())}"
                )
            print(f"wrote {write_solid(samples.get(args.name), args.output)}")
    except TabbyError as exc:
        print(f"tabby-widget: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
