// The page's side of the model worker: opening a picture and re-meshing (density, background,
// brush strokes) are built there, so the page keeps drawing and answering the pointer while a
// big photo is analysed; the document then only enters the finished model.
// - A newer picture wins: opening one ends whatever the worker was doing.
// - Re-meshes run one at a time. Settings coalesce (only the latest waiting one runs); brush
//   strokes queue, so none is lost. A result is entered only if the document is still as it was
//   when the build started; otherwise (an undo meanwhile) it is built again on the newer state.
// - Without workers (or after a worker fails to start) every job runs on the page's thread.
// - A worker that stops answering (it was ended by the browser, or died) is noticed by a
//   watchdog: it is replaced and the job asked once more of the new one, or the caller told.
import type { Engine, ModelParams } from "../engine";
import type { ModelReply, ModelRequest } from "./worker";
import { choose } from "../wasm";

/** A job the worker gave up because a newer one took its place. */
export class Superseded extends Error {
  constructor() {
    super("superseded by a newer request");
  }
}

export interface Opened {
  model: string;
  rgba: Uint8Array;
  width: number;
  height: number;
}

/** What a re-mesh is built on and what it becomes. */
export interface Remesh {
  /** Settings jobs of the same kind replace one another while waiting; strokes never do. */
  kind: "density" | "tolerance" | "mask" | "stroke";
  /** The settings and strokes to build, from the document as it is when the build starts. */
  target(e: Engine): { params: ModelParams; strokes: string };
  /** Enters the change (its model is offered first, so the document needs no build). */
  apply(e: Engine): void;
  /** Told once the change is in, or why it is not. */
  done(error: unknown): void;
}

interface Running {
  resolve(r: ModelReply): void;
}

export class Modelling {
  private worker: Worker | null = null;
  private running: Running | null = null;
  /** The picture serial whose pixels the worker holds (-1: none). */
  private held = -1;
  private queue: Remesh[] = [];
  private draining = false;
  /** Settles when the picture being opened is in (re-meshes wait for it). */
  private opening: Promise<void> = Promise.resolve();
  private release: () => void = () => {};
  /** Workers cannot be made here: every job runs on the page's thread. */
  private inline = typeof Worker === "undefined";

  /** Jobs whose worker stopped answering and were asked again of a new one. */
  restarts = 0;

  /**
   * @param silentMs how long a job may go unanswered before its worker is taken for dead (far
   *   longer than decoding and modelling the largest picture accepted takes)
   */
  constructor(
    private readonly engine: () => Engine | null,
    private readonly silentMs: number,
  ) {}

  /** Starts the worker (and its wasm) ahead of the first picture. */
  warm(): void {
    this.start();
  }

  /** Jobs waiting or running (the page shows that it is building). */
  get busy(): boolean {
    return this.running !== null || this.queue.length > 0;
  }

  private start(): Worker | null {
    if (this.inline) return null;
    if (this.worker) return this.worker;
    try {
      const w = new Worker(new URL("./worker.ts", import.meta.url), { type: "module" });
      void choose().then((flavour) => w.postMessage({ kind: "load", flavour } satisfies ModelRequest));
      w.onmessage = (ev: MessageEvent<ModelReply>) => {
        const r = this.running;
        this.running = null;
        if ("error" in ev.data && ev.data.fatal) this.stop();
        r?.resolve(ev.data);
      };
      w.onerror = (ev) => {
        ev.preventDefault();
        const r = this.running;
        this.stop();
        // A worker that cannot even load its module is given up for this page.
        this.inline = true;
        r?.resolve({ error: ev.message || "the model worker failed" });
      };
      this.worker = w;
      return w;
    } catch {
      this.inline = true;
      return null;
    }
  }

  /** Ends the worker and whatever it was doing (its caller is told it was superseded). */
  private stop(): void {
    this.worker?.terminate();
    this.worker = null;
    this.held = -1;
    const r = this.running;
    this.running = null;
    r?.resolve({ error: "", fatal: true });
  }

  private ask(req: ModelRequest, transfer: Transferable[] = [], again = true): Promise<ModelReply> | null {
    const w = this.start();
    if (!w) return null;
    return new Promise((resolve) => {
      const watchdog = window.setTimeout(() => {
        if (this.running !== job || this.worker !== w) return;
        // Taken for dead: a new worker, and a picture to open asked again of it (a build needs
        // the pixels the old worker held: its caller is told).
        this.running = null;
        this.stop();
        const retry = again && req.kind === "open" ? this.ask(req, [], false) : null;
        if (retry) {
          this.restarts++;
          void retry.then(resolve);
        } else {
          resolve({ error: "the model worker stopped answering and was restarted; try again" });
        }
      }, this.silentMs);
      const job: Running = {
        resolve: (r) => {
          window.clearTimeout(watchdog);
          resolve(r);
        },
      };
      this.running = job;
      w.postMessage(req, transfer);
    });
  }

  /**
   * Decodes and models a picture file off the page's thread. Null when there is no worker (the
   * caller opens it on the page's thread); rejects with `Superseded` when a newer picture came.
   */
  async open(bytes: Uint8Array): Promise<Opened | null> {
    // A newer picture wins: whatever was under way is for a picture that is going.
    if (this.running) this.stop();
    for (const job of this.queue.splice(0)) job.done(new Superseded());
    // Posted as a copy: the page keeps the file's bytes to save with the project.
    const asked = this.ask({ kind: "open", bytes });
    if (!asked) return null;
    // Re-meshes asked meanwhile wait until the page has entered the new picture (`holds`).
    let release = () => {};
    this.opening = new Promise((r) => (release = r));
    this.release = release;
    const r = await asked;
    if ("opened" in r) return r.opened;
    release();
    if ("error" in r && r.error !== "") throw new Error(r.error);
    throw new Superseded();
  }

  /** After the page entered the picture `open` gave (or failed to): the worker holds the
   * pixels of picture `serial` (-1: of none on screen). */
  holds(serial: number): void {
    this.held = serial;
    this.release();
  }

  /** Re-meshes in the worker, then enters the change (see `Remesh`). */
  remesh(job: Remesh): void {
    if (job.kind !== "stroke") {
      const waiting = this.queue.findIndex((j) => j.kind === job.kind);
      if (waiting >= 0) this.queue.splice(waiting, 1)[0].done(new Superseded());
    }
    this.queue.push(job);
    void this.drain();
  }

  private async drain(): Promise<void> {
    if (this.draining) return;
    this.draining = true;
    try {
      for (let job = this.queue.shift(); job; job = this.queue.shift()) {
        await this.run(job);
      }
    } finally {
      this.draining = false;
    }
  }

  private async run(job: Remesh): Promise<void> {
    await this.opening;
    const e = this.engine();
    if (!e) return job.done(new Error("the page has not started"));
    try {
      const serial = e.pictureSerial();
      const { params, strokes } = job.target(e);
      const basis = e.modelBasis();
      if (this.held !== serial && !this.inline) {
        const rgba = e.pictureRgba();
        const sent = this.ask({ kind: "picture", rgba, width: e.pictureWidth(), height: e.pictureHeight() }, [rgba.buffer]);
        const r = sent ? await sent : null;
        if (r && "held" in r) this.held = serial;
      }
      const asked = this.held === serial ? this.ask({ kind: "build", params, strokes }) : null;
      if (asked) {
        const r = await asked;
        if ("error" in r) throw r.error === "" ? new Superseded() : new Error(r.error);
        if (!("built" in r)) throw new Error("the model worker answered out of turn");
        // Entered only onto the state it was built from. Another picture makes it moot; a
        // change made meanwhile (an undo) has it built again on the state as it is now.
        if (e.pictureSerial() !== serial) throw new Superseded();
        if (e.modelBasis() !== basis) {
          this.queue.unshift(job);
          return;
        }
        e.offerModel(serial, params, strokes, r.built);
      }
      job.apply(e);
      job.done(null);
    } catch (err) {
      job.done(err);
    }
  }
}
