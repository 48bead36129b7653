// The view's chrome: the error banner, the toolbar, the suggestion line and the status
// line. Plain DOM; the view fills in the texts and wires the buttons.

import { button, element } from "./dom";
import type { PatternSummary, SuggestionSummary } from "./protocol";
import { alternativesText, patternText, statusText, suggestionText } from "./status";

/** What the chrome shows. */
export interface ChromeState {
  readonly placements: number;
  readonly selected: number;
  readonly operations: number;
  readonly pending: number;
  readonly busy: string;
  readonly error: string;
  readonly pattern: PatternSummary | null;
  readonly solidInfo: string;
  readonly haveSolid: boolean;
  readonly canUndo: boolean;
  readonly canRedo: boolean;
  readonly suggestions: readonly SuggestionSummary[];
  readonly shown: number;
}

export class Chrome {
  readonly banner: HTMLDivElement;
  readonly bannerText: HTMLSpanElement;
  readonly toolbar: HTMLDivElement;
  readonly undo = button("tabby-undo", "Undo", "Undo (Ctrl/Cmd+Z)");
  readonly redo = button("tabby-redo", "Redo", "Redo (Shift+Ctrl/Cmd+Z)");
  readonly remove = button("tabby-delete", "Delete", "Delete the selected placement (Delete)");
  readonly region = button(
    "tabby-region",
    "Region",
    "Then click the surface: the candidate region there becomes the region (or Alt+click)",
  );
  readonly line = button(
    "tabby-line",
    "Line",
    "Then drag across the part: a curve of the selected placement along the line (Tab accepts)",
  );
  readonly build = button("tabby-build", "Build", "Build the textured solid (kernel)");
  readonly cancel = button("tabby-cancel", "Cancel", "Stop the build (the design stays as it is)");
  readonly solid = button("tabby-show-solid", "Show solid", "Toggle the built solid / the design");
  readonly stl = button("tabby-download-stl", "STL", "Download the solid as STL");
  readonly threemf = button("tabby-download-3mf", "3MF", "Download the solid as 3MF");
  readonly accept = button("tabby-accept", "Accept", "Accept the pattern shown (Tab)");
  readonly reject = button("tabby-reject", "Reject", "Reject the suggestions (Esc)");
  readonly previous = button("tabby-previous", "◀", "Previous suggestion ([)");
  readonly next = button("tabby-next", "▶", "Next suggestion (])");
  readonly suggestion: HTMLSpanElement;
  readonly suggestBar: HTMLDivElement;
  readonly status: HTMLDivElement;
  readonly counts: HTMLSpanElement;
  readonly busy: HTMLSpanElement;
  /** The old single-line error, kept (empty when fine) for scripts that read it. */
  readonly error: HTMLSpanElement;

  constructor() {
    this.banner = element("div", { class: "tabby-banner", role: "alert", hidden: "" });
    this.bannerText = element("span", { "data-testid": "tabby-banner" });
    const close = button("tabby-banner-close", "×", "Dismiss");
    close.setAttribute("aria-label", "dismiss the message");
    close.addEventListener("click", () => {
      this.banner.hidden = true;
    });
    this.banner.append(this.bannerText, close);

    this.toolbar = element("div", { class: "tabby-toolbar", role: "toolbar" });
    this.region.setAttribute("aria-pressed", "false");
    this.line.setAttribute("aria-pressed", "false");
    this.solid.setAttribute("aria-pressed", "false");
    this.cancel.hidden = true; // shown while a build runs
    this.previous.setAttribute("aria-label", "previous suggestion");
    this.next.setAttribute("aria-label", "next suggestion");
    const spacer = element("span", { class: "tabby-spacer" });
    this.toolbar.append(
      this.undo,
      this.redo,
      this.remove,
      this.region,
      this.line,
      spacer,
      this.build,
      this.cancel,
      this.solid,
      this.stl,
      this.threemf,
    );

    // Always there (so the canvas does not move when suggestions come and go), with
    // buttons for hosts that keep Tab, Escape or brackets for themselves.
    this.suggestBar = element("div", {
      class: "tabby-toolbar tabby-suggest",
      role: "toolbar",
      "aria-label": "suggested pattern",
    });
    this.suggestion = element("span", {
      class: "tabby-suggestion",
      role: "status",
      "data-testid": "tabby-suggestion",
    });
    this.suggestBar.append(this.accept, this.reject, this.previous, this.next, this.suggestion);

    this.status = element("div", { class: "tabby-status", "data-testid": "tabby-status" });
    this.counts = element("span", { role: "status", "data-testid": "tabby-counts" });
    this.busy = element("span", { "data-testid": "tabby-busy" });
    this.error = element("span", { "data-testid": "tabby-error", hidden: "" });
    this.status.append(this.busy, this.counts, this.error);
  }

  /** Shows `message` in the banner (empty hides it). */
  setError(message: string): void {
    this.error.textContent = message;
    this.bannerText.textContent = message;
    this.banner.hidden = message === "";
  }

  setBusy(text: string): void {
    this.busy.textContent = text ? `${text} · ` : "";
    this.busy.classList.toggle("tabby-busy", text !== "");
  }

  render(s: ChromeState): void {
    const parts = [statusText({ ...s, pending: s.busy ? 0 : s.pending })];
    const accepted = patternText(s.pattern);
    if (accepted) parts.push(accepted);
    if (s.solidInfo) parts.push(s.solidInfo);
    this.counts.textContent = parts.join(" · ");
    this.setBusy(s.busy);
    this.setError(s.error);
    this.remove.disabled = this.line.disabled = s.selected < 0;
    this.undo.disabled = !s.canUndo;
    this.redo.disabled = !s.canRedo;
    this.solid.disabled = !s.haveSolid;
    const idle = s.busy === "" && s.placements > 0;
    this.build.disabled = this.stl.disabled = this.threemf.disabled = !idle;
    // the kernel's busy text of a build is "building …" (with its progress)
    this.cancel.hidden = !s.busy.startsWith("building");
    const line = suggestionText(s.suggestions, s.shown);
    const others = alternativesText(s.suggestions, s.shown);
    this.suggestion.textContent = others ? `${line}  —  ${others}` : line;
    this.accept.disabled = this.reject.disabled = s.shown < 0;
    this.previous.disabled = this.next.disabled = s.suggestions.length < 2;
  }

  showingSolid(on: boolean): void {
    this.solid.setAttribute("aria-pressed", String(on));
    this.solid.textContent = on ? "Show design" : "Show solid";
  }
}
