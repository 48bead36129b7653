// Sending intents to the kernel and waiting for their answers.
//
// anywidget's `experimental.invoke(name, msg, {signal, buffers})` is a request/response
// over the widget's comm (the kernel side is a method marked `@anywidget.experimental.
// command`). Hosts that do not hand `experimental` to `render` get the same wire format
// from `invokeOver` below, so the kernel side is one handler either way.

import type { AnyModel } from "./model";
import { type Intent, parseReply, type Reply } from "./protocol";

export type Invoke = (
  name: string,
  msg: unknown,
  options?: { signal?: AbortSignal; buffers?: DataView[] },
) => Promise<[unknown, DataView[]]>;

/** The command the kernel registers for every intent. */
export const COMMAND = "intent";

/** How long an intent may take. Building and 3MF encoding of a big part take seconds. */
export const TIMEOUT_MS: Partial<Record<Intent["type"], number>> = {
  build: 30_000,
  download: 300_000,
  accept: 120_000,
  pattern: 120_000,
};
const DEFAULT_TIMEOUT_MS = 60_000;

/** anywidget's command wire format, for hosts without `experimental.invoke`. */
export function invokeOver(model: AnyModel): Invoke {
  return (name, msg, options = {}) =>
    new Promise((resolve, reject) => {
      const id = `${Date.now().toString(36)}-${Math.random().toString(36).slice(2)}`;
      const handler = (...args: unknown[]): void => {
        const [content, buffers] = args as [Record<string, unknown> | undefined, DataView[]];
        if (!content || content.id !== id || content.kind !== "anywidget-command-response") return;
        model.off("msg:custom", handler);
        resolve([content.response, buffers ?? []]);
      };
      const signal = options.signal;
      signal?.addEventListener("abort", () => {
        model.off("msg:custom", handler);
        reject(signal.reason);
      });
      model.on("msg:custom", handler);
      model.send({ id, kind: "anywidget-command", name, msg });
    });
}

export interface Answer {
  readonly reply: Reply;
  readonly buffers: DataView[];
}

/** Intents in flight, their answers, and a listener told whenever the count changes. */
export class Kernel {
  private invoke: Invoke;
  private pendingCount = 0;
  private readonly aborts = new AbortController();

  constructor(
    invoke: Invoke,
    private readonly fallback: Invoke,
    private readonly onChange: () => void,
  ) {
    this.invoke = invoke;
  }

  /**
   * `invoke`, or, if the host's own says it is not supported (marimo 0.26 hands views an
   * `experimental.invoke` that only throws), the same command over custom messages.
   */
  private async send(intent: Intent, signal: AbortSignal): Promise<[unknown, DataView[]]> {
    try {
      return await this.invoke(COMMAND, intent, { signal });
    } catch (err) {
      if (this.invoke === this.fallback || !/not supported/i.test(String(err))) throw err;
      this.invoke = this.fallback;
      return await this.invoke(COMMAND, intent, { signal });
    }
  }

  get pending(): number {
    return this.pendingCount;
  }

  /** Sends one intent; resolves with the kernel's reply (an error reply is not a rejection). */
  async call(intent: Intent): Promise<Answer> {
    this.pendingCount++;
    this.onChange();
    const timeout = AbortSignal.timeout(TIMEOUT_MS[intent.type] ?? DEFAULT_TIMEOUT_MS);
    const signal = AbortSignal.any([timeout, this.aborts.signal]);
    try {
      const [response, buffers] = await this.send(intent, signal);
      const reply = parseReply(response) ?? {
        type: "error",
        id: intent.id,
        message: "the kernel's answer was not understood",
      };
      return { reply, buffers };
    } catch (err) {
      const message = timeout.aborted
        ? `the kernel did not answer the ${intent.type} within ${Math.round((TIMEOUT_MS[intent.type] ?? DEFAULT_TIMEOUT_MS) / 1000)} s (is it busy or stopped?)`
        : `the ${intent.type} did not reach the kernel (${String(err)})`;
      return { reply: { type: "error", id: intent.id, message }, buffers: [] };
    } finally {
      this.pendingCount--;
      if (!this.aborts.signal.aborted) this.onChange();
    }
  }

  dispose(): void {
    this.aborts.abort();
  }
}
