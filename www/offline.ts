// The page offline and installable (issue 30): registers the service worker the build writes
// (sw.js, which precaches the build's files), and asks it to keep the wasm the page loaded (only
// one of the two packages is ever downloaded: `wasm.ts`), so that after one visit the page opens,
// edits and exports with no network. The dev server has no sw.js and registers nothing.
export function keepOffline(): void {
  const dev = document.querySelector('script[src="/@vite/client"]') !== null;
  if (dev || !("serviceWorker" in navigator)) return;
  navigator.serviceWorker
    .register(new URL("sw.js", document.baseURI), { scope: "./" })
    .then(() => keepWasm())
    .then(() => {
      document.body.dataset.offline = "1";
    })
    .catch((e: unknown) => console.info(`the page will not work offline: ${e instanceof Error ? e.message : String(e)}`));
}

/** Asks the service worker to cache every wasm file the page has loaded (again after the
 * document moved to the other package). */
export async function keepWasm(): Promise<void> {
  if (!("serviceWorker" in navigator)) return;
  // None on the dev server; a registration not yet active is waited for.
  if (!(await navigator.serviceWorker.getRegistration())) return;
  const worker = (await navigator.serviceWorker.ready).active;
  if (!worker) return;
  const keep = performance
    .getEntriesByType("resource")
    .map((e) => e.name)
    .filter((u) => new URL(u).pathname.endsWith(".wasm"));
  const channel = new MessageChannel();
  const answer = new Promise<{ kept?: number; error?: string }>((done) => (channel.port1.onmessage = (ev) => done(ev.data as { kept?: number; error?: string })));
  worker.postMessage({ keep }, [channel.port2]);
  const r = await answer;
  if (r.error) throw new Error(r.error);
}
