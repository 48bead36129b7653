"""tabby_widget: design 3D-printable surface textures by demonstration, in Jupyter.

Headless API::

    import tabby_widget as tw
    design = tw.Design(tw.Surface(tw.samples.cylinder_grip()))
    design.place(tw.Element.circle(radius=1.5), at=(15, 0, 0))
    design.texture(kind="bump", height=0.6)
    design.export("grip.3mf")

The notebook view is :class:`TabbyWidget` (imported on first use).
"""

from __future__ import annotations

from importlib.metadata import PackageNotFoundError
from importlib.metadata import version as _dist_version
from typing import TYPE_CHECKING, Any

from . import samples
from .build import Texture
from .design import AcceptedPattern, Design, DesignState, PatternHandle, Placement
from .elements import Element
from .errors import (
    BuildError,
    ElementError,
    ExportError,
    LogError,
    MeshError,
    PlacementError,
    ProtocolError,
    TabbyError,
)
from .interop import render_png
from .limits import Limits, limits
from .patterns import Pattern, PatternError, Spec
from .regions import Region, RegionError, RegionSelector
from .sketch import SketchPad
from .suggest import Suggestion
from .surface import Surface, SurfacePoint
from .sweep import SweepTable, sweep

if TYPE_CHECKING:
    from .app import TabbyApp
    from .app import (
        open as open,  # tw.open, kept out of __all__ (it would shadow the builtin on import *)
    )
    from .widget import TabbyWidget

# The version is written once, in pyproject.toml; the installed metadata carries it here.
try:
    __version__: str = _dist_version("tabby-widget")
except PackageNotFoundError:  # a source checkout on sys.path that was never installed
    __version__ = "0+unknown"

__all__ = [
    "AcceptedPattern",
    "BuildError",
    "Design",
    "DesignState",
    "Element",
    "ElementError",
    "ExportError",
    "Limits",
    "LogError",
    "MeshError",
    "Pattern",
    "PatternError",
    "PatternHandle",
    "Placement",
    "PlacementError",
    "ProtocolError",
    "Region",
    "RegionError",
    "RegionSelector",
    "SketchPad",
    "Spec",
    "Suggestion",
    "Surface",
    "SurfacePoint",
    "SweepTable",
    "TabbyApp",
    "TabbyError",
    "TabbyWidget",
    "Texture",
    "limits",
    "render_png",
    "samples",
    "sweep",
]


def __getattr__(name: str) -> Any:
    if name == "TabbyWidget":
        from .widget import TabbyWidget

        return TabbyWidget
    if name in ("TabbyApp", "open"):  # tw.open(...): lazy, like the view (ipywidgets)
        from . import app

        return getattr(app, name)
    raise AttributeError(f"module 'tabby_widget' has no attribute {name!r}")
