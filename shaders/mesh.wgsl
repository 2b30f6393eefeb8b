// §3.1 The textured template mesh: positions in image pixels, texture coordinates from the rest
// pose, premultiplied alpha throughout.

struct Uniforms {
    // Image pixels to clip space: clip = p * xform.xy + xform.zw.
    xform: vec4<f32>,
    // x: opacity applied to the premultiplied colour (the faded backdrop uses < 1).
    tint: vec4<f32>,
};

@group(0) @binding(0) var<uniform> u: Uniforms;
@group(1) @binding(0) var tex: texture_2d<f32>;
@group(1) @binding(1) var samp: sampler;

struct VOut {
    @builtin(position) pos: vec4<f32>,
    @location(0) uv: vec2<f32>,
};

@vertex
fn vs_main(@location(0) p: vec2<f32>, @location(1) uv: vec2<f32>) -> VOut {
    var o: VOut;
    o.pos = vec4<f32>(p * u.xform.xy + u.xform.zw, 0.0, 1.0);
    o.uv = uv;
    return o;
}

@fragment
fn fs_main(i: VOut) -> @location(0) vec4<f32> {
    return textureSample(tex, samp, i.uv) * u.tint.x;
}
