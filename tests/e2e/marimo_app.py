"""The marimo smoke app of the host tests: a TabbyWidget with a three-element demonstration."""

import marimo

app = marimo.App()


@app.cell
def _():
    import marimo as mo
    import numpy as np

    import tabby_widget as tw

    w = tw.TabbyWidget.from_sample("cylinder_grip", height=360)
    a = np.radians([-62.0, -46.0])
    w.design.place(tw.Element.circle(radius=1.5), at=(15 * np.cos(a[0]), 15 * np.sin(a[0]), 0.0))
    w.design.paste(at=(15 * np.cos(a[1]), 15 * np.sin(a[1]), 0.0))
    w.design.paste(at=(15 * np.cos(a[0]), 15 * np.sin(a[0]), 4.2))
    view = mo.ui.anywidget(w)
    view  # noqa: B018 (a marimo cell shows its last expression)
    return


if __name__ == "__main__":
    app.run()
