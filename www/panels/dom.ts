// Looking up the page's elements once, with a clear error if the markup lacks one.
export function byId<T extends HTMLElement>(id: string): T {
  const el = document.getElementById(id);
  if (!el) throw new Error(`the page is missing #${id}`);
  return el as T;
}

/** How long (ms) a worker may stay silent before it is taken for dead: `fallback`, or what the
 * browser tests ask for with `?test&watchdog=MS`. */
export function watchdogMs(fallback: number): number {
  const search = new URLSearchParams(location.search);
  return (search.has("test") && Number(search.get("watchdog"))) || fallback;
}

export function errorText(e: unknown): string {
  return e instanceof Error ? e.message : String(e);
}

/** Hands the browser a file to download. */
export function download(name: string, data: Uint8Array | string, type: string): void {
  const part: BlobPart = typeof data === "string" ? data : new Uint8Array(data);
  const url = URL.createObjectURL(new Blob([part], { type }));
  const a = document.createElement("a");
  a.href = url;
  a.download = name;
  document.body.append(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(url), 30_000);
}
