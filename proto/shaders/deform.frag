// Fragment stage of the deformation pass: never runs (rasteriser discard), needed to link.
out vec4 o_unused;

void main() { o_unused = vec4(0.0); }
