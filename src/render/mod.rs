//! Renderer (wgpu), shared by the page and the CLI.
