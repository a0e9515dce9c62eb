// Shared by C++ and GLSL: workgroup sizes, limits and the std430 structs that cross the bus.
// Every struct is made of 16-byte members only, so the C++ and GLSL layouts agree by construction.
#ifndef SLC_CONFIG_H
#define SLC_CONFIG_H

#ifdef __cplusplus
#include <glm/glm.hpp>
namespace gpu {
using glm::mat4;
using glm::uvec4;
using glm::vec4;
using uint = unsigned int;
#endif

#define SLC_GROUP_1D 64          // threads per group of 1-D compute passes
#define SLC_GROUP_2D 8           // 8x8 threads per group of per-pixel compute passes
#define SLC_COMPACT_THREADS 256  // candidate slots per group of the VPL compaction passes
#define SLC_KIND_DIFFUSE 0
#define SLC_KIND_GLOSSY 1
#define SLC_ALPHA_MIN 1e-4  // GGX alpha floor (pbrt's TrowbridgeReitz clamps the same)
#define SLC_NDF_GGX 0       // normal distribution of a glossy lobe (Material.f0.w, Vpl.f0.w)
#define SLC_NDF_BECKMANN 1
#define SLC_NDF_BLINN_PHONG 2

// The counts buffer: [0] VPLs, [1] diffuse, [2] glossy, [3] texels that made no VPL, then from
// SLC_COUNT_SUBSETS the first VPL index of each of the N^2 interleave subsets and the total:
// VPLs are stored subset-major, subset s holds vpls[counts[SLC_COUNT_SUBSETS + s], counts[... + s + 1]).
#define SLC_COUNT_SUBSETS 4

// A virtual point light made from one RSM texel lobe.
struct Vpl {
  vec4 pos;     // xyz position, w kind (SLC_KIND_*)
  vec4 normal;  // xyz unit normal, w GGX alpha (glossy)
  vec4 wi;      // xyz unit direction towards the primary light, w cos_i
  vec4 flux;    // rgb: Phi * kd (diffuse) or Phi (glossy), w xi (written by vpl_bounds.comp)
  vec4 f0;      // rgb specular colour F0 (glossy), w its NDF (SLC_NDF_*)
};

// Per-VPL culling volume, computed once per frame by vpl_bounds.comp.
struct VplBounds {
  vec4 sphere;  // bounding sphere: centre xyz, radius w (0: the VPL reaches nothing)
  vec4 axis;    // major axis xyz (unit), w 1 if the volume is an ellipsoid (m0, m1, m2), else 0
  vec4 shape;   // semi-axes x a (axis), y b (m1: in the plane of incidence), z c <= b (m2); a sphere: r, r, r
  vec4 m0;      // rows of the stretch into unit-sphere space: p' = M (p - centre)
  vec4 m1;
  vec4 m2;
  // Ellipsoids, per frame (tiled culling): the test space T = Q^T M, the stretch followed by the
  // far-plane rotation Q; xyz of the eye T (eye - centre) and of the camera axes T x, T y, T z.
  vec4 test_eye;
  vec4 test_x;
  vec4 test_y;
  vec4 test_z;
  // Per frame (tiled culling), view space: an ellipsoid's support along n is sqrt(c^2 |n|^2 +
  // (view_axis.n)^2 + (view_minor.n)^2), view_axis xyz its major axis times sqrt(a^2 - c^2), w c^2,
  // view_minor xyz its minor axis in the plane of incidence times sqrt(b^2 - c^2) (xyz zero for
  // spheres, view_minor for spheroids); the VPL's tangent plane, xyz normal, w offset: it emits only
  // towards points p with n.p + w > 0.
  vec4 view_axis;
  vec4 view_minor;
  vec4 view_plane;
};

struct Material {
  vec4 kd_alpha;  // rgb diffuse albedo, w alpha of the NDF
  vec4 f0;        // rgb specular F0 (0: no glossy lobe), w NDF of the glossy lobe (SLC_NDF_*)
};

// One G-buffer sample in shading layout (plain screen, or interleaved sub-images).
struct GSample {
  vec4 pos_depth;   // xyz world position, w view depth (0: no geometry)
  vec4 normal_mat;  // xyz unit normal, w material index
};

// Tiled culling's tests after the bounding sphere's (a bit mask, tile_cull.glsl): the paper's
// AABB in the ellipsoid's test space, its spheroid against the sub-frustum's planes, the VPL's
// tangent plane against the sub-frustum's corners, the volume against the slab of its pixels.
#define SLC_TILE_TEST_AABB 1
#define SLC_TILE_TEST_PLANES 2
#define SLC_TILE_TEST_TANGENT 4
#define SLC_TILE_TEST_SLAB 8

#define SLC_FLAG_FIXED_RANGE 1   // FrameData.vpl.z: conventional culling, xi = 1, no division
#define SLC_FLAG_BOUNDS_SHIFT 1  // FrameData.vpl.z >> this & 3: the glossy VPLs' volumes, SLC_BOUNDS_*
#define SLC_BOUNDS_ELLIPSOID 0u  // the spheroid narrowed out of the plane of incidence (slc_math.h)
#define SLC_BOUNDS_SPHEROID 1u   // the paper's spheroid, from Jakob's half-angle bound [Tokuyoshi17]
#define SLC_BOUNDS_SPHERE 2u     // the sphere of the largest range

// Everything a frame's passes share; one host-written storage buffer at binding 0 of every pass.
struct FrameData {
  mat4 view_proj;        // camera, world -> clip
  mat4 light_view_proj;  // spot light, world -> clip (RSM and shadow lookups)
  vec4 eye;              // xyz camera position
  vec4 light_pos;        // xyz position, w tan of the cutoff angle (RSM frustum half-width)
  vec4 light_dir;        // xyz unit axis
  vec4 light_intensity;  // rgb W/sr on the axis
  vec4 spot;             // x beam angle, y cutoff angle (radians)
  vec4 culling;          // x delta (error bound), y dmin, z scene extent (bounding-box diagonal)
  uvec4 screen;          // x width, y height, z interleave N, w RSM size
  uvec4 shading;         // x width, y height of the shading layout, z sub-image width, w sub-image height
  uvec4 vpl;             // x VPL slots (subset-major, common.glsl texel_slot), y seed, z SLC_FLAG_*,
                         // w row shift g of the interleave pattern
  mat4 view;             // camera, world -> view (looks down -z; view depth = -z)
  vec4 proj;             // x tan(fov_x / 2), y tan(fov_y / 2), z near, w far
};

#ifdef __cplusplus
}  // namespace gpu
#endif
#endif
