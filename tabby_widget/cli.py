"""Command line: build saved designs headlessly.

tabby-widget build design.tabby.json -o out.3mf
tabby-widget code design.tabby.json          # the Python that replays it
tabby-widget samples                         # built-in meshes
tabby-widget sample cylinder_grip -o grip.stl
tabby-widget check scan.ply --decimate 500000 -o scan-small.stl
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Sequence
from importlib import metadata
from pathlib import Path
from typing import TextIO

from . import progress as reports
from .errors import TabbyError

DESCRIPTION = """\
Build 3D-printable surface textures designed with tabby_widget: replay a saved
design (.tabby.json) and export the textured solid, print the Python that replays
it, or export a built-in sample part to design on."""

EPILOG = """examples:
  tabby-widget build grip.tabby.json -o grip.3mf    replay a design, write a watertight 3MF
  tabby-widget code grip.tabby.json > grip.py       the Python that rebuilds it step by step
  tabby-widget samples                              list the built-in parts
  tabby-widget sample cylinder_grip -o grip.stl     export one to open elsewhere
  tabby-widget check scan.ply                       will this part load? what is repaired?
  tabby-widget check scan.ply --decimate 500000 -o scan-small.stl
                                                    simplify a part over the face limit

exit status: 0 done, 2 the input was refused (the message says why), 1 an internal error.
"""


def version() -> str:
    """The installed package's version (one source of truth: its metadata)."""
    try:
        return metadata.version("tabby-widget")
    except metadata.PackageNotFoundError:  # run from a source tree that is not installed
        return "unknown (not installed)"


def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog="tabby-widget",
        description=DESCRIPTION,
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    ap.add_argument(
        "--version", action="version", version=f"%(prog)s {version()}", help="print the version"
    )
    ap.add_argument(
        "-q",
        "--quiet",
        action="store_true",
        help="no progress lines or bars on stderr (errors still)",
    )
    sub = ap.add_subparsers(dest="command", required=True, metavar="COMMAND")
    b = sub.add_parser(
        "build",
        help="replay a saved design and export the textured solid",
        description="Replay a saved design and export the textured solid, checked watertight.",
    )
    b.add_argument("design", type=Path, help="a .tabby.json file saved by Design.save")
    b.add_argument(
        "-o",
        "--output",
        type=Path,
        required=True,
        help="the solid to write; the format follows the suffix: .stl, .3mf or .obj",
    )
    c = sub.add_parser(
        "code",
        help="print Python that replays a saved design",
        description="Print Python source that rebuilds a saved design step by step.",
    )
    c.add_argument("design", type=Path, help="a .tabby.json file saved by Design.save")
    sub.add_parser(
        "samples", help="list the built-in sample meshes", description="List the sample names."
    )
    s = sub.add_parser(
        "sample", help="export a built-in sample mesh", description="Export a sample part."
    )
    s.add_argument("name", help="one of the names `tabby-widget samples` lists")
    s.add_argument(
        "-o", "--output", type=Path, required=True, help="the mesh to write (.stl, .3mf or .obj)"
    )
    k = sub.add_parser(
        "check",
        help="load a mesh file as a surface and say what was repaired or simplified",
        description=(
            "Load a mesh file as tabby_widget would (checked, repaired, simplified on request) "
            "and print its size and the report; optionally write the surface."
        ),
    )
    k.add_argument("mesh", type=Path, help="a mesh file: .stl, .obj, .ply, .off, .glb, .gltf, .3mf")
    k.add_argument(
        "--decimate",
        type=int,
        metavar="N",
        help=(
            "simplify a part of more than N triangles to at most N (needed for a file over "
            "the face limit; as Surface.load(path, decimate=N))"
        ),
    )
    k.add_argument(
        "-o",
        "--output",
        type=Path,
        help="also write the loaded surface (.stl, .3mf or .obj)",
    )
    return ap


class _Progress:
    """One line per stage on stderr, with the time the previous stage took.

    Within a stage, a build or export that runs over a second also draws a bar
    (:mod:`tabby_widget.progress`); ``--quiet`` silences both.
    """

    def __init__(self, stream: TextIO | None) -> None:
        self.stream = stream
        self.t0 = time.perf_counter()

    def __call__(self, message: str) -> None:
        if self.stream is not None:
            print(f"[{time.perf_counter() - self.t0:6.1f} s] {message}", file=self.stream)
            self.stream.flush()


def _build(args: argparse.Namespace, progress: _Progress) -> None:
    from .design import Design

    progress(f"reading {args.design}")
    design = Design.load(args.design)
    n = len(design.placements)
    progress(f"replayed {len(design.log)} operations: {n} elements, {design.texture_settings.kind}")
    progress(f"building the solid ({n} elements on {len(design.surface.faces):,} faces)")
    solid = design.build()
    progress(f"writing {args.output} (and reading it back to check it)")
    out = design.export(args.output)
    print(
        f"wrote {out} ({n} elements, {design.texture_settings.kind}, "
        f"volume {solid.volume:.1f} mm^3, watertight)"
    )


def _check(args: argparse.Namespace, progress: _Progress) -> None:
    from .io import write_solid
    from .surface import Surface

    progress(f"reading {args.mesh}")
    surface = Surface.load(args.mesh, decimate=args.decimate)
    print(
        f"{surface.name}: {len(surface.faces):,} triangles, {len(surface.vertices):,} vertices, "
        f"{surface.extent[0]:.1f} x {surface.extent[1]:.1f} x {surface.extent[2]:.1f} mm, "
        f"volume {surface.mesh.volume:.1f} mm^3"
    )
    for line in surface.report:
        print(f"  {line}")
    if args.output is not None:
        print(f"wrote {write_solid(surface.mesh, args.output)}")


def _silent(stage: str, done: int, total: int) -> None:
    """A progress receiver that shows nothing (``--quiet``)."""


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point; returns the exit status (2 for input it refused, 1 for an internal error)."""
    args = _parser().parse_args(argv)
    progress = _Progress(None if args.quiet else sys.stderr)
    try:
        if args.command == "build":
            with reports.report(_silent if args.quiet else None):
                _build(args, progress)
        elif args.command == "check":
            with reports.report(_silent if args.quiet else None):
                _check(args, progress)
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
    except KeyboardInterrupt:
        print("tabby-widget: interrupted", file=sys.stderr)
        return 130
    except Exception as exc:  # a bug: one line, not a traceback, and a distinct status
        print(
            f"tabby-widget: internal error ({type(exc).__name__}: {exc}); please report it",
            file=sys.stderr,
        )
        return 1
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
