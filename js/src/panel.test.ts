import { describe, expect, it } from "vitest";
import { TextureRows } from "./panel";
import { parseTexture, type TextureSummary } from "./protocol";

const bump = { kind: "bump", amount_name: "height", amount: 0.6 };
const deboss = { kind: "deboss", amount_name: "depth", amount: 0.4 };
const hole = { kind: "hole", amount_name: "depth", amount: 2 };

/** The texture trait as the kernel publishes it (view_state.texture_state). */
function trait(target: string, selection: object | null, pattern: object | null): TextureSummary {
  const targets = { all: bump, selection, pattern };
  const shown = target === "selection" ? selection : target === "pattern" ? pattern : bump;
  return parseTexture({ ...shown, target, targets });
}

describe("TextureRows", () => {
  it("shows the selection's own layer, not the texture of all", () => {
    const rows = new TextureRows();
    expect(rows.show(trait("selection", deboss, null), 2)).toEqual({
      target: "selection",
      texture: { kind: "deboss", amount: 0.4 },
    });
    // Another placement selected, with no layer of its own: the texture of all.
    expect(rows.show(trait("all", bump, null), 1)).toEqual({
      target: "all",
      texture: { kind: "bump", amount: 0.6 },
    });
  });

  it("shows the accepted pattern's layer for its placements and with nothing selected", () => {
    const rows = new TextureRows();
    expect(rows.show(trait("pattern", hole, hole), 4)).toEqual({
      target: "pattern",
      texture: { kind: "hole", amount: 2 },
    });
    expect(rows.show(trait("pattern", null, hole), -1).texture.kind).toBe("hole");
  });

  it("keeps a target picked by hand until the selection or the kernel's target changes", () => {
    const rows = new TextureRows();
    const state = trait("selection", deboss, hole);
    expect(rows.show(state, 2).target).toBe("selection");
    rows.pick("all");
    expect(rows.show(state, 2)).toEqual({ target: "all", texture: { kind: "bump", amount: 0.6 } });
    rows.pick("pattern");
    expect(rows.show(state, 2).texture).toEqual({ kind: "hole", amount: 2 });
    expect(rows.show(state, 2).target).toBe("pattern"); // a republish of the same state
    expect(rows.show(state, 3).target).toBe("selection"); // another placement selected
    rows.pick("all");
    expect(rows.show(trait("all", bump, hole), 3).target).toBe("all"); // the edit landed
  });

  it("never shows a target there is none of (picked, then gone)", () => {
    const rows = new TextureRows();
    rows.show(trait("all", bump, hole), 1);
    rows.pick("pattern");
    expect(rows.show(trait("all", bump, null), 1)).toEqual({
      target: "all",
      texture: { kind: "bump", amount: 0.6 },
    });
  });
});
