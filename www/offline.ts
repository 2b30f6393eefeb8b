// The page offline and installable (issue 30): registers the service worker the build writes
// (sw.js, which precaches every file of the build), so that after one visit the page opens, edits
// and exports with no network. The dev server has no sw.js and registers nothing.
export function keepOffline(): void {
  const dev = document.querySelector('script[src="/@vite/client"]') !== null;
  if (dev || !("serviceWorker" in navigator)) return;
  navigator.serviceWorker
    .register(new URL("sw.js", document.baseURI), { scope: "./" })
    .then(() => {
      document.body.dataset.offline = "1";
    })
    .catch((e: unknown) => console.info(`the page will not work offline: ${e instanceof Error ? e.message : String(e)}`));
}
