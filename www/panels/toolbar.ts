// The toolbar: one button per pointer tool (its shortcut in the tooltip), Auto rig, Undo/Redo
// with what they would undo, Reset pose, and the drag tool's radius.
import type { Store } from "../store";
import { tools } from "../tools";
import { byId } from "./dom";

export interface ToolbarActions {
  pick(id: (typeof tools)[number]["id"]): void;
  autoRig(): void;
  undo(): void;
  redo(): void;
  resetPose(): void;
}

export function toolbar(store: Store, act: ToolbarActions): void {
  const rig = byId<HTMLElement>("rig-tools");
  const pose = byId<HTMLElement>("pose-tools");
  const buttons = new Map<string, HTMLButtonElement>();
  // The eyedropper and the mask brushes live in the Picture panel.
  for (const t of tools.filter((t) => !["eyedropper", "brush", "eraser"].includes(t.id))) {
    const b = document.createElement("button");
    b.className = "tool";
    b.id = `tool-${t.id}`;
    b.textContent = t.label;
    b.title = `${t.label} (${t.key.toUpperCase()})`;
    b.addEventListener("click", () => act.pick(t.id));
    (t.mode === "rig" ? rig : pose).insertBefore(b, byId(t.mode === "rig" ? "part-chooser" : "reset-pose"));
    buttons.set(t.id, b);
  }
  byId("auto-rig").addEventListener("click", act.autoRig);
  byId("reset-pose").addEventListener("click", act.resetPose);
  const undo = byId<HTMLButtonElement>("undo");
  const redo = byId<HTMLButtonElement>("redo");
  undo.addEventListener("click", act.undo);
  redo.addEventListener("click", act.redo);
  const radius = byId<HTMLInputElement>("drag-radius");
  radius.addEventListener("change", () => {
    const r = Number(radius.value);
    store.set({ dragRadius: Number.isFinite(r) ? Math.min(400, Math.max(0, r)) : 30 });
  });
  store.subscribe((s) => {
    for (const [id, b] of buttons) b.setAttribute("aria-pressed", String(id === s.tool));
    const sum = s.summary;
    undo.disabled = !sum?.undo;
    redo.disabled = !sum?.redo;
    undo.title = sum?.undo ? `Undo “${sum.undo}” (Ctrl+Z)` : "Nothing to undo (Ctrl+Z)";
    redo.title = sum?.redo ? `Redo “${sum.redo}” (Ctrl+Shift+Z or Ctrl+Y)` : "Nothing to redo";
    const rigged = sum?.rigged ?? false;
    for (const id of ["pose", "sketch", "depth", "curve", "drag"]) {
      const b = buttons.get(id);
      if (b) b.disabled = !rigged;
    }
    // Reset pose removes the key at this frame: nothing to reset elsewhere.
    byId<HTMLButtonElement>("reset-pose").disabled = !(sum?.keyed ?? false);
  });
}
