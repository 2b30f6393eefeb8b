// Overlays: wireframe, silhouette, curve skeleton and joint suggestions as coloured triangles
// (lines are drawn as quads so they keep their width on WebGL2 too). Colours are premultiplied.

struct Uniforms {
    xform: vec4<f32>,
    tint: vec4<f32>,
};

@group(0) @binding(0) var<uniform> u: Uniforms;

struct VOut {
    @builtin(position) pos: vec4<f32>,
    @location(0) colour: vec4<f32>,
};

@vertex
fn vs_main(@location(0) p: vec2<f32>, @location(1) colour: vec4<f32>) -> VOut {
    var o: VOut;
    o.pos = vec4<f32>(p * u.xform.xy + u.xform.zw, 0.0, 1.0);
    o.colour = colour;
    return o;
}

@fragment
fn fs_main(i: VOut) -> @location(0) vec4<f32> {
    return i.colour * u.tint.x;
}
