// The page offline (issue 30): precaches every file of one build on install and answers from
// that cache first, so after one visit the page opens, edits and exports with no network. The
// build prepends BUILD (a hash of its files) and FILES; a new build is a new service worker, which
// takes over once no tab runs the old one, so a page never mixes two builds' files.
const CACHE = `skelanim-${BUILD}`;

self.addEventListener("install", (event) => {
  event.waitUntil(caches.open(CACHE).then((cache) => cache.addAll(FILES)));
});

self.addEventListener("activate", (event) => {
  event.waitUntil(
    (async () => {
      for (const key of await caches.keys()) {
        if (key.startsWith("skelanim-") && key !== CACHE) await caches.delete(key);
      }
      await self.clients.claim();
    })(),
  );
});

self.addEventListener("fetch", (event) => {
  const request = event.request;
  const url = new URL(request.url);
  if (request.method !== "GET" || url.origin !== self.location.origin) return;
  event.respondWith(
    (async () => {
      const cache = await caches.open(CACHE);
      // Every page address (with its query, such as ?test) is the one page.
      const key = request.mode === "navigate" && !url.pathname.endsWith("bench.html") ? "./" : request;
      // A server may answer with Vary: Origin, and module scripts are asked for with an Origin
      // the precaching did not send: one build's files are the same whoever asks.
      const hit = await cache.match(key, { ignoreSearch: request.mode === "navigate", ignoreVary: true });
      return hit ?? fetch(request);
    })(),
  );
});
