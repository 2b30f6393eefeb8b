// Which of the two wasm packages the page and its workers load (issue 30). `pkg-webgpu/` is built
// without wgpu's WebGL2 backend, whose shader translator, validation and GL layer are nearly half
// of `pkg/`: a browser that offers a WebGPU adapter gets the small one; any other gets `pkg/`,
// which draws with WebGPU or WebGL2. Both have the same calls, so the rest of the page does not
// know which it has. A page on the small one that loses WebGPU moves its document to `pkg/`
// (`Engine`); its workers keep the package they started with, which needs no renderer.
import type * as Package from "../pkg/skelanim.js";

export type Wasm = typeof Package;
/** "webgpu": the WebGPU-only package; "full": the one that also draws with WebGL2. */
export type Flavour = "webgpu" | "full";

const loading = new Map<Flavour, Promise<Wasm>>();

/** The package, compiled and started (once a page or worker). */
export function load(flavour: Flavour): Promise<Wasm> {
  let p = loading.get(flavour);
  if (!p) {
    p = (async () => {
      const m = (flavour === "webgpu" ? await import("../pkg-webgpu/skelanim.js") : await import("../pkg/skelanim.js")) as unknown as Wasm;
      await m.default();
      return m;
    })();
    // A package that failed to load may be asked for again (the network came back).
    p.catch(() => loading.delete(flavour));
    loading.set(flavour, p);
  }
  return p;
}

interface Gpu {
  requestAdapter(): Promise<unknown>;
}

let chosen: Promise<Flavour> | null = null;

/** How long the page waits for the browser to say whether it has a WebGPU adapter (ms): a
 * browser that does not answer gets the package that can draw either way. */
const ADAPTER_MS = 3000;

/** The page's package: the WebGPU-only one where the browser offers an adapter. Asked once; the
 * renderer asks for its own adapter again, and falls back to `pkg/` if that one fails. */
export function choose(): Promise<Flavour> {
  chosen ??= (async (): Promise<Flavour> => {
    const gpu = (navigator as Navigator & { gpu?: Gpu }).gpu;
    if (!gpu) return "full";
    const silent = new Promise<null>((done) => setTimeout(() => done(null), ADAPTER_MS));
    try {
      if (await Promise.race([gpu.requestAdapter(), silent])) return "webgpu";
    } catch {
      // A browser that throws instead of answering null has no adapter to give either.
    }
    return "full";
  })();
  return chosen;
}
