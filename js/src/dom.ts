// DOM helpers and the view's style sheet (JupyterLab's CSS variables, with fallbacks for
// hosts that have none).

export const STYLE = `
.tabby { position: relative; outline: none; font-family: var(--jp-ui-font-family, system-ui, sans-serif);
  font-size: var(--jp-ui-font-size1, 13px); color: var(--jp-ui-font-color1, #222);
  border: 1px solid var(--jp-border-color2, #ddd); border-radius: 4px; overflow: hidden;
  background: var(--jp-layout-color1, #fff); }
.tabby:focus-visible, .tabby.tabby-focused { box-shadow: 0 0 0 2px var(--jp-brand-color1, #1976d2);
  border-color: var(--jp-brand-color1, #1976d2); }
.tabby button, .tabby select, .tabby input { font: inherit; color: var(--jp-ui-font-color1, #222); }
.tabby-toolbar { display: flex; flex-wrap: wrap; align-items: center; gap: 4px 6px; padding: 4px 6px;
  border-bottom: 1px solid var(--jp-border-color2, #ddd); }
.tabby button { padding: 2px 9px; cursor: pointer; border-radius: 3px;
  background: var(--jp-layout-color2, #eee); border: 1px solid var(--jp-border-color1, #bbb); }
.tabby button:disabled { opacity: 0.45; cursor: default; }
.tabby button[aria-pressed="true"] { background: var(--jp-brand-color3, #bbdefb);
  border-color: var(--jp-brand-color1, #1976d2); }
.tabby-spacer { flex: 1; }
.tabby-suggestion { flex: 1 1 200px; min-width: 0; overflow-wrap: anywhere; }
.tabby-suggestion b { font-weight: 600; }
.tabby-alternatives { color: var(--jp-ui-font-color2, #555); }
.tabby-body { display: flex; flex-wrap: wrap; align-items: stretch; }
.tabby-palette { flex: 0 0 auto; display: flex; flex-direction: column; gap: 4px; padding: 4px;
  border-right: 1px solid var(--jp-border-color2, #ddd); overflow-y: auto; }
.tabby-tile { width: 44px; height: 44px; padding: 2px; display: flex; align-items: center;
  justify-content: center; touch-action: none; user-select: none; cursor: grab; }
.tabby-tile svg { width: 30px; height: 30px; pointer-events: none; }
.tabby-tile[aria-pressed="true"] svg path { fill: var(--jp-brand-color1, #1976d2); }
.tabby-stage { position: relative; flex: 100 1 360px; min-width: 240px; overflow: hidden;
  background: var(--jp-layout-color2, #eef0f3); }
.tabby-stage canvas { display: block; touch-action: none; outline: none; }
.tabby-stage.tabby-region-mode canvas { cursor: crosshair; }
.tabby-stage.tabby-dragging canvas { cursor: grabbing; }
.tabby-handle { position: absolute; width: 14px; height: 14px; margin: -7px 0 0 -7px;
  border: 2px solid #fff; box-shadow: 0 0 0 1px #0006; background: #f08c00; touch-action: none; }
.tabby-handle[data-tool="rotate"] { border-radius: 50%; cursor: grab; }
.tabby-handle[data-tool="scale"] { cursor: nwse-resize; }
.tabby-panel { flex: 1 1 230px; max-width: 100%; min-width: 210px; padding: 6px 8px;
  border-left: 1px solid var(--jp-border-color2, #ddd); overflow-y: auto; }
.tabby-panel fieldset { border: 0; border-top: 1px solid var(--jp-border-color2, #ddd);
  margin: 0 0 6px; padding: 4px 0 0; }
.tabby-panel fieldset:disabled { opacity: 0.5; }
.tabby-panel legend { font-weight: 600; padding: 0 4px 0 0; }
.tabby-row { display: grid; grid-template-columns: 7em 1fr 4.5em; align-items: center; gap: 4px;
  margin: 2px 0; }
.tabby-row input[type="number"], .tabby-row select { width: 100%; box-sizing: border-box; }
.tabby-row input[type="range"] { width: 100%; }
.tabby-hint { color: var(--jp-ui-font-color2, #555); font-size: 0.92em; overflow-wrap: anywhere; }
.tabby-field-error { color: var(--jp-error-color1, #d32f2f); font-size: 0.92em; }
.tabby-status { padding: 3px 6px; border-top: 1px solid var(--jp-border-color2, #ddd);
  color: var(--jp-ui-font-color2, #555); overflow-wrap: anywhere; }
.tabby-busy::before { content: ""; display: inline-block; width: 9px; height: 9px; margin-right: 5px;
  border: 2px solid currentColor; border-right-color: transparent; border-radius: 50%;
  animation: tabby-spin 0.8s linear infinite; vertical-align: -1px; }
@keyframes tabby-spin { to { transform: rotate(360deg); } }
.tabby-banner { display: flex; gap: 8px; align-items: flex-start; padding: 5px 8px;
  background: var(--jp-error-color3, #fde7e7); color: var(--jp-error-color0, #8e1b1b);
  border-bottom: 1px solid var(--jp-error-color2, #f2b8b8); overflow-wrap: anywhere; }
.tabby-banner[hidden] { display: none; }
.tabby-banner span { flex: 1; }
`;

export function element<K extends keyof HTMLElementTagNameMap>(
  tag: K,
  attrs: Record<string, string>,
  text?: string,
): HTMLElementTagNameMap[K] {
  const node = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) node.setAttribute(k, v);
  if (text !== undefined) node.textContent = text;
  return node;
}

export function button(testid: string, label: string, title: string): HTMLButtonElement {
  return element("button", { type: "button", "data-testid": testid, title }, label);
}

/** An SVG path (y up) of an element's outline rings, for a palette tile. */
export function outlinePath(rings: readonly Float32Array[], size: number): string {
  const half = size > 0 ? size / 2 : 1;
  const parts: string[] = [];
  for (const ring of rings) {
    const n = Math.floor(ring.length / 2);
    for (let i = 0; i < n; i++) {
      const x = ((ring[2 * i] ?? 0) / half) * 14 + 15;
      const y = 15 - ((ring[2 * i + 1] ?? 0) / half) * 14;
      parts.push(`${i === 0 ? "M" : "L"}${x.toFixed(2)} ${y.toFixed(2)}`);
    }
    if (n > 0) parts.push("Z");
  }
  return parts.join(" ");
}

/** Saves bytes as a file through a Blob link (the browser's own download). */
export function saveBytes(parent: HTMLElement, data: DataView, name: string, mime: string): void {
  const bytes = new Uint8Array(data.buffer, data.byteOffset, data.byteLength).slice();
  const url = URL.createObjectURL(new Blob([bytes], { type: mime }));
  const a = element("a", { href: url, download: name, hidden: "" });
  parent.append(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(url), 60_000);
}

/**
 * Keys go to the view once it has focus: a press anywhere on it, or the pointer entering
 * the canvas while nothing that takes typing has focus (e.g. right after running a cell,
 * when the notebook itself has it). A ring shows that it has.
 */
export function takeFocus(root: HTMLElement, stage: HTMLElement, signal: AbortSignal): void {
  const focus = (): void => root.focus({ preventScroll: true });
  root.addEventListener("pointerdown", focus, { signal });
  stage.addEventListener(
    "pointerenter",
    () => {
      const a = document.activeElement as HTMLElement | null;
      const typing = a?.closest?.(
        "input, textarea, select, [contenteditable=''], [contenteditable='true'], .cm-editor",
      );
      if (!typing && !root.contains(a)) focus();
    },
    { signal },
  );
  root.addEventListener("focusin", () => root.classList.add("tabby-focused"), { signal });
  root.addEventListener("focusout", () => root.classList.remove("tabby-focused"), { signal });
  // Right-drag pans the camera: keep the host's context menu out of the way.
  stage.addEventListener(
    "contextmenu",
    (e) => {
      e.preventDefault();
      e.stopPropagation();
    },
    { signal },
  );
}
