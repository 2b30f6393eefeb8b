import { defineConfig } from "vite";
import { contentSecurityPolicy, offline } from "./build/plugins.ts";

// The page is index.html at the root; bench.html is the wasm timing page. The wasm package is
// built into pkg/ by wasm-pack. Both servers listen on loopback only.
export default defineConfig({
  server: { host: "127.0.0.1", port: 5173, strictPort: true },
  preview: { host: "127.0.0.1", port: 4173, strictPort: true },
  // The capture worker loads the wasm package as a module, as the page does.
  worker: { format: "es" },
  plugins: [contentSecurityPolicy(), offline("public")],
  build: {
    outDir: "dist",
    target: "es2022",
    rollupOptions: { input: { main: "index.html", bench: "bench.html" } },
  },
});
