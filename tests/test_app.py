"""The one-call app (no browser): sources, layout, element tools, replay into a cell, autosave.

Widget callbacks are called directly, as the comm would call them: the FileUpload observer
with what ipywidgets 8 gives (``{"name", "content"}`` per file), the button handlers, the
sketch pad's strokes.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import ipywidgets as ipw
import numpy as np
import pytest
import trimesh

import tabby_widget as tw
from tabby_widget import app as app_module
from tabby_widget.app import SUFFIX, AppError, TabbyApp
from tabby_widget.app import open as tw_open

#: A 10 x 4 rectangle with a 2 x 2 hole (even-odd), in SVG user units.
SVG = (
    b'<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 10 10">'
    b'<path fill-rule="evenodd" d="M0 0H10V4H0Z M4 1H6V3H4Z"/></svg>'
)


@pytest.fixture(autouse=True)
def in_tmp(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """Every test runs in its own working directory (where the autosave goes)."""
    monkeypatch.chdir(tmp_path)
    return tmp_path


@pytest.fixture(scope="module")
def plate_mesh() -> trimesh.Trimesh:
    return tw.samples.plate()


def top(design: tw.Design, x: float = 0.0, y: float = 0.0) -> tuple[float, float, float]:
    """A point on the plate's top face."""
    return (x, y, float(design.surface.vertices[:, 2].max()))


def three_ops(design: tw.Design) -> None:
    design.place(tw.Element.circle(radius=1.5), at=top(design, -10.0))
    design.place(tw.Element.star(points=5, outer=2.0, inner=1.0), at=top(design, 8.0, 4.0))
    design.texture(kind="deboss", depth=0.4)


def files_in(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir())


# ---------------------------------------------------------------------- sources
def test_open_a_sample_names_the_autosave_after_it(in_tmp: Path, plate_mesh) -> None:
    app = tw_open("plate")
    assert isinstance(app, TabbyApp) and isinstance(app, ipw.VBox)
    assert len(app.design.surface.faces) == len(plate_mesh.faces)
    assert app.design.surface.source.get("sample") == "plate"
    assert app.autosave_path == in_tmp / f"plate{SUFFIX}"
    assert app.design.log == [] and files_in(in_tmp) == []  # nothing written before a step


def test_open_a_mesh_file_trimesh_surface_and_design(in_tmp: Path, plate_mesh) -> None:
    path = in_tmp / "my part.stl"
    plate_mesh.export(path)
    from_file = tw_open(path)
    assert len(from_file.design.surface.faces) == len(plate_mesh.faces)
    assert from_file.autosave_path == in_tmp / f"my part{SUFFIX}"
    assert from_file.design.surface.source["path"] == str(path)

    mesh = plate_mesh.copy()
    mesh.metadata["name"] = "bracket"
    assert tw_open(mesh).autosave_path == in_tmp / f"bracket{SUFFIX}"
    surface = tw.Surface(plate_mesh, name="lid.obj")
    assert tw_open(surface).design.surface is surface
    design = tw.Design(surface)
    app = tw_open(design, autosave=False, height=300)
    assert app.design is design and app.view.height == 300 and app.autosave_path is None


def test_open_a_saved_design_resumes_it_and_keeps_saving_there(in_tmp: Path) -> None:
    design = tw.Design(tw.Surface(tw.samples.plate()))
    three_ops(design)
    saved = design.save(in_tmp / f"work{SUFFIX}")
    app = tw_open(str(saved))
    assert app.design.log == design.log
    assert app.autosave_path == saved.resolve()
    app.design.undo()
    assert tw.Design.load(saved).log == app.design.log  # the resumed app saved onto it


@pytest.mark.parametrize(
    ("source", "pattern"),
    [
        ("cylinder_grp", r"no sample is called 'cylinder_grp' \(did you mean 'cylinder_grip'\?\)"),
        ("nothing_here", r"no sample is called 'nothing_here'; no file .*nothing_here"),
        ("gone.stl", r"there is no mesh file 'gone\.stl'"),
        (f"gone{SUFFIX}", r"there is no saved design 'gone\.tabby\.json'"),
        (3, r"cannot open a int"),
    ],
)
def test_a_bad_source_says_what_was_tried_and_what_is_accepted(source: Any, pattern: str) -> None:
    with pytest.raises(AppError, match=pattern) as info:
        tw_open(source)
    assert isinstance(info.value, tw.TabbyError)
    assert "a sample name" in str(info.value) and SUFFIX in str(info.value)


def test_a_path_given_as_autosave_is_refused_not_ignored() -> None:
    with pytest.raises(TypeError, match=r"autosave must be True or False.*autosave_path="):
        tw_open("plate", autosave="mine.tabby.json")  # type: ignore[arg-type]
    with pytest.raises(TypeError, match=r"'heigth'; did you mean 'height'\?"):
        tw_open("plate", heigth=300)


def test_a_path_is_never_taken_for_a_sample() -> None:
    with pytest.raises(AppError) as info:
        tw_open(Path("plate"))
    assert "no sample" not in str(info.value) and "no file" in str(info.value)


def test_a_file_of_unknown_type_is_named(in_tmp: Path) -> None:
    (in_tmp / "notes.txt").write_text("hello")
    with pytest.raises(AppError, match=r"notes\.txt is a file of unknown type '\.txt'"):
        tw_open("notes.txt")
    (in_tmp / f"broken{SUFFIX}").write_text("{")
    with pytest.raises(tw.LogError, match="not JSON"):
        tw_open(f"broken{SUFFIX}")


# ---------------------------------------------------------------------- layout
def test_the_layout_holds_the_view_the_pad_and_the_upload() -> None:
    app = tw_open("plate")
    assert app.children[0] is app.view and app.view.layout.width == "100%"
    tabs = [c for c in app.children if isinstance(c, ipw.Tab)]
    assert len(tabs) == 1 and tabs[0].titles == ("Sketch", "SVG", "Text")
    sketch, svg, _text = tabs[0].children
    assert sketch is app.pad.widget
    uploads = [w for w in svg.children if isinstance(w, ipw.FileUpload)]
    assert len(uploads) == 1 and uploads[0].accept == ".svg" and not uploads[0].multiple
    buttons = [w.description for w in app.children[1].children]
    assert buttons == ["Code to cell", "Save"]


def test_without_ipycanvas_the_app_opens_and_says_so(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "ipycanvas", None)  # import ipycanvas -> ImportError
    app = tw_open("plate")
    tab = next(c for c in app.children if isinstance(c, ipw.Tab))
    assert isinstance(tab.children[0], ipw.HTML) and "needs ipycanvas" in tab.children[0].value
    app.pad.add_polygon([[0.0, 0.0], [4.0, 0.0], [0.0, 4.0]])  # still scriptable
    assert app.view.elements["sketch"] == app.pad.element


# ---------------------------------------------------------------------- elements
def test_an_uploaded_svg_joins_the_palette_under_its_file_stem() -> None:
    app = tw_open("plate")
    before = app.design.log
    app._svg_size.value = 12.0
    app._on_upload({"new": ({"name": "logo.svg", "content": memoryview(SVG)},)})
    el = app.view.elements["logo"]
    x0, y0, x1, y1 = el.geometry.bounds
    assert max(x1 - x0, y1 - y0) == pytest.approx(12.0, rel=1e-9)
    assert el.area == pytest.approx(12.0 * 4.8 - 2.4 * 2.4, rel=1e-6)  # the hole is cut
    assert "logo" in app.message and app.design.log == before
    assert app._uploader.value == ()  # cleared, so the same file can come again


@pytest.mark.parametrize(
    ("content", "why"),
    [
        (b"/etc/passwd", "does not start with '<'"),
        (b"\xff\xfe<svg", "not UTF-8"),
        (b'<svg xmlns="http://www.w3.org/2000/svg"><path d="M0 0L5 5" fill="none"/></svg>', ""),
        (b"<svg", ""),
    ],
)
def test_a_bad_svg_shows_a_message_and_changes_nothing(content: bytes, why: str) -> None:
    app = tw_open("plate")
    palette, log = app.view.elements, app.design.log
    assert app.upload({"name": "bad.svg", "content": content}) is None
    assert app.message.startswith("bad.svg") and why in app.message
    assert app.view.elements == palette and app.design.log == log


def test_the_sketch_is_one_palette_entry_that_follows_the_pad() -> None:
    app = tw_open("plate")
    app.pad.add_polygon([[0.0, 0.0], [4.0, 0.0], [0.0, 4.0]])
    first = app.view.elements["sketch"]
    app.pad.add_polygon([[-6.0, -6.0], [-2.0, -6.0], [-2.0, -2.0]])
    names = list(app.view.elements)
    assert names.count("sketch") == 1 and not any(n.startswith("sketch ") for n in names)
    assert app.view.elements["sketch"] == app.pad.element != first
    assert any(e["name"] == "sketch" for e in app.view.palette)


def test_a_text_label_joins_the_palette_and_an_empty_one_is_refused() -> None:
    app = tw_open("plate")
    name = app.add_label("AB", height=4.0)
    assert name == "AB"
    x0, y0, x1, y1 = app.view.elements["AB"].geometry.bounds
    assert y1 - y0 == pytest.approx(4.0, rel=1e-6) and x1 - x0 > 4.0
    palette = app.view.elements
    assert app.add_label("   ") is None and app.view.elements == palette
    assert app.message.startswith("label")


# ---------------------------------------------------------------------- replay
class FakeShell:
    def __init__(self) -> None:
        self.inputs: list[tuple[str, bool]] = []

    def set_next_input(self, text: str, replace: bool = False) -> None:
        self.inputs.append((text, replace))


def test_to_cell_puts_code_in_the_next_cell_that_rebuilds_identical_bytes(
    in_tmp: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    shell = FakeShell()
    monkeypatch.setattr(app_module, "_shell", lambda: shell)
    app = tw_open("plate", autosave=False)
    three_ops(app.design)
    code = app.to_cell()
    assert shell.inputs == [(code, False)] and "next cell" in app.message
    namespace: dict[str, Any] = {}
    exec(compile(code, "<cell>", "exec"), namespace)
    a = app.design.export(in_tmp / "app.3mf", check=False)
    b = namespace["design"].export(in_tmp / "cell.3mf", check=False)
    assert a.read_bytes() == b.read_bytes() and len(a.read_bytes()) > 1000


#: Runs a cell calling to_cell in an in-process IPython kernel; prints the reply and the code.
KERNEL_SCRIPT = """
import json
from ipykernel.inprocess.manager import InProcessKernelManager
manager = InProcessKernelManager()
manager.start_kernel()
client = manager.client()
client.start_channels()
client.execute(
    "import tabby_widget.app as A\\n"
    "app = A.open('plate', autosave=False)\\n"
    "app.design.place(A.Element.circle(radius=1.0), at=(0.0, 0.0, 1.5))\\n"
    "code = app.to_cell()"
)
reply = client.get_shell_msg(timeout=60)["content"]
print(json.dumps({"reply": reply, "code": manager.kernel.shell.user_ns.get("code")}))
client.stop_channels()
manager.shutdown_kernel()
"""


def test_to_cell_in_a_kernel_sends_the_code_with_the_cells_reply(in_tmp: Path) -> None:
    """A real IPython kernel (in a subprocess, so this process never has a shell)."""
    pytest.importorskip("ipykernel.inprocess.manager")
    out = subprocess.run(
        [sys.executable, "-c", KERNEL_SCRIPT], capture_output=True, text=True, timeout=120
    )
    assert out.returncode == 0, out.stderr[-2000:]
    result = json.loads(out.stdout.strip().splitlines()[-1])
    reply, code = result["reply"], result["code"]
    assert reply["status"] == "ok", reply
    assert reply["payload"] == [{"source": "set_next_input", "text": code, "replace": False}]
    assert "design.place(tw.Element.circle(radius=1.0" in code


def test_the_code_button_shows_the_code_instead_of_a_deferred_cell(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    shell = FakeShell()
    monkeypatch.setattr(app_module, "_shell", lambda: shell)
    app = tw_open("plate", autosave=False)
    app.design.place(tw.Element.circle(radius=1.0), at=top(app.design))
    assert app._code.layout.display == "none"
    code = app._code_button()
    assert shell.inputs == []  # set_next_input from a comm would land on a later cell
    assert app._code.value == code == app.design.to_code() and app._code.layout.display is None
    assert "copy" in app.message


# ---------------------------------------------------------------------- autosave
def test_autosave_writes_after_each_step_atomically_and_resumes(in_tmp: Path) -> None:
    app = tw_open("plate")
    path = app.autosave_path
    assert path is not None
    design = app.design
    steps = [
        lambda: design.place(tw.Element.circle(radius=1.5), at=top(design, -10.0)),
        lambda: design.paste(at=top(design, 10.0)),
        lambda: design.texture(kind="bump", height=0.5),
        design.undo,
    ]
    for n, step in enumerate(steps, start=1):
        step()
        assert len(design.log) == n
        assert tw.Design.load(path).log == design.log  # written after this very step
        assert files_in(in_tmp) == [path.name]  # no temporary file left
    # the document Design.save writes, only compact
    saved = design.save(in_tmp / "sub.tabby.json")
    assert json.loads(path.read_text()) == json.loads(saved.read_text())
    saved.unlink()
    resumed = tw_open(path)
    assert resumed.design.log == design.log
    assert [p.to_dict() for p in resumed.design.placements] == [
        p.to_dict() for p in design.placements
    ]
    assert np.array_equal(
        [p.point for p in resumed.design.placements], [p.point for p in design.placements]
    )


def test_an_earlier_autosave_is_never_overwritten(in_tmp: Path) -> None:
    first = tw_open("plate")
    first.design.place(tw.Element.circle(radius=1.0), at=top(first.design))
    earlier = (in_tmp / f"plate{SUFFIX}").read_bytes()
    second = tw_open("plate")  # the same cell run again after a crash
    assert second.autosave_path == in_tmp / f"plate 2{SUFFIX}"
    assert "holds an earlier design" in second.message
    second.design.place(tw.Element.circle(radius=2.0), at=top(second.design, 5.0))
    assert (in_tmp / f"plate{SUFFIX}").read_bytes() == earlier
    assert len(tw.Design.load(in_tmp / f"plate 2{SUFFIX}").log) == 1


def test_a_failed_autosave_keeps_the_step_says_so_and_retries(
    in_tmp: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    folder = in_tmp / "read-only"
    folder.mkdir()
    app = tw_open("plate", autosave_path=folder / f"d{SUFFIX}")
    write_text = Path.write_text

    def read_only(self: Path, *args: Any, **kwargs: Any) -> int:
        if self.parent == folder.resolve():
            raise PermissionError(13, "Permission denied", str(self))
        return write_text(self, *args, **kwargs)

    monkeypatch.setattr(Path, "write_text", read_only)
    p = app.design.place(tw.Element.circle(radius=1.0), at=top(app.design))  # does not raise
    assert [q.id for q in app.design.placements] == [p.id]
    assert app.message.startswith("autosave failed") and "Permission denied" in app.message
    assert files_in(folder) == []
    monkeypatch.setattr(Path, "write_text", write_text)  # the folder is writable again
    app.design.texture(kind="deboss", depth=0.3)
    assert tw.Design.load(folder / f"d{SUFFIX}").log == app.design.log
    assert "again" in app.message


def test_autosave_into_a_missing_folder_fails_softly(in_tmp: Path) -> None:
    app = tw_open("plate", autosave_path=in_tmp / "later" / f"d{SUFFIX}")
    app.design.place(tw.Element.circle(radius=1.0), at=top(app.design))
    assert len(app.design.placements) == 1
    assert app.message.startswith("autosave failed") and "No such file or directory" in app.message
    (in_tmp / "later").mkdir()
    app.design.undo()
    assert tw.Design.load(in_tmp / "later" / f"d{SUFFIX}").log == app.design.log


def test_autosave_off_writes_nothing_and_save_writes_on_demand(in_tmp: Path) -> None:
    app = tw_open("plate", autosave=False)
    app.design.place(tw.Element.circle(radius=1.0), at=top(app.design))
    assert files_in(in_tmp) == []
    app._save_button()
    assert files_in(in_tmp) == [f"plate{SUFFIX}"] and "saved to" in app.message
    assert os.path.getsize(in_tmp / f"plate{SUFFIX}") > 0


def test_a_closed_app_stops_autosaving(in_tmp: Path) -> None:
    app = tw_open("plate")
    app.design.place(tw.Element.circle(radius=1.0), at=top(app.design))
    palette = app.view.elements
    app.close()
    app.design.undo()
    assert len(tw.Design.load(in_tmp / f"plate{SUFFIX}").log) == 1
    assert app.view.comm is None and app.pad.widget.comm is None and app.comm is None
    app.pad.add_polygon([[0.0, 0.0], [4.0, 0.0], [0.0, 4.0]])
    assert app.view.elements == palette  # the pad is no longer followed


def test_an_app_on_a_design_with_a_log_autosaves_all_of_it(in_tmp: Path) -> None:
    design = tw.Design(tw.Surface(tw.samples.plate()))
    three_ops(design)
    app = tw_open(design)
    design.undo()
    assert app.autosave_path is not None
    assert tw.Design.load(app.autosave_path).log == design.log and len(design.log) == 4
