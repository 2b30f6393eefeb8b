// Video from rendered frames: WebCodecs through Mediabunny (its muxers and encoder wrapper) —
// MP4 with H.264 where the browser can encode it, WebM with VP9 or VP8 — else the browser's
// MediaRecorder playing the frames onto a canvas in real time (WebM). Video has no
// transparency, so frames are laid over a colour first.
import { BufferTarget, CanvasSource, getFirstEncodableVideoCodec, Mp4OutputFormat, Output, QUALITY_HIGH, WebMOutputFormat } from "mediabunny";

export type VideoFormat = "webm" | "mp4";
export type VideoPath = "webcodecs" | "mediarecorder" | null;
/** How a video will be made: the container and the way. */
export interface VideoPlan {
  format: VideoFormat;
  path: Exclude<VideoPath, null>;
  codec: "avc" | "vp9" | "vp8" | null;
}

const CODECS = { mp4: ["avc"], webm: ["vp9", "vp8"] } as const;

/** How this browser can make a WebM video, if at all. */
export async function videoPath(width: number, height: number): Promise<VideoPath> {
  return (await videoPlan("webm", width, height))?.path ?? null;
}

/** How this browser can make `format` at this size — or, when it cannot, WebM instead (the
 * plan says which); null when it can make no video at all. */
export async function videoPlan(format: VideoFormat, width: number, height: number): Promise<VideoPlan | null> {
  if (typeof VideoEncoder !== "undefined") {
    for (const f of format === "mp4" ? (["mp4", "webm"] as const) : (["webm"] as const)) {
      const codec = await getFirstEncodableVideoCodec([...CODECS[f]], { width, height }).catch(() => null);
      if (codec === "avc" || codec === "vp9" || codec === "vp8") return { format: f, path: "webcodecs", codec };
    }
  }
  if (typeof MediaRecorder !== "undefined" && MediaRecorder.isTypeSupported("video/webm")) return { format: "webm", path: "mediarecorder", codec: null };
  return null;
}

export interface VideoFrames {
  /** The frames in the order shown (a ping-pong there and back). */
  order: number[];
  width: number;
  height: number;
  fps: number;
  /** Frame `k` as RGBA bytes. */
  frame(k: number): Uint8Array;
  /** Colour behind transparent pixels. */
  background: [number, number, number];
  cancelled(): boolean;
  progress(p: number): void;
}

/** Draws a frame over the background colour onto the canvas. */
function paint(ctx: OffscreenCanvasRenderingContext2D | CanvasRenderingContext2D, v: VideoFrames, k: number, scratch: OffscreenCanvas): void {
  const sctx = scratch.getContext("2d");
  if (!sctx) throw new Error("no 2D canvas for the video frames");
  const px = new Uint8ClampedArray(v.frame(k));
  sctx.putImageData(new ImageData(px, v.width, v.height), 0, 0);
  const [r, g, b] = v.background;
  ctx.fillStyle = `rgb(${r}, ${g}, ${b})`;
  ctx.fillRect(0, 0, v.width, v.height);
  ctx.drawImage(scratch, 0, 0);
}

/** The video file, or null if cancelled. */
export async function encodeVideo(v: VideoFrames, plan: VideoPlan): Promise<Uint8Array | null> {
  const scratch = new OffscreenCanvas(v.width, v.height);
  const count = v.order.length;
  if (plan.path === "webcodecs" && plan.codec) {
    const canvas = new OffscreenCanvas(v.width, v.height);
    const ctx = canvas.getContext("2d");
    if (!ctx) throw new Error("no 2D canvas for the video frames");
    const format = plan.format === "mp4" ? new Mp4OutputFormat({ fastStart: "in-memory" }) : new WebMOutputFormat();
    const output = new Output({ format, target: new BufferTarget() });
    const source = new CanvasSource(canvas, { codec: plan.codec, bitrate: QUALITY_HIGH });
    output.addVideoTrack(source, { frameRate: v.fps });
    await output.start();
    for (let i = 0; i < count; i++) {
      if (v.cancelled()) {
        await output.cancel();
        return null;
      }
      paint(ctx, v, v.order[i], scratch);
      await source.add(i / v.fps, 1 / v.fps);
      v.progress((i + 1) / count);
    }
    await output.finalize();
    const buffer = output.target.buffer;
    return buffer ? new Uint8Array(buffer) : null;
  }
  // MediaRecorder records what a canvas shows, in real time.
  const canvas = document.createElement("canvas");
  canvas.width = v.width;
  canvas.height = v.height;
  const ctx = canvas.getContext("2d");
  if (!ctx) throw new Error("no 2D canvas for the video frames");
  paint(ctx, v, v.order[0] ?? 0, scratch);
  const stream = canvas.captureStream(v.fps);
  const recorder = new MediaRecorder(stream, { mimeType: "video/webm" });
  const chunks: Blob[] = [];
  recorder.ondataavailable = (e) => chunks.push(e.data);
  const stopped = new Promise<void>((resolve) => (recorder.onstop = () => resolve()));
  recorder.start();
  for (let i = 0; i < count; i++) {
    if (v.cancelled()) {
      recorder.stop();
      await stopped;
      return null;
    }
    paint(ctx, v, v.order[i], scratch);
    v.progress((i + 1) / count);
    await new Promise((resolve) => setTimeout(resolve, 1000 / v.fps));
  }
  recorder.stop();
  await stopped;
  return new Uint8Array(await new Blob(chunks, { type: "video/webm" }).arrayBuffer());
}
