// Rigging: click a bone to name the part its chain plays — head, spine, an arm, a leg, a tail —
// so that motions go onto the right limbs (roles, saved in rig.json). While this tool is on,
// every chain's name is written on it.
import type { Part, Role } from "../engine";
import type { Pointer, Tool, ToolContext } from "./tool";
import { byId } from "../panels/dom";

/** The chain being named (its joints), or null. */
let chosen: Part | null = null;

/** What the page calls each role. */
export const roleNames: Record<Role, string> = {
  head: "Head",
  spine: "Spine",
  arm_left: "Left arm",
  arm_right: "Right arm",
  leg_left: "Left leg",
  leg_right: "Right leg",
  leg_front_left: "Front left leg",
  leg_front_right: "Front right leg",
  leg_back_left: "Back left leg",
  leg_back_right: "Back right leg",
  tail: "Tail",
};

/** The chain being named, for the layer and the part chooser. */
export function chosenPart(): Part | null {
  return chosen;
}

/** Forgets the chain being named (another rig, another tool). */
export function forgetPart(): void {
  chosen = null;
}

export const partsTool: Tool = {
  id: "parts",
  label: "Parts",
  key: "t",
  mode: "rig",
  hint: (ctx) =>
    (ctx.store.state.summary?.rigged ?? false)
      ? "Click a bone to name its part (head, arm, leg, tail…): motions move the parts by name. Left and right are the character's own."
      : "Make a rig first (Auto rig, or Joint and Bone), then name its parts here.",
  down(p: Pointer, ctx: ToolContext) {
    chosen = ctx.engine.chainAt(p.image[0], p.image[1], ctx.pickRadius());
    if (!chosen) {
      ctx.store.set({ hint: "Click on a bone: its chain of bones is the part you name." });
    } else {
      const name = chosen.role ? roleNames[chosen.role] : "no part";
      ctx.store.set({ hint: `This chain is ${name === "no part" ? "not named yet" : `the ${name.toLowerCase()}`}: choose its part in the list above.` });
      byId<HTMLSelectElement>("part-role").focus();
    }
    ctx.redraw();
  },
  move() {},
  up() {},
  cancel(ctx) {
    chosen = null;
    ctx.redraw();
  },
};
