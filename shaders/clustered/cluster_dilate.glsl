// Conservative rasterization without VK_EXT_conservative_rasterization [Hasselgren05]: the
// triangle, clipped by the near plane, is dilated so that every tile pixel it touches has its
// centre inside; the fragment shader cuts the spikes of acute corners with the polygon's bounding
// box grown by half a pixel. Shared by the geometry-shader emulation (cluster_raster.geom) and
// vertex pulling (cluster_raster.vert built with CLUSTER_PULL), so both dilate alike.

// Half a pixel plus 1/64: slack for the float error of the window coordinates.
const float HALF_PIXEL = 0.5 + 1.0 / 64.0;

float cross2(vec2 a, vec2 b) { return a.x * b.y - a.y * b.x; }

// The dilated polygon of the triangle with clip-space corners CLIP in VIEWPORT (x, y, width,
// height), in window coordinates and triangle-strip order: 0 vertices (behind the near plane),
// 3 or 4. BOX: the clipped polygon's window-space bounding box grown by HALF_PIXEL.
int dilated_polygon(vec4 tri[3], vec4 viewport, out vec2 strip[4], out vec4 box) {
  // Sutherland-Hodgman against clip z >= 0 (view depth >= near): 0, 3 or 4 vertices.
  vec4 clip[4];
  int count = 0;
  for (int i = 0; i < 3; ++i) {
    vec4 a = tri[i], b = tri[(i + 1) % 3];
    if (a.z >= 0.0) clip[count++] = a;
    if ((a.z >= 0.0) != (b.z >= 0.0)) clip[count++] = mix(a, b, a.z / (a.z - b.z));
  }
  box = vec4(0.0);
  if (count < 3) return 0;
  vec2 win[4];
  vec2 lo = vec2(1e30), hi = vec2(-1e30);
  float area2 = 0.0;
  for (int i = 0; i < count; ++i) {
    win[i] = viewport.xy + (clip[i].xy / clip[i].w * 0.5 + 0.5) * viewport.zw;
    lo = min(lo, win[i]);
    hi = max(hi, win[i]);
  }
  for (int i = 0; i < count; ++i) area2 += cross2(win[i], win[(i + 1) % count]);
  box = vec4(lo - HALF_PIXEL, hi + HALF_PIXEL);

  // Outward unit edge normals; a degenerate polygon (zero area, a vanishing edge, an edge that
  // turns back) falls back to its grown bounding box, which is conservative on its own.
  vec2 normal[4];
  bool degenerate = !(abs(area2) > 1e-6);
  for (int i = 0; i < count && !degenerate; ++i) {
    vec2 e = win[(i + 1) % count] - win[i];
    float len = length(e);
    degenerate = !(len > 1e-4);
    normal[i] = sign(area2) * vec2(e.y, -e.x) / len;
  }
  vec2 dilated[4];
  for (int i = 0; i < count && !degenerate; ++i) {
    // Vertex i moves along the bisector of its edges' normals until it lies on or beyond both
    // edges pushed out by the pixel's half extent along their normal (HALF_PIXEL (|nx| + |ny|)).
    vec2 na = normal[(i + count - 1) % count], nb = normal[i];
    vec2 m = na + nb;
    float m2 = dot(m, m);  // 2 (1 + na.nb)
    degenerate = !(m2 > 1e-6);
    float push = HALF_PIXEL * max(abs(na.x) + abs(na.y), abs(nb.x) + abs(nb.y));
    dilated[i] = win[i] + m * (2.0 * push / m2);
  }
  if (degenerate) {
    strip = vec2[4](box.xy, box.zy, box.xw, box.zw);
    return 4;
  }
  strip = vec2[4](dilated[0], dilated[1], count == 3 ? dilated[2] : dilated[3], dilated[2]);
  return count;
}

// Window coordinates W of VIEWPORT to clip space (depth is unused: no depth test).
vec4 window_to_clip(vec2 w, vec4 viewport) { return vec4((w - viewport.xy) / viewport.zw * 2.0 - 1.0, 0.5, 1.0); }
