import { defineConfig } from "@playwright/test";
import { execSync } from "node:child_process";

// Debian's Chromium: Playwright cannot download a browser of its own here.
const executablePath =
  process.env.CHROMIUM_PATH ?? execSync("command -v chromium", { encoding: "utf8" }).trim();
const common = [
  "--no-sandbox",
  "--disable-quic",
  "--no-first-run",
  "--disable-background-networking",
  "--disable-component-update",
  "--disable-sync",
  "--enable-unsafe-swiftshader",
];

export default defineConfig({
  testDir: "tests/e2e",
  timeout: 90_000,
  expect: { timeout: 20_000 },
  // Two cores and a software GPU: one browser at a time.
  workers: 1,
  reporter: [["list"]],
  use: {
    baseURL: "http://127.0.0.1:4173",
    viewport: { width: 1000, height: 760 },
    // The built page registers a service worker; only the offline tests let it run, so the
    // others see the network as the page asks for it.
    serviceWorkers: "block",
  },
  webServer: {
    command: "npx vite preview --host 127.0.0.1 --port 4173 --strictPort",
    url: "http://127.0.0.1:4173/",
    reuseExistingServer: !process.env.CI,
    timeout: 60_000,
  },
  projects: [
    {
      // WebGPU works headless only on SwiftShader's Vulkan with these switches.
      name: "webgpu",
      testIgnore: /unshared-webgpu/,
      use: {
        launchOptions: {
          executablePath,
          args: [
            ...common,
            "--enable-unsafe-webgpu",
            "--enable-features=Vulkan",
            "--use-angle=swiftshader",
            // Without it the page draws but headless screenshots show no WebGPU canvas.
            "--use-vulkan=swiftshader",
          ],
        },
      },
    },
    {
      // Without them navigator.gpu has no adapter and the page must fall back to WebGL2.
      name: "webgl",
      testIgnore: /unshared-webgpu/,
      use: { launchOptions: { executablePath, args: common } },
    },
    {
      // A WebGPU adapter whose canvas frames the compositor cannot take: the first frame shown
      // destroys every device (see tests/e2e/unshared-webgpu.spec.ts). The page must carry on.
      name: "webgpu-unshared",
      testMatch: /unshared-webgpu/,
      use: {
        launchOptions: {
          executablePath,
          args: [...common, "--enable-unsafe-webgpu", "--enable-features=Vulkan", "--use-angle=swiftshader"],
        },
      },
    },
  ],
});
