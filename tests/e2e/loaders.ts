// How game engines read a sprite sheet's atlas, written down from their published loader rules,
// so a test can ask of our atlas what each engine would find in it:
// - Phaser 3's atlas loader (`Textures.Parsers.JSONHash`): every key of `frames` is a frame,
//   cut from `frame` {x, y, w, h};
// - Phaser 3's `AnimationManager.createFromAseprite`: each of `meta.frameTags` becomes an
//   animation of the frames keyed `String(i)` for i from `from` to `to`, each lasting its
//   `duration`, yoyo when `direction` is "pingpong";
// - Phaser 3's sprite-sheet loader (`Textures.Parsers.SpriteSheet`): a grid of `frameWidth` ×
//   `frameHeight` cells from `margin`, `spacing` apart;
// - PixiJS 8's `Spritesheet`: a texture per key of `frames` (its `frame`, `rotated` swapping the
//   sides, `sourceSize` when `trimmed`), `meta.scale` as a number, and an animation per key of
//   the top-level `animations`, the listed frames' textures in order.

export interface Rect {
  x: number;
  y: number;
  w: number;
  h: number;
}

// eslint-disable-next-line @typescript-eslint/no-explicit-any
type Atlas = any;

/** The frames Phaser's JSONHash atlas parser makes, by name. */
export function phaserAtlas(atlas: Atlas): Map<string, Rect> {
  const out = new Map<string, Rect>();
  if (!atlas.frames || Array.isArray(atlas.frames)) throw new Error("Phaser's JSONHash parser needs a frames object");
  for (const key of Object.keys(atlas.frames)) {
    const src = atlas.frames[key];
    if (!src.frame) throw new Error(`frame ${key} has no frame rectangle`);
    out.set(key, { x: src.frame.x, y: src.frame.y, w: src.frame.w, h: src.frame.h });
  }
  return out;
}

export interface PhaserAnimation {
  key: string;
  frames: { frame: string; duration: number }[];
  duration: number;
  yoyo: boolean;
}

/** The animations `createFromAseprite` makes; every frame it names must be in the texture. */
export function phaserAseprite(atlas: Atlas, texture: Map<string, Rect>): PhaserAnimation[] {
  const out: PhaserAnimation[] = [];
  for (const tag of atlas.meta?.frameTags ?? []) {
    if (!tag.name) continue;
    const frames = [];
    let total = 0;
    for (let i = tag.from ?? 0; i <= (tag.to ?? 0); i++) {
      const key = i.toString();
      const frame = atlas.frames[key];
      if (!frame) continue;
      if (!texture.has(key)) throw new Error(`Phaser: frame "${key}" not found in the texture`);
      const duration = frame.duration ?? Number.MAX_SAFE_INTEGER;
      frames.push({ frame: key, duration });
      total += duration;
    }
    out.push({ key: tag.name, frames, duration: total, yoyo: tag.direction === "pingpong" });
  }
  return out;
}

/** The cells Phaser's sprite-sheet parser cuts from a `width` × `height` image. */
export function phaserGrid(grid: { frameWidth: number; frameHeight: number; margin: number; spacing: number }, width: number, height: number): Rect[] {
  const { frameWidth: fw, frameHeight: fh, margin, spacing } = grid;
  const row = Math.floor((width - margin + spacing) / (fw + spacing));
  const column = Math.floor((height - margin + spacing) / (fh + spacing));
  const out = [];
  for (let y = 0; y < column; y++) {
    for (let x = 0; x < row; x++) out.push({ x: margin + x * (fw + spacing), y: margin + y * (fh + spacing), w: fw, h: fh });
  }
  return out;
}

export interface PixiSheet {
  textures: Map<string, { frame: Rect; orig: { w: number; h: number } }>;
  animations: Map<string, Rect[]>;
  scale: number;
}

/** What PixiJS 8's `Spritesheet.parse` makes of the atlas. */
export function pixiSpritesheet(atlas: Atlas): PixiSheet {
  const scale = parseFloat(atlas.meta?.scale ?? "1");
  if (!Number.isFinite(scale) || scale <= 0) throw new Error("PixiJS: meta.scale is not a number");
  const textures = new Map<string, { frame: Rect; orig: { w: number; h: number } }>();
  for (const key of Object.keys(atlas.frames ?? {})) {
    const data = atlas.frames[key];
    const rect = data.frame;
    if (!rect) continue;
    const frame = data.rotated ? { x: rect.x, y: rect.y, w: rect.h, h: rect.w } : { ...rect };
    const orig = data.trimmed && data.sourceSize ? data.sourceSize : { w: rect.w, h: rect.h };
    textures.set(key, { frame, orig });
  }
  const animations = new Map<string, Rect[]>();
  for (const name of Object.keys(atlas.animations ?? {})) {
    animations.set(
      name,
      atlas.animations[name].map((frameName: string) => {
        const t = textures.get(frameName);
        if (!t) throw new Error(`PixiJS: animation ${name} names frame "${frameName}", which the sheet lacks`);
        return t.frame;
      }),
    );
  }
  return { textures, animations, scale };
}
