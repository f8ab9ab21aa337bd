#pragma once
// Rigid cuboid walls (Walls::blocks): the split box of a direct shear test is built from them.
// A sphere meets a block at the block's point closest to its centre, with the law's wall force
// along the line from that point to the centre (frictionless, like the planes). A block is a solid:
// one contact per sphere and block, however it lies against faces, edges or corners.
//
// Blocks side by side make seams. Where a block's edge lies flush in another block's face (two
// halves of a box wall at zero shear displacement, a sphere over the joint), the edge would add a
// second contact to the face's: an edge contact is dropped when the sphere also touches a face
// whose plane holds the edge point, and a contact at the same point as an earlier one (a centre
// level with the joint meets both faces there) is dropped too. Concave
// corners (a wall meeting the floor) keep both contacts, as they should.
#include <algorithm>
#include <cmath>
#include <vector>

#include "vec3.hpp"

namespace demcal {

struct WallBlock {
  Vec3 lo_m, hi_m;        // opposite corners, lo < hi on every axis
  Vec3 velocity_m_s;      // rigid translation
  Vec3 force_n;           // measured each step: the force the particles exert on the block
};

// Blocks in one State at most (a split box uses four).
constexpr int kMaxWallBlocks = 8;

struct BlockTouch {
  int block;
  Vec3 point_m;    // on the block's surface
  Vec3 normal;     // unit, from the block towards the sphere's centre
  double overlap_m;
  bool edge;       // the point lies on an edge or corner (not inside a face)
};

// Sphere (p, r) against block b alone: true and the touch when they overlap.
inline bool touch_block(const WallBlock& blk, int b, Vec3 p, double r, BlockTouch& t) {
  Vec3 c;
  int clamped = 0;
  for (int a = 0; a < 3; ++a) {
    c[a] = std::clamp(p[a], blk.lo_m[a], blk.hi_m[a]);
    clamped += c[a] != p[a];
  }
  const Vec3 d = p - c;
  const double dist2 = norm2(d);
  if (dist2 >= r * r) return false;
  if (dist2 > 0) {
    const double dist = std::sqrt(dist2);
    t = {b, c, (1.0 / dist) * d, r - dist, clamped >= 2};
    return true;
  }
  // The centre is inside the block: pushed out through the nearest face.
  int axis = 0;
  double depth = INFINITY, sign = 1;
  for (int a = 0; a < 3; ++a) {
    if (p[a] - blk.lo_m[a] < depth) depth = p[a] - blk.lo_m[a], axis = a, sign = -1;
    if (blk.hi_m[a] - p[a] < depth) depth = blk.hi_m[a] - p[a], axis = a, sign = 1;
  }
  Vec3 n{}, point = p;
  n[axis] = sign;
  point[axis] = sign > 0 ? blk.hi_m[axis] : blk.lo_m[axis];
  t = {b, point, n, r + depth, false};
  return true;
}

// Every contact of sphere (p, r) with the blocks, seams resolved as above; returns how many.
inline int touch_blocks(const WallBlock* blocks, int count, Vec3 p, double r, BlockTouch* out) {
  int m = 0;
  for (int b = 0; b < count; ++b)
    if (touch_block(blocks[b], b, p, r, out[m])) ++m;
  if (m < 2) return m;
  const double flush = 1e-12 * r;
  bool keep[kMaxWallBlocks];
  for (int q = 0; q < m; ++q) {
    keep[q] = true;
    for (int f = 0; f < m && keep[q]; ++f) {
      if (f == q) continue;
      const bool flush_in_face = out[q].edge && !out[f].edge && std::abs(dot(out[f].normal, out[q].point_m - out[f].point_m)) <= flush;
      const bool same_point = f < q && norm2(out[f].point_m - out[q].point_m) <= flush * flush;
      if (flush_in_face || same_point) keep[q] = false;
    }
  }
  int kept = 0;
  for (int q = 0; q < m; ++q)
    if (keep[q]) out[kept++] = out[q];
  return kept;
}

}  // namespace demcal
