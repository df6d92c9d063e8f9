// Point shapes: with ROUND_POINTS set (a point mesh whose material asks for round
// points) a point is the disc inscribed in its square, so a fragment whose centre
// is farther than half the point size from the point's centre is discarded. Every
// pass that draws points calls clip_point() first, so that ids, depth and colour
// agree on which pixels a point covers.
#ifndef ROUND_POINTS
#define ROUND_POINTS 0
#endif

void clip_point() {
#if ROUND_POINTS
    vec2 offset = gl_PointCoord - vec2(0.5);
    if (dot(offset, offset) > 0.25) discard;
#endif
}
