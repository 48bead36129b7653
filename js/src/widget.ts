// The 3D view of a tabby_widget Design, as an anywidget module: `render` makes one view
// (view.ts) per output; nothing is shared between the views of one model (each draws the
// traits itself, so two views of one widget stay in sync through the kernel).

import { type Invoke, invokeOver } from "./kernel";
import type { AnyModel } from "./model";
import { TabbyView } from "./view";

function initialize(): void {}

function render({
  model,
  el,
  experimental,
}: {
  model: AnyModel;
  el: HTMLElement;
  experimental?: { invoke?: Invoke };
}): () => void {
  const invoke = experimental?.invoke ?? invokeOver(model);
  const view = new TabbyView(model, el, invoke);
  return () => view.dispose();
}

export default { initialize, render };
