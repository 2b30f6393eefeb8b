// Background fixing: click the background to key out that colour (for pictures whose alpha
// does not separate the character, or whose border colour is not the background).
import type { Tool } from "./tool";

export const eyedropperTool: Tool = {
  id: "eyedropper",
  label: "Pick background",
  key: "i",
  mode: "rig",
  hint: () => "Click the picture's background to key out that colour; set the tolerance with the slider.",
  down(p, ctx) {
    const c = ctx.engine.colourAt(p.image[0], p.image[1]);
    if (!c) {
      ctx.store.set({ hint: "Click on the picture itself, on its background." });
      return;
    }
    ctx.setMask({ mode: "key", colour: c });
  },
  move() {},
  up() {},
  cancel() {},
};
