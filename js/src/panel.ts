// The property panel beside the canvas (below it when the column is narrow): the selected
// placement (rotation, scale, element), the accepted pattern (spacing, count, rotation,
// scale, fill, element), the region (grow, shrink) and the texture (kind and amount) of
// what is selected, with what it applies to (the selection's own, the pattern's, or all).
//
// Sliders preview while they move (`input`) and send one operation when they settle
// (`change`); number fields send on `change` (Enter or leaving the field), after the text
// reads as a number in range (values.ts), otherwise they say why beside the field.

import { element } from "./dom";
import type {
  PatternChanges,
  PatternSummary,
  TextureKind,
  TextureSettings,
  TextureSummary,
  TextureTarget,
} from "./protocol";
import { amountName, formatNumber, type NumberRule, parseField, RULES } from "./values";

export interface PanelActions {
  /** Live, while a selection slider moves: the browser redraws the drag shadow. */
  previewSelection(rotation: number, scale: number): void;
  commitSelection(change: { rotation?: number; scale?: number; element?: string }): void;
  commitPattern(changes: PatternChanges): void;
  grow(rings: number): void;
  texture(kind: TextureKind, amount: number, target: TextureTarget): void;
}

interface NumberField {
  readonly rule: NumberRule;
  readonly input: HTMLInputElement;
  readonly slider: HTMLInputElement | null;
  set(value: number | null): void;
}

/**
 * Which texture the panel's texture rows show and edit: the one that applies to what is
 * selected (the kernel's `target`), or the target picked by hand in "Applies to", kept
 * until the selection or the kernel's target changes (then the kernel's again).
 */
export class TextureRows {
  private picked: TextureTarget | null = null;
  private context = "";

  /** "Applies to" was set by hand: show (and edit) that target's texture. */
  pick(target: TextureTarget): void {
    this.picked = target;
  }

  /** The target to show for `state`, the selected placement being `selected` (-1: none). */
  show(
    state: TextureSummary,
    selected: number,
  ): { target: TextureTarget; texture: TextureSettings } {
    const context = `${selected} ${state.target}`;
    if (context !== this.context) {
      this.context = context;
      this.picked = null;
    }
    const picked = this.picked;
    const target = picked !== null && state.targets[picked] !== null ? picked : state.target;
    return { target, texture: state.targets[target] ?? state.targets.all };
  }
}

export class Panel {
  readonly root: HTMLDivElement;
  private readonly selection: HTMLFieldSetElement;
  private readonly pattern: HTMLFieldSetElement;
  private readonly patternLabel: HTMLDivElement;
  private readonly regionInfo: HTMLSpanElement;
  private readonly message: HTMLDivElement;
  private readonly rotation: NumberField;
  private readonly scale: NumberField;
  private readonly selElement: HTMLSelectElement;
  private readonly spacing: NumberField;
  private readonly spacingV: NumberField;
  private readonly spacingVRow: HTMLElement;
  private readonly count: NumberField;
  private readonly pRotation: NumberField;
  private readonly pScale: NumberField;
  private readonly fill: HTMLSelectElement;
  private readonly pElement: HTMLSelectElement;
  private readonly kind: HTMLSelectElement;
  private readonly layer: HTMLSelectElement;
  private readonly amount: NumberField;
  private readonly amountLabel: HTMLSpanElement;
  private current = { rotation: 0, scale: 1 };
  private readonly textureRows = new TextureRows();
  /** The last texture trait and selected id, to redraw the rows when "Applies to" changes. */
  private shownTexture: { state: TextureSummary; selected: number } | null = null;

  constructor(
    private readonly actions: PanelActions,
    private readonly signal: AbortSignal,
  ) {
    this.root = element("div", { class: "tabby-panel", "data-testid": "tabby-panel" });
    this.message = element("div", { class: "tabby-field-error", role: "alert" });

    this.selection = this.fieldset("Selected placement", "tabby-panel-selection");
    this.rotation = this.numberRow(this.selection, "rotation", "Rotation °", RULES.rotation, {
      min: -180,
      max: 180,
      step: 1,
    });
    this.scale = this.numberRow(this.selection, "scale", "Scale", RULES.scale, {
      min: 0.2,
      max: 4,
      step: 0.05,
    });
    this.selElement = this.selectRow(this.selection, "element", "Element", []);
    this.onChange(
      this.rotation,
      (v) => this.actions.commitSelection({ rotation: v ?? 0 }),
      (v) => this.actions.previewSelection(v, this.current.scale),
    );
    this.onChange(
      this.scale,
      (v) => this.actions.commitSelection({ scale: v ?? 1 }),
      (v) => this.actions.previewSelection(this.current.rotation, v),
    );
    this.listen(this.selElement, "change", () =>
      this.actions.commitSelection({ element: this.selElement.value }),
    );

    this.pattern = this.fieldset("Pattern", "tabby-panel-pattern");
    this.patternLabel = element("div", { class: "tabby-hint", "data-testid": "tabby-pattern" });
    this.pattern.append(this.patternLabel);
    this.spacing = this.numberRow(this.pattern, "spacing", "Spacing mm", RULES.spacing);
    this.spacingV = this.numberRow(this.pattern, "spacing-v", "Spacing 2 mm", RULES.spacing);
    this.spacingVRow = this.spacingV.input.closest(".tabby-row") as HTMLElement;
    this.count = this.numberRow(this.pattern, "count", "Count", RULES.count);
    this.count.input.placeholder = "fill";
    this.pRotation = this.numberRow(this.pattern, "pattern-rotation", "Rotation °", RULES.rotation);
    this.pScale = this.numberRow(this.pattern, "pattern-scale", "Scale", RULES.scale);
    this.fill = this.selectRow(this.pattern, "fill", "At the edge", ["drop", "clip"]);
    this.pElement = this.selectRow(this.pattern, "pattern-element", "Element", []);
    const send = (changes: PatternChanges): void => this.actions.commitPattern(changes);
    this.onChange(this.spacing, (v) => v !== null && send({ spacing: v }));
    this.onChange(this.spacingV, (v) => v !== null && send({ spacing_v: v }));
    this.onChange(this.count, (v) => send({ count: v }));
    this.onChange(this.pRotation, (v) => v !== null && send({ rotation: v }));
    this.onChange(this.pScale, (v) => v !== null && send({ scale: v }));
    this.listen(this.fill, "change", () =>
      send({ fill: this.fill.value === "clip" ? "clip" : "drop" }),
    );
    this.listen(this.pElement, "change", () => send({ element: this.pElement.value }));

    const region = this.fieldset("Region", "tabby-panel-region");
    const row = element("div", { class: "tabby-row" });
    const grow = element("button", { type: "button", "data-testid": "tabby-grow" }, "Grow");
    const shrink = element("button", { type: "button", "data-testid": "tabby-shrink" }, "Shrink");
    this.regionInfo = element("span", { class: "tabby-hint" });
    this.listen(grow, "click", () => this.actions.grow(1));
    this.listen(shrink, "click", () => this.actions.grow(-1));
    row.append(grow, shrink, this.regionInfo);
    region.append(row);

    const texture = this.fieldset("Texture", "tabby-panel-texture");
    this.kind = this.selectRow(texture, "texture-kind", "Kind", [
      "bump",
      "deboss",
      "hole",
      "hollow",
    ]);
    this.amount = this.numberRow(texture, "texture-amount", "Height mm", RULES.amount);
    this.layer = this.selectRow(texture, "texture-target", "Applies to", [
      "all",
      "selection",
      "pattern",
    ]);
    this.amountLabel = this.amount.input.closest(".tabby-row")
      ?.firstElementChild as HTMLSpanElement;
    const sendTexture = (): void => {
      const parsed = parseField(this.amount.input.value, RULES.amount);
      if (parsed.ok && parsed.value !== null) {
        this.actions.texture(
          this.kind.value as TextureKind,
          parsed.value,
          this.layer.value as TextureTarget,
        );
      }
    };
    this.listen(this.kind, "change", () => {
      this.amountLabel.textContent = `${cap(amountName(this.kind.value))} mm`;
      sendTexture();
    });
    this.onChange(this.amount, () => sendTexture());
    // Choosing what the texture applies to shows that target's texture; nothing is sent
    // until the kind or amount changes.
    this.listen(this.layer, "change", () => {
      this.textureRows.pick(this.layer.value as TextureTarget);
      if (this.shownTexture) this.showTexture(this.shownTexture.state, this.shownTexture.selected);
    });
    this.root.append(this.message);
  }

  private listen(node: HTMLElement, event: string, fn: () => void): void {
    node.addEventListener(event, fn, { signal: this.signal });
  }

  private fieldset(title: string, testid: string): HTMLFieldSetElement {
    const f = element("fieldset", { "data-testid": testid });
    f.append(element("legend", {}, title));
    this.root.append(f);
    return f;
  }

  private numberRow(
    parent: HTMLElement,
    name: string,
    label: string,
    rule: NumberRule,
    range?: { min: number; max: number; step: number },
  ): NumberField {
    const row = element("label", { class: "tabby-row" });
    const input = element("input", {
      type: "text",
      inputmode: "decimal",
      "data-testid": `tabby-${name}`,
      "aria-label": label,
    });
    const slider = range
      ? element("input", {
          type: "range",
          min: String(range.min),
          max: String(range.max),
          step: String(range.step),
          "data-testid": `tabby-${name}-slider`,
          "aria-label": `${label} slider`,
        })
      : null;
    row.append(element("span", {}, label), slider ?? element("span", {}), input);
    parent.append(row);
    return {
      rule,
      input,
      slider,
      set(value: number | null) {
        if (document.activeElement !== input) input.value = formatNumber(value);
        if (slider && value !== null) slider.value = String(value);
      },
    };
  }

  private selectRow(parent: HTMLElement, name: string, label: string, options: string[]) {
    const row = element("label", { class: "tabby-row" });
    const select = element("select", { "data-testid": `tabby-${name}`, "aria-label": label });
    setOptions(select, options);
    row.append(element("span", {}, label), select, element("span", {}));
    parent.append(row);
    return select;
  }

  /** `commit` on a settled change of the field or its slider; `preview` while sliding. */
  private onChange(
    field: NumberField,
    commit: (value: number | null) => void,
    preview?: (value: number) => void,
  ): void {
    const rule = field.rule;
    // Sent on `change` (leaving the field) and on Enter, once per settled value.
    let sent = field.input.value;
    const settle = (): void => {
      const text = field.input.value;
      if (text === sent) return;
      const parsed = parseField(text, rule);
      this.message.textContent = parsed.ok ? "" : parsed.message;
      field.input.setAttribute("aria-invalid", parsed.ok ? "false" : "true");
      if (!parsed.ok) return;
      sent = text;
      commit(parsed.value);
    };
    this.listen(field.input, "change", settle);
    field.input.addEventListener(
      "keydown",
      (e) => {
        if (e.key === "Enter") settle();
      },
      { signal: this.signal },
    );
    field.input.addEventListener(
      "focus",
      () => {
        sent = field.input.value;
      },
      { signal: this.signal },
    );
    const slider = field.slider;
    if (!slider) return;
    let timer = 0;
    this.listen(slider, "input", () => {
      const v = Number(slider.value);
      field.input.value = formatNumber(v);
      // Debounced: a slider sends many input events per frame.
      if (preview && timer === 0) {
        timer = requestAnimationFrame(() => {
          timer = 0;
          preview(Number(slider.value));
        });
      }
    });
    this.listen(slider, "change", () => commit(Number(slider.value)));
  }

  update(state: {
    selected: { id: number; rotation: number; scale: number; element: string } | null;
    pattern: PatternSummary | null;
    texture: TextureSummary;
    elements: string[];
    regionFaces: number;
  }): void {
    const sel = state.selected;
    this.selection.disabled = sel === null;
    setOptions(this.selElement, state.elements, sel?.element);
    setOptions(this.pElement, state.elements, state.pattern?.element);
    if (sel) {
      this.current = { rotation: sel.rotation, scale: sel.scale };
      this.rotation.set(sel.rotation);
      this.scale.set(sel.scale);
    }
    const p = state.pattern;
    this.pattern.disabled = p === null;
    this.patternLabel.textContent = p
      ? `${p.label} (${p.placements} placed): adjust it here`
      : "Accept a suggested pattern (Tab) to adjust it here";
    if (p) {
      this.spacing.set(p.spacing);
      this.spacingV.set(p.spacingV);
      this.count.set(p.count);
      this.pRotation.set(p.rotation);
      this.pScale.set(p.scale);
      this.fill.value = p.fill;
    }
    this.spacingVRow.hidden = p?.spacingV === null || p === null;
    this.regionInfo.textContent =
      state.regionFaces > 0 ? `${state.regionFaces} faces` : "no region";
    this.showTexture(state.texture, sel?.id ?? -1);
  }

  /** The texture rows: the texture of what is selected, or of the target picked by hand. */
  private showTexture(state: TextureSummary, selected: number): void {
    this.shownTexture = { state, selected };
    const { target, texture } = this.textureRows.show(state, selected);
    for (const option of Array.from(this.layer.options)) {
      option.disabled = state.targets[option.value as TextureTarget] === null;
    }
    if (document.activeElement !== this.layer) this.layer.value = target;
    if (document.activeElement !== this.kind) this.kind.value = texture.kind;
    this.amountLabel.textContent = `${cap(amountName(texture.kind))} mm`;
    this.amount.set(texture.amount);
  }
}

function cap(s: string): string {
  return s.charAt(0).toUpperCase() + s.slice(1);
}

function setOptions(select: HTMLSelectElement, names: readonly string[], value?: string): void {
  const have = Array.from(select.options, (o) => o.value);
  const want =
    value !== undefined && value !== "" && !names.includes(value) ? [value, ...names] : names;
  if (have.join("\n") !== want.join("\n")) {
    select.replaceChildren(...want.map((n) => element("option", { value: n }, n)));
  }
  if (value !== undefined && document.activeElement !== select) select.value = value;
}
