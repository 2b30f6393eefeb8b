// §4.1 Tracking off the page's thread: decodes the sequence, tracks it a slice of time at a time
// with the wasm TrackJob and posts the share done after each slice (the page's watchdog takes a
// worker silent for long for dead), then the track. The page cancels by ending the worker; a
// failure (or a panic in the wasm) comes back as a message.
import { load, type Flavour } from "../wasm";

export interface TrackRequest {
  files: Uint8Array[];
  init: string;
  mode: "robust" | "paper" | "figure";
  radius: number;
  /** 0 for a fresh track, else the corrected frame (with its joints and the track before it). */
  from: number;
  joints: number[];
  track: string;
  /** The wasm package the page has (any draws no frames here). */
  flavour: Flavour;
}

export type TrackReply = { progress: number } | { done: string } | { error: string };

const reply = (m: TrackReply) => postMessage(m);

/** How long the worker tracks between two progress messages. */
const SLICE_MS = 150;

self.onmessage = async (ev: MessageEvent<TrackRequest>) => {
  const r = ev.data;
  try {
    const wasm = await load(r.flavour);
    const job = new wasm.TrackJob(r.files, r.init, r.mode, r.radius, r.from, new Float32Array(r.joints), r.track);
    let done = 0;
    while (done < 1) {
      const slice = performance.now();
      do done = job.step(1);
      while (done < 1 && performance.now() - slice < SLICE_MS);
      reply({ progress: done });
      // The worker's own turn between slices: it stays answerable.
      await new Promise((go) => setTimeout(go, 0));
    }
    reply({ done: job.result() });
    job.free();
  } catch (e) {
    reply({ error: e instanceof Error ? e.message : String(e) });
  }
};
