"""The command line: help, version, progress, and one-line errors with exit status 2."""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from importlib import metadata
from pathlib import Path

import pytest
import trimesh

import tabby_widget as tw
from tabby_widget.cli import _parser, main


@pytest.fixture(scope="module")
def design_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    plate = tw.Surface(tw.samples.get("plate", width=20.0, depth=16.0))
    d = tw.Design(plate)
    top = float(plate.vertices[:, 2].max())
    d.place(tw.Element.circle(radius=1.5), at=(-4.0, 0.0, top))
    d.paste(at=(4.0, 0.0, top))
    d.texture("bump", height=0.5)
    return d.save(tmp_path_factory.mktemp("cli") / "plate.tabby.json")


def test_help_describes_every_command_and_argument(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exc:
        main(["--help"])
    assert exc.value.code == 0
    out = capsys.readouterr().out
    assert "replay a saved" in out and "examples:" in out
    assert "tabby-widget build grip.tabby.json -o grip.3mf" in out
    parsers = [_parser()]
    parsers += [
        p
        for a in parsers[0]._actions
        if isinstance(a, argparse._SubParsersAction)
        for p in a.choices.values()
    ]
    for parser in parsers:
        for action in parser._actions:
            if not isinstance(action, argparse._SubParsersAction):
                assert action.help, (parser.prog, action.dest)


def test_version_comes_from_the_package_metadata() -> None:
    res = subprocess.run(
        [sys.executable, "-m", "tabby_widget.cli", "--version"],
        capture_output=True,
        text=True,
        check=False,
    )
    assert res.returncode == 0
    assert res.stdout.strip() == f"tabby-widget {metadata.version('tabby-widget')}"


def test_build_writes_a_watertight_solid_with_progress_lines(
    design_file: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "plate.stl"
    assert main(["build", str(design_file), "-o", str(out)]) == 0
    cap = capsys.readouterr()
    assert "2 elements, bump" in cap.out and "watertight" in cap.out
    stages = [line for line in cap.err.splitlines() if line.startswith("[")]
    assert len(stages) == 4 and "building the solid (2 elements" in stages[2]
    back: trimesh.Trimesh = trimesh.load(out)  # type: ignore[assignment]
    back.merge_vertices()
    assert back.is_watertight and back.is_volume
    assert main(["-q", "build", str(design_file), "-o", str(out)]) == 0
    assert capsys.readouterr().err == ""


def test_code_prints_python_that_replays(
    design_file: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["code", str(design_file)]) == 0
    ns: dict = {}
    exec(compile(capsys.readouterr().out, "<cli code>", "exec"), ns)
    assert ns["design"].state == tw.Design.load(design_file).state


def _bad(tmp_path: Path, name: str, text: str) -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


@pytest.mark.parametrize(
    ("content", "message"),
    [
        ("not json", "not JSON"),
        ("[" * 50_000 + "]" * 50_000, "nested too deeply"),
        (
            json.dumps({"format": "tabby-design", "version": 1, "surface": {}, "log": [7]}),
            "operation 1 of the log is not a JSON object",
        ),
        (
            json.dumps(
                {
                    "format": "tabby-design",
                    "version": 1,
                    "surface": {"sample": "plate"},
                    "log": [{"v": 1, "op": "grow_region", "rings": "2"}],
                }
            ),
            "rings must be a whole number",
        ),
        (
            json.dumps(
                {"format": "tabby-design", "version": 1, "surface": {"path": None}, "log": []}
            ),
            "surface path must be a file name",
        ),
    ],
)
def test_bad_designs_print_one_line_and_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], content: str, message: str
) -> None:
    p = _bad(tmp_path, "bad.tabby.json", content)
    for argv in (["build", str(p), "-o", str(tmp_path / "o.stl")], ["code", str(p)]):
        assert main(argv) == 2
        err = capsys.readouterr().err
        errors = [line for line in err.splitlines() if not line.startswith("[")]
        assert len(errors) == 1 and errors[0].startswith("tabby-widget: ")
        assert message in errors[0] and "Traceback" not in err
    assert not (tmp_path / "o.stl").exists()


def test_missing_files_folders_and_samples_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["build", str(tmp_path / "nope.json"), "-o", str(tmp_path / "o.stl")]) == 2
    assert "no such design file" in capsys.readouterr().err
    assert main(["code", str(tmp_path)]) == 2
    assert "is a folder" in capsys.readouterr().err
    assert main(["sample", "teapot", "-o", str(tmp_path / "t.stl")]) == 2
    assert "unknown sample 'teapot'" in capsys.readouterr().err
