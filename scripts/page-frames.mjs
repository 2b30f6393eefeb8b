// For the timing scripts: run in the page (page.evaluate), watches its animation frames and keeps
// in window.__gap the longest wait between two of them (the page's thread blocked) since it was
// last reset to 0.
export const watchFrames = () => {
  window.__gap = 0;
  let prev = performance.now();
  const tick = (now) => {
    window.__gap = Math.max(window.__gap, now - prev);
    prev = now;
    requestAnimationFrame(tick);
  };
  requestAnimationFrame(tick);
};
