// Build-time parts of the page (issue 30): the Content-Security-Policy written into the built
// pages, and the service worker that keeps the page working offline, with the list of files of
// this build to precache.
import { createHash } from "node:crypto";
import { readFileSync, readdirSync } from "node:fs";
import type { Plugin } from "vite";

/** What the page may load and run: only its own files; wasm compiled from them; workers from its
 * own files or from blobs it made (the video encoder's helpers); pictures and videos it made. */
export const CSP = [
  "default-src 'self'",
  "script-src 'self' 'wasm-unsafe-eval'",
  "worker-src 'self' blob:",
  "img-src 'self' blob: data:",
  "media-src 'self' blob:",
  "style-src 'self'",
  "connect-src 'self'",
  "object-src 'none'",
  "base-uri 'none'",
  "form-action 'none'",
].join("; ");

/** The policy as a meta element in every built page (the dev server injects styles of its own). */
export function contentSecurityPolicy(): Plugin {
  return {
    name: "skelanim-csp",
    apply: "build",
    transformIndexHtml: () => [{ tag: "meta", attrs: { "http-equiv": "Content-Security-Policy", content: CSP }, injectTo: "head-prepend" }],
  };
}

/** Emits sw.js: build/sw.js with this build's files to precache, and its wasm files apart. */
export function offline(publicDir: string): Plugin {
  return {
    name: "skelanim-offline",
    apply: "build",
    generateBundle(_options, bundle) {
      const all = ["./", ...Object.keys(bundle).filter((f) => f !== "bench.html"), ...readdirSync(publicDir)].sort();
      // The wasm packages are cached when the page has loaded one (build/sw.js).
      const files = all.filter((f) => !f.endsWith(".wasm"));
      const wasm = all.filter((f) => f.endsWith(".wasm"));
      const hash = createHash("sha256");
      for (const [name, item] of Object.entries(bundle).sort(([a], [b]) => a.localeCompare(b))) {
        hash.update(name);
        hash.update(item.type === "chunk" ? item.code : typeof item.source === "string" ? item.source : Buffer.from(item.source));
      }
      for (const f of readdirSync(publicDir).sort()) hash.update(readFileSync(`${publicDir}/${f}`));
      const head = `const BUILD = ${JSON.stringify(hash.digest("hex").slice(0, 16))};\nconst FILES = ${JSON.stringify(files.map((f) => (f === "./" ? f : `./${f}`)))};\nconst WASM = ${JSON.stringify(wasm.map((f) => `./${f}`))};\n`;
      this.emitFile({ type: "asset", fileName: "sw.js", source: head + readFileSync("build/sw.js", "utf8") });
    },
  };
}
