// What is shown (texture, wireframe, silhouette, curve skeleton, regions, needles, rig) and the
// squash-and-stretch switch: area preservation on or off (paper Fig. 3).
import type { ViewOptions } from "../engine";
import type { Store } from "../store";
import { byId } from "./dom";

export function viewPanel(store: Store, setView: (v: ViewOptions) => void, setPreserve: (on: boolean) => void): void {
  const keys: (keyof ViewOptions)[] = ["texture", "wireframe", "silhouette", "skeleton", "regions", "needles", "rig"];
  for (const k of keys) {
    const box = byId<HTMLInputElement>(`show-${k}`);
    box.checked = store.state.view[k];
    box.addEventListener("change", () => {
      const view = { ...store.state.view, [k]: box.checked };
      store.set({ view });
      setView(view);
    });
  }
  const preserve = byId<HTMLInputElement>("preserve-area");
  preserve.addEventListener("change", () => setPreserve(preserve.checked));
  store.subscribe((s) => {
    if (s.summary) preserve.checked = s.summary.preserve_area;
  });
}
