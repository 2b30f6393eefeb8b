// The timeline (§3.5): a strip of frames with the keys marked, the current frame, Set key and
// Delete key, each segment's timing, the frame rate and length, playback (loop, ping-pong or
// once; Space plays and pauses), and onion skins. Keys are dragged along the strip to move
// them (Alt copies). Frames between keys show the in-betweens the document computes.
import type { Ease, Playback as LoopMode } from "../engine";
import type { Store } from "../store";
import { byId } from "./dom";

export interface TimelineActions {
  goTo(frame: number): void;
  setKey(): void;
  deleteKey(frame: number): void;
  moveKey(from: number, to: number, copy: boolean): void;
  setEase(frame: number, ease: Ease): void;
  setTimeline(fps: number, length: number, playback: LoopMode): void;
  setOnion(count: number): void;
}

export type { LoopMode };

/** The frame after `frame` in playback, and the direction to go on in (1 or −1); null stops. */
export function nextFrame(frame: number, dir: number, length: number, mode: LoopMode): [number, number] | null {
  if (length <= 1) return mode === "once" ? null : [0, dir];
  const n = frame + dir;
  if (n >= 0 && n < length) return [n, dir];
  if (mode === "once") return null;
  if (mode === "loop") return [dir > 0 ? 0 : length - 1, dir];
  return [frame - dir, -dir];
}

export interface Playback {
  toggle(): void;
  step(delta: number): void;
  playing(): boolean;
}

export function timelinePanel(store: Store, act: TimelineActions): Playback {
  const strip = byId<HTMLElement>("frames");
  const play = byId<HTMLButtonElement>("play");
  const ease = byId<HTMLSelectElement>("ease");
  const fps = byId<HTMLInputElement>("fps");
  const length = byId<HTMLInputElement>("length");
  const loop = byId<HTMLSelectElement>("loop");
  const onion = byId<HTMLInputElement>("onion");
  const onionCount = byId<HTMLInputElement>("onion-count");
  const readout = byId<HTMLElement>("frame-readout");
  let cells: HTMLElement[] = [];
  let timer: number | null = null;
  let dir = 1;
  let last = 0;

  const summary = () => store.state.summary;
  const frame = () => Number(summary()?.frame ?? 0);
  const frames = () => summary()?.timeline.length ?? 24;

  /** The key a segment's timing belongs to: the one at or before the current frame. */
  const segmentKey = (): number | null => {
    const keys = (summary()?.keys ?? []).map(Number);
    const before = keys.filter((k) => k <= frame());
    return before.length ? before[before.length - 1] : null;
  };

  const stop = () => {
    if (timer !== null) cancelAnimationFrame(timer);
    timer = null;
    play.textContent = "▶ Play";
    play.setAttribute("aria-pressed", "false");
    document.body.dataset.playing = "0";
  };
  // Frames follow the clock, not the animation frames: after a slow frame playback skips ahead
  // to where the clock says it should be, so the animation keeps its speed.
  let steps = 0;
  const tick = (now: number) => {
    const s = summary();
    if (!s) return stop();
    const due = Math.floor((now - last) / (1000 / (s.timeline.fps || 12)));
    if (due > steps) {
      let f = frame();
      for (; steps < due; steps++) {
        const next = nextFrame(f, dir, s.timeline.length, s.timeline.playback);
        if (!next) {
          act.goTo(f);
          return stop();
        }
        [f, dir] = next;
      }
      act.goTo(f);
    }
    timer = requestAnimationFrame(tick);
  };
  const playback: Playback = {
    toggle() {
      if (timer !== null) return stop();
      if ((summary()?.keys.length ?? 0) === 0) {
        store.set({ message: "Set a key or two first: pose the character, press Set key (K), go to another frame and pose again." });
        return;
      }
      dir = 1;
      steps = 0;
      last = performance.now();
      play.textContent = "❚❚ Pause";
      play.setAttribute("aria-pressed", "true");
      document.body.dataset.playing = "1";
      timer = requestAnimationFrame(tick);
    },
    step(delta) {
      stop();
      act.goTo(Math.min(frames() - 1, Math.max(0, frame() + delta)));
    },
    playing: () => timer !== null,
  };

  play.addEventListener("click", () => playback.toggle());
  byId("prev-frame").addEventListener("click", () => playback.step(-1));
  byId("next-frame").addEventListener("click", () => playback.step(1));
  byId("set-key").addEventListener("click", () => act.setKey());
  byId("delete-key").addEventListener("click", () => act.deleteKey(frame()));
  ease.addEventListener("change", () => {
    const k = segmentKey();
    if (k !== null) act.setEase(k, ease.value as Ease);
  });
  const settings = () => {
    const f = Number(fps.value);
    const n = Math.round(Number(length.value));
    act.setTimeline(Number.isFinite(f) ? f : 12, Number.isFinite(n) ? n : 24, loop.value as LoopMode);
  };
  fps.addEventListener("change", settings);
  length.addEventListener("change", settings);
  // Saved with the project: every export plays as the timeline does.
  loop.addEventListener("change", settings);
  const onionChanged = () => {
    const n = Math.min(5, Math.max(1, Math.round(Number(onionCount.value)) || 1));
    act.setOnion(onion.checked ? n : 0);
  };
  onion.addEventListener("change", onionChanged);
  onionCount.addEventListener("change", onionChanged);

  // Click a frame to go there; drag a key to another frame to move it (Alt copies it).
  let dragFrom: number | null = null;
  const cellAt = (x: number, y: number): number | null => {
    const el = document.elementFromPoint(x, y);
    const f = el instanceof HTMLElement ? el.dataset.frame : undefined;
    return f === undefined ? null : Number(f);
  };
  // Pressing elsewhere on the strip scrubs: the frame under the pointer is shown as it moves.
  let scrubbing = false;
  strip.addEventListener("pointerdown", (e) => {
    const f = cellAt(e.clientX, e.clientY);
    if (f === null) return;
    stop();
    const keys = (summary()?.keys ?? []).map(Number);
    dragFrom = keys.includes(f) ? f : null;
    scrubbing = dragFrom === null;
    strip.setPointerCapture(e.pointerId);
    act.goTo(f);
  });
  strip.addEventListener("pointermove", (e) => {
    if (!scrubbing) return;
    const f = cellAt(e.clientX, e.clientY);
    if (f !== null && f !== frame()) act.goTo(f);
  });
  strip.addEventListener("pointercancel", () => {
    scrubbing = false;
    dragFrom = null;
  });
  strip.addEventListener("pointerup", (e) => {
    scrubbing = false;
    const from = dragFrom;
    dragFrom = null;
    if (from === null) return;
    const to = cellAt(e.clientX, e.clientY);
    if (to !== null && to !== from) {
      act.moveKey(from, to, e.altKey);
      act.goTo(to);
    }
  });

  const build = (n: number) => {
    strip.replaceChildren();
    cells = [];
    for (let f = 0; f < n; f++) {
      const c = document.createElement("div");
      c.className = "frame";
      c.dataset.frame = String(f);
      c.setAttribute("role", "option");
      c.title = `Frame ${f}`;
      if (f % 5 === 0) c.textContent = String(f);
      strip.append(c);
      cells.push(c);
    }
  };

  store.subscribe((s) => {
    const sum = s.summary;
    if (!sum) return;
    const n = sum.timeline.length;
    if (cells.length !== n) build(n);
    const keys = new Set(sum.keys.map(Number));
    const current = Number(sum.frame);
    const first = sum.keys.length ? Number(sum.keys[0]) : 0;
    const lastKey = sum.keys.length ? Number(sum.keys[sum.keys.length - 1]) : 0;
    cells.forEach((c, f) => {
      c.classList.toggle("key", keys.has(f));
      c.classList.toggle("between", !keys.has(f) && f > first && f < lastKey);
      c.classList.toggle("current", f === current);
      c.setAttribute("aria-selected", String(f === current));
    });
    cells[current]?.scrollIntoView({ block: "nearest", inline: "nearest" });
    const seconds = current / (sum.timeline.fps || 12);
    const what = sum.keyed ? "key" : sum.keys.length > 1 && current > first && current < lastKey ? "in-between" : sum.keys.length ? "held" : "no keys";
    readout.textContent = `Frame ${current} / ${n - 1} · ${seconds.toFixed(2)} s · ${what}`;
    const k = segmentKey();
    const i = k === null ? -1 : sum.keys.map(Number).indexOf(k);
    ease.disabled = i < 0 || i === sum.keys.length - 1;
    if (i >= 0) ease.value = sum.eases[i] ?? "linear";
    byId<HTMLButtonElement>("set-key").disabled = !sum.rigged || sum.keyed;
    byId<HTMLButtonElement>("delete-key").disabled = !sum.keyed;
    if (document.activeElement !== fps) fps.value = String(sum.timeline.fps);
    if (document.activeElement !== length) length.value = String(n);
    loop.value = sum.timeline.playback;
  });
  return playback;
}
