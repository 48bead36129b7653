import { describe, expect, it } from "vitest";
import { type Invoke, invokeOver, Kernel } from "./kernel";
import type { AnyModel, Handler } from "./model";
import { undoIntent } from "./protocol";

/** A model whose kernel answers every command at once, like anywidget's Python side. */
function echoModel(message: string): AnyModel & { sent: unknown[] } {
  const handlers = new Map<string, Handler[]>();
  const sent: unknown[] = [];
  return {
    sent,
    get: () => undefined,
    on: (event, handler) => handlers.set(event, [...(handlers.get(event) ?? []), handler]),
    off: (event, handler) =>
      handlers.set(
        event ?? "",
        (handlers.get(event ?? "") ?? []).filter((h) => h !== handler),
      ),
    send: (content) => {
      sent.push(content);
      const { id, msg } = content as { id: string; msg: { id: string } };
      const response = { type: "ack", id: msg.id, message };
      queueMicrotask(() => {
        for (const h of handlers.get("msg:custom") ?? []) {
          h({ id: "someone else's", kind: "anywidget-command-response", response: {} }, []);
          h({ id, kind: "anywidget-command-response", response }, []);
        }
      });
    },
  };
}

describe("invokeOver", () => {
  it("speaks anywidget's command wire format and matches answers by id", async () => {
    const model = echoModel("undone");
    const [response] = await invokeOver(model)("intent", { id: "u", type: "undo" });
    expect(response).toEqual({ type: "ack", id: "u", message: "undone" });
    expect(model.sent[0]).toMatchObject({ kind: "anywidget-command", name: "intent" });
  });
});

describe("Kernel", () => {
  it("counts intents in flight and turns a failure into an error reply", async () => {
    const seen: number[] = [];
    const broken: Invoke = () => Promise.reject(new Error("comm closed"));
    const kernel = new Kernel(broken, broken, () => seen.push(kernel.pending));
    const { reply } = await kernel.call(undoIntent("x"));
    expect(reply.type).toBe("error");
    expect(reply.message).toContain("did not reach the kernel");
    expect(seen).toEqual([1, 0]);
  });

  it("falls back to custom messages when the host's invoke is not supported", async () => {
    const model = echoModel("undone");
    let tries = 0;
    const unsupported: Invoke = () => {
      tries++;
      return Promise.reject(new Error("anywidget.invoke not supported in marimo"));
    };
    const kernel = new Kernel(unsupported, invokeOver(model), () => {});
    expect((await kernel.call(undoIntent("a"))).reply).toEqual({
      type: "ack",
      id: "a",
      message: "undone",
    });
    expect((await kernel.call(undoIntent("b"))).reply.id).toBe("b");
    expect(tries).toBe(1); // it remembers
  });
});
