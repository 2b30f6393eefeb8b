// The part chooser beside the Parts tool: shown while a chain is chosen, it names that chain
// (one undo step) and follows undo and rig edits (a chain that is gone is let go).
import type { Engine, Role } from "../engine";
import type { Store } from "../store";
import { chosenPart, forgetPart, roleNames } from "../tools/parts";
import { byId, errorText } from "./dom";

export function partsPanel(store: Store, engine: () => Engine | null, changed: () => void): void {
  const chooser = byId<HTMLElement>("part-chooser");
  const select = byId<HTMLSelectElement>("part-role");
  select.addEventListener("change", () => {
    const e = engine();
    const part = chosenPart();
    if (!e || !part) return;
    const role = select.value as Role | "";
    try {
      e.setChainRole(part.joints, role);
    } catch (err) {
      changed();
      store.set({ message: `Cannot name that part: ${errorText(err)}. Your work is kept.` });
      return;
    }
    part.role = role === "" ? null : role;
    changed();
    store.set({
      hint: role === "" ? "The chain has no part now." : `The chain is the ${roleNames[role].toLowerCase()} now. Undo (Ctrl+Z) takes it back.`,
    });
  });
  store.subscribe((s) => {
    let part = s.tool === "parts" ? chosenPart() : null;
    if (part) {
      // After an undo or a rig edit the chain may have another role, or be gone.
      const now = engine()?.parts().find((p) => p.joints.join() === part?.joints.join());
      if (now) part.role = now.role;
      else {
        forgetPart();
        part = null;
      }
    }
    if (s.tool !== "parts") forgetPart();
    chooser.hidden = !part;
    if (part) select.value = part.role ?? "";
  });
}
