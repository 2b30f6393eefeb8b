// The footer and the canvas corner: the message line, the hint for the current tool, the status
// line (mesh, rig, Stage 2), the renderer badge and the area readout that teachers point at.
import type { Store } from "../store";
import { byId } from "./dom";

function count(n: number, one: string): string {
  return `${n} ${one}${n === 1 ? "" : "s"}`;
}

/** How the character was told from its background, in the user's words. */
function sourceText(source: string): string {
  return source === "paper" ? "drawing on paper: the sheet and the table are background" : source;
}

export function statusPanel(store: Store): void {
  const message = byId<HTMLElement>("message");
  const hint = byId<HTMLElement>("hint");
  const status = byId<HTMLElement>("status");
  const area = byId<HTMLElement>("area");
  const badge = byId<HTMLElement>("renderer");
  store.subscribe((s) => {
    message.hidden = s.message === null;
    message.textContent = s.message ?? "";
    hint.textContent = s.hint;
    badge.textContent = s.backend || "no renderer";
    const st = s.stats;
    const sum = s.summary;
    if (!st) return;
    status.classList.toggle("busy", s.busy !== null);
    if (s.busy) {
      status.textContent = s.busy;
      status.title = s.busy;
      return;
    }
    const parts = [`${s.label}: ${st.vertices} vertices · ${st.triangles} triangles · built in ${st.build_ms.toFixed(1)} ms (${sourceText(st.mask_source)})`];
    if (st.components > 1) parts.push(`kept the largest of ${st.components} pieces`);
    if (sum && sum.joints > 0) parts.push(`${count(sum.joints, "joint")} · ${count(sum.bones, "bone")}`);
    if (sum?.rigged && sum.posed) {
      // A frame between or beyond the keys shows their solved shapes blended: nothing is solved.
      const blended = sum.stage2_iterations === 0 && sum.keys.length > 0 && !sum.keyed;
      parts.push(
        blended
          ? "Stage 2: the keys' solved shapes, in-betweened"
          : `Stage 2: ${sum.stage2_iterations} iterations on ${sum.unknowns} joint-area vertices`,
      );
      if (sum.inverted_triangles > 0) parts.push(`${sum.inverted_triangles} folded triangles`);
      if (sum.overlaps > 0) parts.push(`parts overlap (Depth tool)`);
    }
    status.textContent = parts.join(" · ");
    status.title = status.textContent;
    if (sum?.rigged) {
      const pct = sum.area_ratio * 100;
      area.hidden = false;
      area.textContent = `Area ${pct.toFixed(1)}%${sum.preserve_area ? "" : " (not kept)"}`;
      area.classList.toggle("off", Math.abs(pct - 100) > 2);
    } else {
      area.hidden = true;
    }
  });
}
