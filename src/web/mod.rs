//! Browser glue (wasm-bindgen).
