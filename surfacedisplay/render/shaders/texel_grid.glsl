// texel_grid.glsl -- which surface texel a pixel of the render target shows: the nearest one.
//
// A target of (W, H) pixels shows a surface of (S_w, S_h) texels. Pixel p
// (gl_FragCoord, row 0 at the bottom) takes texel ((2 p + 1) S) / (2 W) per
// axis (integer division: the texel whose extent holds the pixel's centre),
// clamped to the surface. At the surface's own size this is the identity; at
// another size a frame is the 1:1 frame with its texels repeated (or left
// out). numpy twin: surfacedisplay.render.gpu.texel_grid.nearest_texel.

uniform ivec2 u_surface_texels;       // (W, H) of the maps
uniform ivec2 u_target_pixels;        // (W, H) of the render target

// The texel of a pixel in GL order (row 0 at the bottom), like the pixel.
ivec2 sd_grid_texel(ivec2 pixel) {
    ivec2 grid_texel = ((2 * pixel + 1) * u_surface_texels) / (2 * u_target_pixels);
    return clamp(grid_texel, ivec2(0), u_surface_texels - 1);
}

// The same texel as (column, row from the top): the layout of the maps.
ivec2 sd_texel_of_pixel(ivec2 pixel) {
    ivec2 grid_texel = sd_grid_texel(pixel);
    return ivec2(grid_texel.x, u_surface_texels.y - 1 - grid_texel.y);
}
