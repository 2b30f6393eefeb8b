// §3.1 Drawing the template: the textured mesh (positions in image pixels, texture coordinates
// from the rest pose) and the overlays — wireframe, silhouette, curve skeleton, joint suggestions —
// as coloured triangles (lines are quads so they keep their width on WebGL2 too).
// Colours are premultiplied throughout.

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
    // Texture coordinates for the mesh, the colour for overlays.
    @location(0) attr: vec4<f32>,
};

fn to_clip(p: vec2<f32>) -> vec4<f32> {
    return vec4<f32>(p * u.xform.xy + u.xform.zw, 0.0, 1.0);
}

@vertex
fn vs_mesh(@location(0) p: vec2<f32>, @location(1) uv: vec2<f32>) -> VOut {
    return VOut(to_clip(p), vec4<f32>(uv, 0.0, 0.0));
}

@fragment
fn fs_mesh(i: VOut) -> @location(0) vec4<f32> {
    return textureSample(tex, samp, i.attr.xy) * u.tint.x;
}

@vertex
fn vs_flat(@location(0) p: vec2<f32>, @location(1) colour: vec4<f32>) -> VOut {
    return VOut(to_clip(p), colour);
}

@fragment
fn fs_flat(i: VOut) -> @location(0) vec4<f32> {
    return i.attr * u.tint.x;
}
