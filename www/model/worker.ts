// §3.1–3.2 The template model off the page's thread: decodes a picture and builds its model
// (mask, silhouette, mesh, curve skeleton) with the wasm Modeller, and answers with the model as
// JSON (and, for a newly opened picture, its pixels). The page supersedes a job by ending the
// worker; a failure, or a panic in the wasm, comes back as an error message.
import type { Modeller } from "../../pkg/skelanim.js";
import type { ModelParams } from "../api/ModelParams";
import { load, type Flavour, type Wasm } from "../wasm";

export type ModelRequest =
  /** Which wasm package to load: the page's (sent first, as soon as the worker starts). */
  | { kind: "load"; flavour: Flavour }
  | { kind: "open"; bytes: Uint8Array }
  | { kind: "picture"; rgba: Uint8Array; width: number; height: number }
  | { kind: "build"; params: ModelParams; strokes: string };

export type ModelReply =
  | { opened: { model: string; rgba: Uint8Array; width: number; height: number } }
  | { built: string }
  | { held: true }
  | { error: string; fatal?: boolean };

// Loaded as soon as the worker starts (the page starts it early), so the first picture does
// not wait for the wasm to compile.
let loadAs: (flavour: Flavour) => void = () => {};
let wasm: Wasm | null = null;
const ready: Promise<Modeller> = new Promise<Flavour>((go) => (loadAs = go))
  .then(load)
  .then((m) => {
    wasm = m;
    return new m.Modeller();
  });

self.onmessage = async (ev: MessageEvent<ModelRequest>) => {
  const r = ev.data;
  if (r.kind === "load") return loadAs(r.flavour);
  const reply = (m: ModelReply, transfer: Transferable[] = []) => postMessage(m, { transfer });
  try {
    const modeller = await ready;
    if (r.kind === "open") {
      const model = modeller.open(r.bytes);
      const rgba = modeller.rgba();
      reply({ opened: { model, rgba, width: modeller.width(), height: modeller.height() } }, [rgba.buffer]);
    } else if (r.kind === "picture") {
      modeller.set_picture(r.rgba, r.width, r.height);
      reply({ held: true });
    } else {
      reply({ built: modeller.build(r.params, r.strokes) });
    }
  } catch (e) {
    // A panic (recorded by the wasm's hook) or any other trap leaves the instance unusable: the
    // page starts a fresh worker.
    const fatal = e instanceof WebAssembly.RuntimeError || wasm?.panicked() !== undefined;
    reply({ error: e instanceof Error ? e.message : String(e), fatal });
  }
};
