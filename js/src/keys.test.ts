import { describe, expect, it } from "vitest";
import { type KeyLike, keyAction } from "./keys";

function key(k: string, mods: Partial<Omit<KeyLike, "key">> = {}): KeyLike {
  return { key: k, ctrlKey: false, metaKey: false, shiftKey: false, altKey: false, ...mods };
}

describe("keyAction", () => {
  it("undoes with Ctrl+Z and Cmd+Z", () => {
    expect(keyAction(key("z", { ctrlKey: true }), false)).toBe("undo");
    expect(keyAction(key("z", { metaKey: true }), true)).toBe("undo");
  });

  it("redoes with Shift+Ctrl+Z (either case) and Ctrl+Y", () => {
    expect(keyAction(key("Z", { ctrlKey: true, shiftKey: true }), false)).toBe("redo");
    expect(keyAction(key("z", { metaKey: true, shiftKey: true }), false)).toBe("redo");
    expect(keyAction(key("y", { ctrlKey: true }), false)).toBe("redo");
  });

  it("removes and deselects only when something is selected", () => {
    expect(keyAction(key("Delete"), true)).toBe("remove");
    expect(keyAction(key("Backspace"), true)).toBe("remove");
    expect(keyAction(key("Escape"), true)).toBe("deselect");
    expect(keyAction(key("Delete"), false)).toBeNull();
    expect(keyAction(key("Escape"), false)).toBeNull();
  });

  it("leaves every other key to the page", () => {
    expect(keyAction(key("z"), true)).toBeNull();
    expect(keyAction(key("z", { ctrlKey: true, altKey: true }), true)).toBeNull();
    expect(keyAction(key("Delete", { ctrlKey: true }), true)).toBeNull();
    expect(keyAction(key("Enter", { shiftKey: true }), true)).toBeNull();
    expect(keyAction(key("a", { ctrlKey: true }), true)).toBeNull();
  });
});
