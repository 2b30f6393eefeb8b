// The page offline (issue 30): precaches every file of one build on install and answers from
// that cache first, so after one visit the page opens, edits and exports with no network. The
// build prepends BUILD (a hash of its files), FILES and WASM; a new build is a new service
// worker, which takes over once no tab runs the old one, so a page never mixes two builds' files.
// Of the two wasm packages (www/wasm.ts) only the one the page loaded is kept (when the page asks,
// or when it is fetched through this worker): the other is never downloaded for nothing.
const CACHE = `skelanim-${BUILD}`;
/** The wasm packages' addresses, without a query. */
const WASM_URLS = new Set(WASM.map((f) => new URL(f, self.location.href).href));

self.addEventListener("install", (event) => {
  event.waitUntil(caches.open(CACHE).then((cache) => cache.addAll(FILES)));
});

// { keep: [urls] }: the wasm files the page loaded, cached; answered on the message's port.
self.addEventListener("message", (event) => {
  const keep = (event.data && event.data.keep) || [];
  const port = event.ports[0];
  const wanted = keep.map((u) => new URL(u, self.location.href)).map((u) => u.origin + u.pathname).filter((u) => WASM_URLS.has(u));
  event.waitUntil(
    caches
      .open(CACHE)
      .then((cache) => cache.addAll(wanted))
      .then(
        () => port && port.postMessage({ kept: wanted.length }),
        (e) => port && port.postMessage({ error: String(e) }),
      ),
  );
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
      if (hit) return hit;
      const answer = await fetch(request);
      // A wasm package the page (or a worker) loads is kept too, as when the page asks.
      if (answer.ok && WASM_URLS.has(url.origin + url.pathname)) {
        await cache.put(url.origin + url.pathname, answer.clone());
      }
      return answer;
    })(),
  );
});
