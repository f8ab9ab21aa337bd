// A contact law over a group of kLanes listed pairs, written once on the lane operations that
// pair_kernels.cpp defines for each instruction set (D: kLanes doubles, M: a mask of lanes) and
// included once per set, with that set's DEMCAL_TARGET and DEMCAL_LANES attributes. Lane by lane this is pair_contact's
// single-material path: linear_pair_force or hertz_mindlin_pair_force, update_shear_force,
// pair_result and update_rolling_moment, the same operations in the same order.

struct V3 {
  D x, y, z;
};

DEMCAL_LANES V3 add(V3 a, V3 b) { return {add(a.x, b.x), add(a.y, b.y), add(a.z, b.z)}; }
DEMCAL_LANES V3 sub(V3 a, V3 b) { return {sub(a.x, b.x), sub(a.y, b.y), sub(a.z, b.z)}; }
DEMCAL_LANES V3 scale(D s, V3 a) { return {mul(s, a.x), mul(s, a.y), mul(s, a.z)}; }
DEMCAL_LANES V3 select(M m, V3 if_false, V3 if_true) {
  return {select(m, if_false.x, if_true.x), select(m, if_false.y, if_true.y), select(m, if_false.z, if_true.z)};
}
// Vec3 fields at slots or spheres idx[], by the instruction set's own loads and stores.
DEMCAL_LANES V3 load_v3(const Vec3* base, const uint32_t* idx) { DEMCAL_LOAD_V3 }
DEMCAL_LANES void store_v3(Vec3* base, const uint32_t* idx, V3 v, uint32_t lanes) { DEMCAL_STORE_V3 }

// (a.x b.x + a.y b.y) + a.z b.z, as vec3.hpp's dot.
DEMCAL_LANES D dot(V3 a, V3 b) { return add(add(mul(a.x, b.x), mul(a.y, b.y)), mul(a.z, b.z)); }
DEMCAL_LANES V3 cross(V3 a, V3 b) {
  return {sub(mul(a.y, b.z), mul(a.z, b.y)), sub(mul(a.z, b.x), mul(a.x, b.z)), sub(mul(a.x, b.y), mul(a.y, b.x))};
}

// Slots k[], of spheres i[]; lanes of them real (the rest repeat the last real slot and store no
// spring). Outputs at index `at` of the batch.
template <bool kHertzMindlin, bool kRolling>
DEMCAL_LANES void group(const PairInputs& in, const uint32_t* k, const uint32_t* i, uint32_t lanes, PairBatch& out, uint32_t at) {
  uint32_t j[kLanes];
  for (uint32_t l = 0; l < kLanes; ++l) j[l] = in.partner[k[l]];
  const V3 pi = load_v3(in.pos, i), pj = load_v3(in.pos, j);
  const D ri = load_d(in.rad, i), rj = load_d(in.rad, j);
  const V3 d = sub(pj, pi);
  const D rr = add(ri, rj);
  const D dist2 = dot(d, d);
  // Touching unless dist2 >= rr^2, as the scalar test (a NaN distance counts as touching there too).
  const M touch = not_greater_equal(dist2, mul(rr, rr));
  const V3 old_shear = load_v3(in.shear, k);

  const D dist = sqrt(dist2);
  const V3 n = scale(div(set1(1.0), dist), d);
  const D overlap = sub(add(ri, rj), dist);
  D fn, ks, rolling_law_k;  // the last: the stiffness a relative rolling spring scales (linear kn, hertz_mindlin ks)
  if constexpr (kHertzMindlin) {  // a = sqrt(R1 R2 / (R1 + R2) overlap), fn = 4/3 E* a overlap, ks = 8 G* a
    const D contact_radius = sqrt(mul(div(mul(ri, rj), add(ri, rj)), overlap));
    fn = mul(mul(mul(set1(4.0 / 3.0), set1(in.effective_young_pa)), contact_radius), overlap);
    ks = mul(mul(set1(8.0), set1(in.effective_shear_pa)), contact_radius);
    rolling_law_k = ks;
  } else {  // kn = 2 E R1 R2 / (R1 + R2), ks = ratio kn
    const D kn = div(mul(mul(mul(set1(2.0), set1(in.young_pa)), ri), rj), add(ri, rj));
    ks = mul(set1(in.stiffness_ratio), kn);
    fn = mul(kn, overlap);
    rolling_law_k = kn;
  }

  // update_shear_force: onto the contact plane, the twist, the increment, the Coulomb cap.
  const V3 wi = load_v3(in.ang, i), wj = load_v3(in.ang, j);
  const D dt = set1(in.dt);
  V3 s = sub(old_shear, scale(dot(old_shear, n), n));
  const V3 twist = scale(mul(mul(set1(0.5), dt), dot(n, add(wi, wj))), n);
  s = sub(s, cross(s, twist));
  const V3 vi = load_v3(in.vel, i), vj = load_v3(in.vel, j);
  const V3 vrel = sub(add(vj, cross(wj, scale(negate(rj), n))), add(vi, cross(wi, scale(ri, n))));
  const V3 vt = sub(vrel, scale(dot(vrel, n), n));
  s = sub(s, scale(mul(ks, dt), vt));
  const D max_fs = mul(fn, set1(in.tan_phi));
  const D fs2 = dot(s, s);
  s = select(greater(fs2, mul(max_fs, max_fs)), s, scale(div(max_fs, sqrt(fs2)), s));

  // A pair that does not touch loses its spring, written only if it had one (so a -0 stays -0).
  const D zero = set1(0.0);
  const M had_none = both(both(equal(old_shear.x, zero), equal(old_shear.y, zero)), equal(old_shear.z, zero));
  const V3 kept = {keep(had_none, old_shear.x), keep(had_none, old_shear.y), keep(had_none, old_shear.z)};
  store_v3(in.shear, k, select(touch, kept, s), lanes);

  if constexpr (kRolling) {  // update_rolling_moment; a pair that does not touch loses its moment
    const D kr = in.rolling_constant ? set1(in.rolling_kr) : mul(mul(mul(set1(in.rolling_factor), rolling_law_k), ri), rj);
    const D lever = in.rolling_constant ? mul(set1(0.5), add(ri, rj)) : min(rj, ri);
    const D max_moment = mul(mul(set1(in.rolling_eta), fn), lever);
    V3 m = load_v3(in.rolling, k);
    m = sub(m, scale(dot(m, n), n));
    m = sub(m, cross(m, twist));
    const V3 wrel = sub(wi, wj);
    const V3 bending = sub(wrel, scale(dot(wrel, n), n));
    m = sub(m, scale(mul(kr, dt), bending));
    const D m2 = dot(m, m);
    const D to_limit = div(max_moment, sqrt(m2));
    const M positive = greater(m2, zero);
    const V3 limited = {keep(positive, mul(to_limit, m.x)), keep(positive, mul(to_limit, m.y)), keep(positive, mul(to_limit, m.z))};
    m = select(greater(m2, mul(max_moment, max_moment)), m, limited);
    const V3 none = {zero, zero, zero};
    store_v3(in.rolling, k, select(touch, none, m), lanes);
  }

  // pair_result: the force on i, and the torques with lever arms R - overlap/2.
  const V3 f = sub(scale(negate(fn), n), s);
  const V3 nf = cross(n, f);
  const D half_overlap = mul(set1(0.5), overlap);
  const V3 ti = scale(sub(ri, half_overlap), nf), tj = scale(sub(rj, half_overlap), nf);
  put(&out.force_on_i[0][at], f.x), put(&out.force_on_i[1][at], f.y), put(&out.force_on_i[2][at], f.z);
  put(&out.torque_i[0][at], ti.x), put(&out.torque_i[1][at], ti.y), put(&out.torque_i[2][at], ti.z);
  put(&out.torque_j[0][at], tj.x), put(&out.torque_j[1][at], tj.y), put(&out.torque_j[2][at], tj.z);
  put(&out.normal_force_n[at], fn);
  const uint32_t touching = lane_bits(touch);
  for (uint32_t l = 0; l < kLanes; ++l) out.touching[at + l] = static_cast<uint8_t>((touching >> l) & 1u);
}

// Groups start at multiples of kLanes from `at` = 0, so the outputs' stores are aligned.
template <bool kHertzMindlin, bool kRolling>
DEMCAL_TARGET void pairs_of_law(const PairInputs& in, uint32_t k0, uint32_t count, PairBatch& out) {
  constexpr uint32_t kPrefetchPairs = 32;  // as the scalar loop (forces.cpp)
  for (uint32_t at = 0; at < count; at += kLanes) {
    const uint32_t lanes = count - at < kLanes ? count - at : kLanes;
    uint32_t k[kLanes], i[kLanes];
    for (uint32_t l = 0; l < kLanes; ++l) {
      const uint32_t real = l < lanes ? l : lanes - 1;
      k[l] = k0 + at + real;
      i[l] = out.row[at + real];
    }
    if (k0 + at + kPrefetchPairs + kLanes <= in.pairs) {
      for (uint32_t l = 0; l < kLanes; ++l) {
        const uint32_t ahead = in.partner[k0 + at + kPrefetchPairs + l];
        __builtin_prefetch(&in.pos[ahead]);
        __builtin_prefetch(&in.rad[ahead]);
        __builtin_prefetch(&in.vel[ahead]);
        __builtin_prefetch(&in.ang[ahead]);
      }
    }
    group<kHertzMindlin, kRolling>(in, k, i, lanes, out, at);
  }
}

DEMCAL_TARGET void pairs(const PairInputs& in, uint32_t k0, uint32_t count, PairBatch& out) {
  const bool rolling = in.rolling != nullptr;
  if (in.hertz_mindlin) rolling ? pairs_of_law<true, true>(in, k0, count, out) : pairs_of_law<true, false>(in, k0, count, out);
  else rolling ? pairs_of_law<false, true>(in, k0, count, out) : pairs_of_law<false, false>(in, k0, count, out);
}

#undef DEMCAL_LOAD_V3
#undef DEMCAL_STORE_V3
