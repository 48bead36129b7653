"""Write the teaching notebooks 02 to 07 under notebooks/ (outputs cleared).

Run from the repository root: ``python scripts/make_notebooks.py``. The same source always
gives the same files; tests/test_notebooks.py executes them.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import nbformat
from nbformat.v4 import new_code_cell, new_markdown_cell, new_notebook

NOTEBOOKS = Path(__file__).resolve().parent.parent / "notebooks"

SHOW = """def show(mesh, view=(25.0, -60.0), size=(640, 400)):
    \"\"\"Display a still picture of a mesh (it stays in the saved notebook).\"\"\"
    display(Image(tw.render_png(mesh, size=size, view=view)))"""


def md(text: str) -> nbformat.NotebookNode:
    return new_markdown_cell(text.strip("\n"))


def code(text: str) -> nbformat.NotebookNode:
    return new_code_cell(text.strip("\n"))


# ---------------------------------------------------------------------------- 02
BIKE_GRIP = [
    md("""
# A bike grip: a seamless wrap and a rotation progression

A grip is a tube: a pattern that runs *around* it must close on itself with no seam where
the last element meets the first. Here we texture the `cylinder_grip` sample (30 mm
across, 60 mm long) with two rows around it:

1. a row of round bumps: demonstrate two, the toolkit closes the loop evenly;
2. a row of arrow-shaped bumps, each turned a little further than the one before: demonstrate
   three, the toolkit infers the turn per step and carries it all the way round.

Runs in a few seconds.
"""),
    code("""
import numpy as np
from IPython.display import Image, display

import tabby_widget as tw
"""),
    code(SHOW),
    md("""
## 1. The part

The grip stands on the z axis; its outer radius is 15 mm. On its side, the surface frame's
x direction runs around the circumference and y runs along the axis, so "to the right" is
"around".
"""),
    code("""
radius = 15.0
design = tw.Design(tw.samples.cylinder_grip(radius=radius))
surface = design.surface
print(f"grip: {len(surface.faces)} faces, circumference {2 * np.pi * radius:.2f} mm")
"""),
    md("""
## 2. A seamless wrap

Place a bump 10 mm above the middle and paste a copy 4 mm to its right (along the surface).
Two elements suggest a row; since the part is a surface of revolution, the row follows the
circumference and *closes*: the toolkit snaps the spacing to the circumference divided by a
whole number of elements, so there is no seam.
"""),
    code("""
dot = tw.Element.circle(radius=1.2)
first = design.place(dot, at=(radius, 0.0, 10.0))
x, y, _ = surface.tangent_frame(first.at)
(right,) = surface.exp_map(first.at, x, y, np.array([[4.0, 0.0]]))[0]
design.paste(at=right)
for s in design.suggestions:
    print("suggested:", s.label)
design.accept()
wrap = design.pattern
print(f"accepted: {wrap.label()}")
"""),
    md("""
Check the seam: sort the elements by their angle around the axis and measure the gaps along
the circumference. The gap between the last and the first must equal the spacing between
the others (within 1%).
"""),
    code("""
def gaps_around(placements):
    \"\"\"Arc-length gaps between neighbours around the z axis, the closing gap last.\"\"\"
    pts = np.array([p.point for p in placements])
    order = np.argsort(np.arctan2(pts[:, 1], pts[:, 0]))
    angle = np.arctan2(pts[order, 1], pts[order, 0])
    return np.diff(np.r_[angle, angle[0] + 2 * np.pi]) * radius, order


gaps, _ = gaps_around(wrap.placements)
spacing, seam = np.median(gaps[:-1]), gaps[-1]
print(f"{len(gaps)} elements around, spacing {spacing:.3f} mm (demonstrated 4.0 mm)")
print(f"seam gap {seam:.3f} mm: {abs(seam - spacing) / spacing:.2%} off the spacing")
assert len(gaps) == round(2 * np.pi * radius / 4.0)
assert abs(seam - spacing) <= 0.01 * spacing
assert np.all(np.abs(gaps - spacing) <= 0.01 * spacing)
print("the loop has no seam")
"""),
    md("""
## 3. A rotation progression

Now an arrow, 10 mm below the middle. Place it, then paste two copies 4 mm apart, each
turned 15° further (`rotation=` in degrees, counter-clockwise seen from outside). From the
three, the toolkit infers a row that *turns* by the demonstrated step. With 24 elements
around and 15° per step, the arrows make exactly one full turn (24 x 15° = 360°), so the
progression closes too.
"""),
    code("""
arrow = tw.Element.from_points([(-1.4, -1.2), (0.0, 1.6), (1.4, -1.2), (0.0, -0.3)], name="arrow")
start = design.place(arrow, at=(radius, 0.0, -10.0))
x, y, _ = surface.tangent_frame(start.at)
steps = surface.exp_map(start.at, x, y, np.array([[4.0, 0.0], [8.0, 0.0]]))[0]
design.paste(at=steps[0], rotation=15.0)
design.paste(at=steps[1], rotation=30.0)
print("suggested:", design.suggestion.label)
design.accept()
turning = design.pattern
step = turning.pattern.rotation_step
print(f"accepted: {turning.label()}")
print(f"rotation step: {step:.1f}° per element")
assert abs(step - 15.0) < 1e-6
"""),
    md("""
Every element is turned 15° more than its neighbour, all the way round and across the seam.
"""),
    code("""
gaps, order = gaps_around(turning.placements)
turns = np.array([p.rotation for p in turning.placements])[order]
steps_around = np.mod(np.diff(np.r_[turns, turns[0]]), 360.0)
worst = np.max(np.abs(steps_around - 15.0))
print(f"{len(turns)} arrows; turn between neighbours 15° within {worst:.3f}°")
assert worst < 0.01  # angles are kept in each face's own frame: a few thousandths of a degree
assert abs(gaps[-1] - np.median(gaps[:-1])) <= 0.01 * np.median(gaps[:-1])
"""),
    md("""
## 4. Bumps, and the result

Raise every footprint 0.6 mm. The solid must be watertight; each bump adds about its
footprint area x 0.6 mm (a little more or less on the curved side).
"""),
    code("""
design.texture(kind="bump", height=0.6)
solid = design.build()
added = solid.volume - surface.mesh.volume
expected = sum(p.element.area * p.scale**2 for p in design.placements) * 0.6
print(f"{len(design.placements)} bumps, watertight: {solid.is_watertight}")
print(f"added volume {added:.1f} mm³ (footprints x height: {expected:.1f} mm³)")
assert solid.is_watertight and solid.is_volume
assert len(design.placements) == 48
assert abs(added - expected) <= 0.05 * expected
show(solid, view=(10.0, -30.0))
"""),
    md("""
The live view (drag to orbit; it needs a browser, so a static copy of this notebook shows
only the picture above):
"""),
    code("""
tw.TabbyWidget(design)
"""),
]

# ---------------------------------------------------------------------------- 03
LAMPSHADE = [
    md("""
# A lampshade: holes that let light through, and hollow spots that glow

The `lampshade` sample is a thin conical shell (1.6 mm wall), open at both ends. Two
designs on it:

1. **cut-through holes** (`kind="hole"`): each hole goes through the wall, so light shines
   out of it. Topologically each hole adds a handle: the solid's Euler number drops by 2
   per hole.
2. **hollow spots** (`kind="hollow"`): a closed cavity under each element, a thin skin below
   the outer surface. Nothing shows from outside, but with a lamp inside the thin skin
   glows. Each cavity is a separate closed shell inside the body.

Runs in about ten seconds.
"""),
    code("""
import numpy as np
import trimesh
from IPython.display import Image, display

import tabby_widget as tw
"""),
    code(SHOW),
    code("""
shade = tw.Surface(tw.samples.lampshade())
print(f"lampshade: {len(shade.faces)} faces, Euler number {shade.mesh.euler_number}")
middle = (32.5, 0.0, 0.0)  # on the outer wall, half way up (radius 40 at the bottom, 25 at the top)
"""),
    md("""
## 1. Cut-through holes

Place a 4 mm hole half way up and paste a copy 9 mm to its right: the toolkit suggests a
row around the shade and closes it. `depth` is the thickest wall the hole may cut through
(a hole that would not get through is refused, not silently shallow).
"""),
    code("""
holes = tw.Design(shade)
first = holes.place(tw.Element.circle(radius=2.0), at=middle)
x, y, _ = shade.tangent_frame(first.at)
(right,) = shade.exp_map(first.at, x, y, np.array([[9.0, 0.0]]))[0]
holes.paste(at=right)
print("suggested:", holes.suggestion.label)
holes.accept()
holes.texture(kind="hole", depth=2.5)
cut = holes.build()
n = len(holes.placements)
print(f"{n} holes, watertight: {cut.is_watertight}")
print(f"Euler number {shade.mesh.euler_number} -> {cut.euler_number} (2 per hole: {-2 * n})")
assert cut.is_watertight and cut.is_volume
assert cut.euler_number == shade.mesh.euler_number - 2 * n
show(cut, view=(15.0, -60.0))
"""),
    md("""
## 2. Hollow glowing spots

A grid of 5 mm spots: place one, paste one to the right and one below, accept the grid.
`hollow` keeps a skin `thickness` thick under the outer surface and makes the cavity
`depth` tall (here 0.4 + 0.6 mm of the 1.6 mm wall, leaving 0.6 mm inside).
"""),
    code("""
spots = tw.Design(shade)
first = spots.place(tw.Element.circle(radius=2.5), at=middle)
x, y, _ = shade.tangent_frame(first.at)
right, below = shade.exp_map(first.at, x, y, np.array([[8.0, 0.0], [0.0, -8.0]]))[0]
spots.paste(at=right)
spots.paste(at=below)
print("suggested:", spots.suggestion.label)
spots.accept()
spots.texture(kind="hollow", thickness=0.4, depth=0.6)
glow = spots.build()
n = len(spots.placements)
print(f"{n} spots, watertight: {glow.is_watertight}")
"""),
    md("""
Every cavity is a closed shell of its own, inside the body (its volume counts negative:
its faces point into the hole). So the solid has 1 + n shells, n of them cavities, and the
material removed is about the spots' area x the cavity depth.
"""),
    code("""
shells = glow.split(only_watertight=False)
cavities = [s for s in shells if s.volume < 0]
removed = shade.mesh.volume - glow.volume
expected = sum(p.element.area for p in spots.placements) * 0.6
print(f"bodies: {glow.body_count}, closed cavities: {len(cavities)} (one under every spot)")
print(f"removed {removed:.1f} mm³ (spots x depth: {expected:.1f} mm³)")
assert glow.is_watertight and glow.is_volume
assert glow.body_count == 1 + n and len(cavities) == n
assert abs(removed - expected) <= 0.05 * expected
"""),
    md("""
From outside the shade looks plain; the cavities alone (turned inside out to draw them)
show where it will glow:
"""),
    code("""
show(glow, view=(15.0, -60.0))
glowing = trimesh.util.concatenate([c.copy() for c in cavities])
glowing.invert()
show(glowing, view=(15.0, -60.0))
"""),
]

# ---------------------------------------------------------------------------- 04
PHONE_CASE = [
    md("""
# A phone case: a debossed logo and grip bumps, two textures in one design

One design can mix textures: each **layer** sets how *some* placements become geometry.
On the `phone_case` sample (a 70 x 140 x 9 mm rounded slab) we put

1. a **logo** from an SVG file on the flat back, **debossed** 0.6 mm into it,
2. a row of small round **grip bumps** along the half-round sides, raised 0.5 mm.

Bumps and a shallow deboss keep the part's topology (no handle is added or removed), so
the solid's Euler number stays that of the case. Runs in about ten seconds.
"""),
    code("""
from pathlib import Path

from IPython.display import Image, display

import tabby_widget as tw
"""),
    code(SHOW),
    code("""
case = tw.samples.phone_case()
design = tw.Design(case)
print(f"phone case: {len(case.faces)} faces, {case.volume:.0f} mm³, Euler number {case.euler_number}")
"""),
    md("""
## 1. A logo from an SVG file

A small mark drawn as SVG paths (a hexagonal ring with a square in the middle, turned by a
`transform`), written next to this notebook. `Element.from_svg` applies the transform,
fills the ring by its `fill-rule` and scales the drawing to 18 mm across. It goes on the
back (the flat face at z = 4.5 mm), above the middle.
"""),
    code("""
LOGO = \"\"\"<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 100 100">
  <g transform="translate(50 50) rotate(-15)">
    <path fill-rule="evenodd"
          d="M -40 -25 L 0 -45 L 40 -25 L 40 25 L 0 45 L -40 25 Z
             M -22 -12 L 0 -24 L 22 -12 L 22 12 L 0 24 L -22 12 Z"/>
    <path d="M -8 -8 H 8 V 8 H -8 Z"/>
  </g>
</svg>\"\"\"
Path("logo.svg").write_text(LOGO)
mark = tw.Element.from_svg("logo.svg", size=18)
logo = design.place(mark, at=(0.0, 20.0, 4.5))
print(f"logo: {mark.area:.1f} mm², {mark.size:.1f} mm across")
"""),
    md("""
## 2. Grip bumps along the sides

The long sides are half-rounds of radius 4.5 mm; their outermost line is at x = ±35 mm,
z = 0. Place a 2.4 mm bump there and paste two copies 5 mm further along: three in a row
suggest a row, and since the side runs all the way round the case, the row closes on
itself around it.
"""),
    code("""
bump = tw.Element.circle(radius=1.2)
design.place(bump, at=(35.0, -30.0, 0.0))
design.paste(at=(35.0, -25.0, 0.0))
design.paste(at=(35.0, -20.0, 0.0))
print("suggested:", design.suggestion.label)
design.accept()
bumps = design.patterns[0].placements
print(f"accepted: {design.patterns[0].label()}")
"""),
    md("""
## 3. Two textures, one per layer

`texture(kind, target=...)` sets a layer: here the logo (by its id) is debossed and the
accepted pattern gets bumps (a pattern target also covers what the pattern holds after it
is updated). `texture_of` tells which texture each placement is built with.
"""),
    code("""
design.texture("deboss", depth=0.6, target=[logo.id])
design.texture("bump", height=0.5, target=design.patterns[0])
kinds = [design.texture_of(p).kind for p in design.placements]
assert design.texture_of(logo).kind == "deboss"
assert all(design.texture_of(p).kind == "bump" for p in bumps)
print(f"{len(bumps)} grip bumps and {kinds.count('deboss')} debossed logo")
"""),
    md("""
## 4. Build and check

The logo removes its area x 0.6 mm from the flat back. A bump adds its area x 0.5 mm, a
little more on the convex side: the shell between the side (radius R = 4.5 mm) and its
offset by h holds A h (1 + h / 2R) over a footprint of area A.
"""),
    code("""
solid = design.build()
R, h, d = 4.5, 0.5, 0.6
added = sum(p.element.area for p in bumps) * h
removed = mark.area * d
expected = case.volume + added * (1 + h / (2 * R)) - removed
change, predicted = solid.volume - case.volume, expected - case.volume
print(f"watertight: {solid.is_watertight}, Euler number {case.euler_number} -> {solid.euler_number}")
print(f"volume {solid.volume:.1f} mm³ (case + bumps - logo: {expected:.1f} mm³)")
print(f"change {change:+.1f} mm³ (predicted {predicted:+.1f} mm³)")
assert solid.is_watertight and solid.is_volume
assert solid.euler_number == case.euler_number
assert abs(solid.volume - expected) <= 0.05 * expected
assert abs(change - predicted) <= 0.05 * abs(predicted)
"""),
    code("""
out = Path("out")
out.mkdir(exist_ok=True)
path = design.export(out / "phone_case.3mf")
print(f"wrote {path.as_posix()} ({path.stat().st_size / 1024:.0f} KiB)")
"""),
    md("""
The back with the debossed logo and the bumps all round its edge, then one corner, cut off
with two capped planes (trimesh's `slice_plane`) to see the bumps up close:
"""),
    code("""
show(solid, view=(70.0, -90.0))
corner = solid.slice_plane((10.0, 0.0, 0.0), (1.0, 0.0, 0.0), cap=True)
corner = corner.slice_plane((0.0, 40.0, 0.0), (0.0, 1.0, 0.0), cap=True)
show(corner, view=(30.0, -20.0))
"""),
]

# ---------------------------------------------------------------------------- 05
STUDY = [
    md("""
# The paper's study tasks: a 3x3 grid on six parts

In the Tabby user study, participants made a 3x3 grid of elements on parts of growing
difficulty. Here the same task runs on the built-in samples, each the same way a designer
would do it:

1. **place** one element, **paste** a copy one spacing to the right and one below it,
2. **accept** the suggested grid (it fills the whole region),
3. keep a **3x3**: `pattern.update(count=3, count_v=3)` (3 along each direction, from the
   first element),
4. **build** bumps.

Each step's machine time is measured (`time.perf_counter`) and tabulated, and for each part
the spacing between neighbours is checked against the demonstrated 4 mm (within 5%).
Runs in about half a minute.
"""),
    code("""
import time

import numpy as np
from IPython.display import Image, display
from scipy.spatial import cKDTree

import tabby_widget as tw
"""),
    code(SHOW),
    md("""
The parts, with where the first element goes (snapped to the nearest surface point) and
which way the column goes: below the first element, except on the chess-piece-like head,
whose ball narrows into the neck below, so there the column goes up (the "paste below"
step pastes above). The chess-piece-like head and the animal-like body are free-form
samples; they are used when this version of the toolkit has them.
"""),
    code("""
SPACING = 4.0  # mm, the demonstrated step
ELEMENT = tw.Element.circle(radius=1.2)
PARTS = {  # where the first element goes, and whether the column goes down (-1) or up (+1)
    "plate": ((0.0, 0.0, 1.5), -1),  # the top face
    "cylinder_grip": ((15.0, 0.0, 0.0), -1),  # the side of the tube
    "sphere": ((20.0, 0.0, 0.0), -1),  # the equator
    "cone": ((10.0, 0.0, 0.0), -1),  # half way up the side
    "chess_head": ((9.5, 0.0, 10.0), +1),  # the lower half of the ball (below it: the neck)
    "animal": ((0.0, -30.0, 0.0), -1),  # the flank
}
PARTS = {name: task for name, task in PARTS.items() if name in tw.samples.names()}
print("parts:", ", ".join(PARTS))
"""),
    md("""
One function does the task on one part and times each step.
"""),
    code("""
def grid_task(name, at, column):
    times = {}

    def step(label, fn, *args, **kw):
        t0 = time.perf_counter()
        out = fn(*args, **kw)
        times[label] = time.perf_counter() - t0
        return out

    surface = step("load", tw.Surface, tw.samples.get(name))
    design = tw.Design(surface)
    first = step("place", design.place, ELEMENT, at=at)
    x, y, _ = surface.tangent_frame(first.at)
    steps = np.array([[SPACING, 0.0], [0.0, column * SPACING]])
    right, below = surface.exp_map(first.at, x, y, steps)[0]
    step("paste right", design.paste, at=right)
    step("paste below", design.paste, at=below)
    suggested = step("suggest", lambda: design.suggestion)
    step("accept", design.accept)
    step("3x3", design.pattern.update, count=3, count_v=3)
    design.texture(kind="bump", height=0.6)
    solid = step("build", design.build)
    return design, solid, suggested.label, times


results = {name: grid_task(name, *task) for name, task in PARTS.items()}
"""),
    md("""
Machine time of each step, milliseconds (`load` includes building the surface's
operators; `place` includes finding the region the first element fell on, done once per
part):
"""),
    code("""
steps = list(next(iter(results.values()))[3])
header = f"{'part':<14}{'faces':>7}" + "".join(f"{s:>12}" for s in steps) + f"{'total':>9}"
print(header)
for name, (design, _, _, times) in results.items():
    cells = "".join(f"{1000 * times[s]:>12.1f}" for s in steps)
    total = 1000 * sum(times.values())
    print(f"{name:<14}{len(design.surface.faces):>7}{cells}{total:>9.0f}")
"""),
    md("""
The outcome on each part: what the toolkit suggested from the demonstration, the 3x3 that
was kept, and the spacings between neighbours (straight-line distances between centres of
elements next to each other along a row or a column; on curved parts a chord is a little
shorter than the step along the surface).
"""),
    code("""
for name, (design, solid, label, _) in results.items():
    pts = np.array([p.point for p in design.placements])
    pairs = np.array(sorted(cKDTree(pts).query_pairs(1.25 * SPACING)))
    d = np.linalg.norm(pts[pairs[:, 0]] - pts[pairs[:, 1]], axis=1)
    worst = np.max(np.abs(d - SPACING)) / SPACING
    print(
        f"3x3 on {name}: {len(design.placements)} elements, {len(pairs)} neighbour pairs, "
        f"spacing {d.min():.2f}..{d.max():.2f} mm (worst {worst:.1%} off); "
        f"suggested {label}; watertight: {solid.is_watertight}"
    )
    assert len(design.placements) == 9, name
    assert len(pairs) == 12, name  # 3 rows and 3 columns of 2 gaps each
    assert worst <= 0.05, name
    assert solid.is_watertight and solid.is_volume, name
"""),
    md("""
The results, each seen from about the direction the first element faces (its surface
normal), turned 35° to one side so the bumps stand out:
"""),
    code("""
for name, (design, solid, _, _) in results.items():
    n = design.placements[0].normal
    elevation = float(np.clip(np.degrees(np.arcsin(n[2])), 20.0, 55.0))
    azimuth = float(np.degrees(np.arctan2(n[1], n[0]))) - 35.0
    print(name)
    show(solid, view=(elevation, azimuth), size=(480, 300))
"""),
]

# ---------------------------------------------------------------------------- 06
SKETCH = [
    md("""
# Sketch an element, and a tactile label

Elements need not come from presets. This notebook

1. draws a star on the **sketch pad** with 5-fold symmetry (one stroke, repeated by the pad)
   and debosses it into a plate;
2. makes a **text** label, `tw.Element.text("TABBY", height=6)`, and **braille-like dots**,
   `tw.Element.braille("tabby")`, and embosses both: a tactile name plate.

Runs in a few seconds.
"""),
    code("""
import shapely
from IPython.display import Image, display
from shapely import affinity

import tabby_widget as tw
"""),
    code(SHOW),
    md("""
## 1. A star on the sketch pad

`tw.SketchPad(symmetry=5)` repeats every shape five times about the pad's centre. Drawing
with the mouse calls `add_stroke` with the pointer's path; a script calls it directly. One
stroke, a thin spike from the centre upwards, gives a five-pointed star. Coordinates are
millimetres on the pad (origin at its centre, y up); the stroke is smoothed and snapped to
the pad's 0.25 mm grid.
"""),
    code("""
pad = tw.SketchPad(size=20.0, symmetry=5)
star = pad.add_stroke([(-1.5, 0.0), (0.0, 8.0), (1.5, 0.0), (0.0, -1.0)])
print(f"sketched: {star.name}, {star.size:.2f} mm across, area {star.area:.2f} mm²")
print("repairs:", pad.report or "none")
"""),
    md("""
The result really is 5-fold symmetric: turned by 72° about the pad's centre it covers
itself (the area they do not share is zero up to rounding). `pad.geometry` is the drawing in
pad coordinates; `star` is the same shape centred on its bounding box.
"""),
    code("""
g = pad.geometry
turned = affinity.rotate(g, 72.0, origin=(0.0, 0.0))
mismatch = shapely.symmetric_difference(g, turned).area / g.area
print(f"5-fold symmetry: {mismatch:.1e} of the area differs after a 72° turn")
assert mismatch < 1e-6
"""),
    md("""
The live pad (draw with the mouse in a browser; here it shows nothing):
"""),
    code("""
pad
"""),
    md("""
Deboss the star 0.8 mm into the top of a plate. On a flat face the material removed is
exactly the star's area x the depth.
"""),
    code("""
plate = tw.Surface(tw.samples.plate())  # 60 x 40 x 3 mm, top face at z = 1.5
stamped = tw.Design(plate)
stamped.place(star, at=(0.0, 0.0, 1.5))
stamped.texture(kind="deboss", depth=0.8)
solid = stamped.build()
removed = plate.mesh.volume - solid.volume
print(f"debossed star: watertight: {solid.is_watertight}")
print(f"removed {removed:.2f} mm³ (area x depth: {star.area * 0.8:.2f} mm³)")
assert solid.is_watertight and solid.is_volume
assert abs(removed - star.area * 0.8) <= 0.05 * star.area * 0.8
show(solid, view=(55.0, -70.0))
"""),
    md("""
## 2. A tactile label: text and braille-like dots

`Element.text` draws the letters' filled outlines (DejaVu Sans from matplotlib by default;
`font=` takes another) at the given ink height in mm; letters with counters (A, B) keep
their holes. `Element.braille` makes one round dot per raised point of each cell
(uncontracted braille, 1.5 mm dots 2.5 mm apart, cells 6 mm apart by default).
"""),
    code("""
label = tw.Element.text("TABBY", height=6)
dots = tw.Element.braille("tabby")
lx0, ly0, lx1, ly1 = label.geometry.bounds
glyphs = len(label.geometry.geoms)
print(f"label: {lx1 - lx0:.1f} x {ly1 - ly0:.1f} mm, {glyphs} glyphs, area {label.area:.1f} mm²")
print(f"braille: {len(dots.geometry.geoms)} dots, area {dots.area:.1f} mm²")
assert abs((ly1 - ly0) - 6.0) < 1e-6
assert glyphs == 5
assert len(dots.geometry.geoms) == 4 + 1 + 2 + 2 + 5  # t a b b y
"""),
    md("""
Emboss both 0.6 mm on a plate: the label above, the dots below. Each bump adds its
footprint area x its height.
"""),
    code("""
tag = tw.Design(plate)
tag.place(label, at=(0.0, 6.0, 1.5))
tag.place(dots, at=(0.0, -8.0, 1.5))
tag.texture(kind="bump", height=0.6)
solid = tag.build()
added = solid.volume - plate.mesh.volume
expected = (label.area + dots.area) * 0.6
print(f"embossed label and dots: watertight: {solid.is_watertight}")
print(f"added {added:.2f} mm³ (footprints x height: {expected:.2f} mm³)")
assert solid.is_watertight and solid.is_volume
assert abs(added - expected) <= 0.05 * expected
show(solid, view=(55.0, -70.0))
"""),
]

# ---------------------------------------------------------------------------- 07
REPLAY = [
    md("""
# Replay, code export and a sweep

Every step of a design is logged. That log is what makes a design reproducible:

1. **save** a design to a `.tabby.json` file and **load** it again: the exported part is the
   same file, byte for byte;
2. **`to_code()`** prints the design as Python; running that code rebuilds the same part,
   byte for byte;
3. a **sweep** builds variants of the design (each a replay of the log with one change) and
   tabulates them; it runs on local worker processes here, and on a Dask cluster with
   `client=`.

Runs in about half a minute (most of it the sweep's worker processes starting).
"""),
    code("""
import itertools
from pathlib import Path

import numpy as np
from IPython.display import Image, display

import tabby_widget as tw

out = Path("out")
out.mkdir(exist_ok=True)
"""),
    code(SHOW),
    md("""
## 1. A small design

A grid of bumps on a small, coarse plate (40 x 30 mm, 2 mm triangles) so everything below
is quick.
"""),
    code("""
design = tw.Design(tw.samples.plate(width=40.0, depth=30.0, resolution=2.0))
first = design.place(tw.Element.circle(radius=1.5), at=(0.0, 0.0, 1.5))
x, y, _ = design.surface.tangent_frame(first.at)
right, below = design.surface.exp_map(first.at, x, y, np.array([[6.0, 0.0], [0.0, -6.0]]))[0]
design.paste(at=right)
design.paste(at=below)
design.accept()
design.texture(kind="bump", height=0.6)
print(f"{design.pattern.label()}: {len(design.placements)} bumps, {len(design.log)} logged steps")
show(design.build())
"""),
    md("""
## 2. Save, load, export: the same bytes

`save` writes the surface's recipe (a built-in sample is stored by name and parameters) and
the log; `load` replays it.
"""),
    code("""
design.save(out / "grid.tabby.json")
original = design.export(out / "original.3mf").read_bytes()
replayed = tw.Design.load(out / "grid.tabby.json").export(out / "replayed.3mf").read_bytes()
same = original == replayed
print(f"replay from file: byte-identical: {same} ({len(original)} bytes)")
assert same
"""),
    md("""
## 3. The design as code

`to_code()` is the log as Python, one line per step (this is what a notebook cell gets when
the app puts the replay into the next cell). Run it in a fresh namespace and export what it
built:
"""),
    code("""
source = design.to_code()
print(source)
"""),
    code("""
namespace = {}
exec(source, namespace)
from_code = namespace["design"].export(out / "from_code.3mf").read_bytes()
same = from_code == original
print(f"replay from code: byte-identical: {same}")
assert same
"""),
    md("""
## 4. A sweep

`tw.sweep` varies texture parameters (`kind`, `height`, `depth`, `thickness`) and the last
accepted pattern (`spacing`, `spacing_v`, `rotation`, `scale`, `element`), builds every
combination and returns a table: volume, element count, watertightness and the exported
file per variant. First the bump height against the spacing: 3 x 2 variants.
"""),
    code("""
table = tw.sweep(design, height=[0.3, 0.6, 0.9], spacing=[6.0, 8.0], out_dir=out / "sweep")
print(table)
for spacing in (6.0, 8.0):
    rows = [r for r in table if r["spacing"] == spacing]
    volumes = [r["volume"] for r in rows]
    assert all(r["watertight"] and r["error"] is None for r in rows)
    assert all(a < b for a, b in itertools.pairwise(volumes)), "bump volume grows with height"
print("bump volumes grow with height at both spacings")
"""),
    md("""
Then the kind of texture (each with its default size), with a thumbnail per variant: bumps
add material, a deboss removes some and holes through the 3 mm plate remove more.
"""),
    code("""
kinds = tw.sweep(design, kind=["bump", "deboss", "hole"], out_dir=out / "kinds", thumbnails=True)
display(kinds)
plain = design.surface.mesh.volume
volume = {r["kind"]: r["volume"] for r in kinds}
listed = ", ".join(f"{k} {v:.1f}" for k, v in volume.items())
print(f"volumes: plain {plain:.1f}, {listed} mm³")
assert volume["bump"] > plain > volume["deboss"] > volume["hole"]
assert all(Path(r["file"]).is_file() for r in kinds)
"""),
]

NOTEBOOK_CELLS = {
    "02_bike_grip.ipynb": BIKE_GRIP,
    "03_lampshade.ipynb": LAMPSHADE,
    "04_phone_case.ipynb": PHONE_CASE,
    "05_study_tasks.ipynb": STUDY,
    "06_sketch_and_text.ipynb": SKETCH,
    "07_replay_and_sweep.ipynb": REPLAY,
}


def main() -> None:
    for name, cells in NOTEBOOK_CELLS.items():
        nb = new_notebook(cells=cells)
        nb.metadata["kernelspec"] = {
            "display_name": "Python 3",
            "language": "python",
            "name": "python3",
        }
        nb.metadata["language_info"] = {"name": "python"}
        for i, cell in enumerate(nb.cells):
            cell["id"] = f"{name[:2]}-{i:02d}"  # stable ids: the same source, the same file
        nbformat.validate(nb)
        nbformat.write(nb, NOTEBOOKS / name)
        print("wrote", (NOTEBOOKS / name).relative_to(NOTEBOOKS.parent))
    # the code cells in the project's own style (ruff lints and format-checks notebooks too)
    paths = [str(NOTEBOOKS / name) for name in NOTEBOOK_CELLS]
    subprocess.run([sys.executable, "-m", "ruff", "format", "--quiet", *paths], check=True)


if __name__ == "__main__":
    main()
