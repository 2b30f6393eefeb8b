// WebM video from rendered frames: WebCodecs through Mediabunny (its WebM muxer and encoder
// wrapper) where the browser can encode VP9 or VP8, else the browser's MediaRecorder playing
// the frames onto a canvas in real time. Video has no transparency, so frames are laid over a
// colour first.
import { BufferTarget, CanvasSource, getFirstEncodableVideoCodec, Output, QUALITY_HIGH, WebMOutputFormat } from "mediabunny";

export type VideoPath = "webcodecs" | "mediarecorder" | null;

/** How this browser can make a WebM video, if at all. */
export async function videoPath(width: number, height: number): Promise<VideoPath> {
  if (typeof VideoEncoder !== "undefined") {
    const codec = await getFirstEncodableVideoCodec(["vp9", "vp8"], { width, height }).catch(() => null);
    if (codec) return "webcodecs";
  }
  if (typeof MediaRecorder !== "undefined" && MediaRecorder.isTypeSupported("video/webm")) return "mediarecorder";
  return null;
}

export interface VideoFrames {
  count: number;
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
export async function encodeWebM(v: VideoFrames, path: Exclude<VideoPath, null>): Promise<Uint8Array | null> {
  const scratch = new OffscreenCanvas(v.width, v.height);
  if (path === "webcodecs") {
    const canvas = new OffscreenCanvas(v.width, v.height);
    const ctx = canvas.getContext("2d");
    if (!ctx) throw new Error("no 2D canvas for the video frames");
    const codec = (await getFirstEncodableVideoCodec(["vp9", "vp8"], { width: v.width, height: v.height })) ?? "vp8";
    const output = new Output({ format: new WebMOutputFormat(), target: new BufferTarget() });
    const source = new CanvasSource(canvas, { codec, bitrate: QUALITY_HIGH });
    output.addVideoTrack(source, { frameRate: v.fps });
    await output.start();
    for (let k = 0; k < v.count; k++) {
      if (v.cancelled()) {
        await output.cancel();
        return null;
      }
      paint(ctx, v, k, scratch);
      await source.add(k / v.fps, 1 / v.fps);
      v.progress((k + 1) / v.count);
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
  paint(ctx, v, 0, scratch);
  const stream = canvas.captureStream(v.fps);
  const recorder = new MediaRecorder(stream, { mimeType: "video/webm" });
  const chunks: Blob[] = [];
  recorder.ondataavailable = (e) => chunks.push(e.data);
  const stopped = new Promise<void>((resolve) => (recorder.onstop = () => resolve()));
  recorder.start();
  for (let k = 0; k < v.count; k++) {
    if (v.cancelled()) {
      recorder.stop();
      await stopped;
      return null;
    }
    paint(ctx, v, k, scratch);
    v.progress((k + 1) / v.count);
    await new Promise((resolve) => setTimeout(resolve, 1000 / v.fps));
  }
  recorder.stop();
  await stopped;
  return new Uint8Array(await new Blob(chunks, { type: "video/webm" }).arrayBuffer());
}
