// Present: a fullscreen triangle that copies the renderer's colour image to the canvas. The image has the
// canvas's physical size, or 1/2 to 1/4 of it while the user drags on a slow device: then each texel
// covers scale x scale pixels (nearest, so ids and colours stay where they were).

@group(0) @binding(0) var color_image: texture_2d<f32>;
@group(0) @binding(1) var<uniform> scale: vec4<f32>;   // canvas pixels per image texel (x, y)

struct VertexOut {
    @builtin(position) position: vec4<f32>,
};

@vertex
fn vs_main(@builtin(vertex_index) index: u32) -> VertexOut {
    // (-1,-1), (3,-1), (-1,3): one triangle covers the whole clip square
    let uv = vec2<f32>(f32((index << 1u) & 2u), f32(index & 2u));
    var out: VertexOut;
    out.position = vec4<f32>(uv * 2.0 - 1.0, 0.0, 1.0);
    return out;
}

@fragment
fn fs_main(in: VertexOut) -> @location(0) vec4<f32> {
    let size = vec2<i32>(textureDimensions(color_image));
    let p = clamp(vec2<i32>(in.position.xy / scale.xy), vec2<i32>(0), size - 1);
    return vec4<f32>(textureLoad(color_image, p, 0).rgb, 1.0);
}
