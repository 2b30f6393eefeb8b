// The panel shown when the wasm handle had to be given up after an internal error: the page stays
// usable enough to say so and offers a reload.
import { byId } from "./dom";

export function showBanner(text: string): void {
  const banner = byId<HTMLElement>("banner");
  byId<HTMLElement>("banner-text").textContent = text;
  banner.hidden = false;
  document.body.dataset.broken = "1";
}

export function bannerPanel(): void {
  byId("banner-reload").addEventListener("click", () => location.reload());
}
