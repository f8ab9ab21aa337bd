// One time step as a fixed list of named, timed stages.
#include <chrono>
#include <cmath>
#include <sstream>

#include "engine.hpp"
#include "sphere_advance.hpp"

namespace demcal {

StageSeconds& stage_seconds() {
  thread_local StageSeconds t;
  return t;
}

namespace {
using Clock = std::chrono::steady_clock;
inline double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}
}  // namespace

void step(const Model& model, State& s, bool with_stats) {
  StageSeconds& t = stage_seconds();
  auto t0 = Clock::now();
  if (s.neighbors.row_start.size() != s.size() + 1) build_neighbors(model, s);
  auto t1 = Clock::now();
  t.neighbors += std::chrono::duration<double>(t1 - t0).count();

  // Without bonds nothing changes a sphere's force after the force stage, so the stage advances
  // each sphere as soon as its force is complete (one sweep over the arrays instead of two).
  const bool bonded = s.bonds.size() > 0;
  double max_disp2 = 0;
  if (bonded)
    compute_forces(model, s, with_stats);
  else
    max_disp2 = compute_forces_and_advance(model, s, with_stats);
  auto t_contacts = Clock::now();
  t.forces += std::chrono::duration<double>(t_contacts - t1).count();

  if (s.bonds.size()) add_bond_forces(model, s);
  auto t2 = Clock::now();
  t.bonds += std::chrono::duration<double>(t2 - t_contacts).count();

  control_walls(model, s);
  auto t3 = Clock::now();
  t.walls += std::chrono::duration<double>(t3 - t2).count();

  if (bonded)
    max_disp2 = integrate_particles(model, s);
  else
    take_max(max_disp2, integrate_clumps(model, s));
  move_walls(model, s);
  s.step += 1;
  s.time_s += model.dt_s;
  auto t4 = Clock::now();
  t.integrate += std::chrono::duration<double>(t4 - t3).count();

  const double half_skin = 0.5 * model.skin_m;
  if (max_disp2 > half_skin * half_skin && std::isfinite(max_disp2)) {
    build_neighbors(model, s);
    t.neighbors += seconds_since(t4);
  }
}

std::string check_state(const State& s) {
  const Walls& w = s.walls;
  for (int k = 0; k < 6; ++k)
    if (!std::isfinite(w.position_m[k]) || !std::isfinite(w.force_n[k])) return "non-finite wall position or force";
  for (int a = 0; a < 3; ++a)
    if (!(w.length(a) > 0)) return "walls crossed: the cell has collapsed";
  for (const WallBlock& b : w.blocks)
    if (!std::isfinite(b.lo_m.x + b.lo_m.y + b.lo_m.z + b.hi_m.x + b.hi_m.y + b.hi_m.z + b.force_n.x + b.force_n.y + b.force_n.z))
      return "non-finite wall block position or force";
  for (size_t i = 0; i < s.size(); ++i) {
    const Vec3 p = s.position_m[i], v = s.velocity_m_s[i];
    if (!std::isfinite(p.x + p.y + p.z + v.x + v.y + v.z)) {
      std::ostringstream m;
      m << "non-finite position or velocity of particle " << i << " at step " << s.step;
      return m.str();
    }
    for (int a = 0; a < 3 && (s.wall_free.empty() || !s.wall_free[i]); ++a) {  // wall-free spheres may lie outside
      // A particle whose centre is past a wall by more than its diameter has escaped.
      const double margin = 2.0 * s.radius_m[i];
      if (p[a] < w.position_m[2 * a] - margin || p[a] > w.position_m[2 * a + 1] + margin) {
        std::ostringstream m;
        m << "particle " << i << " escaped through a wall at step " << s.step;
        return m.str();
      }
    }
    for (size_t b = 0; b < w.blocks.size() && (s.wall_free.empty() || !s.wall_free[i]); ++b) {
      // Inside a block by more than its radius on every axis: it went through the block's face.
      bool deep = true;
      for (int a = 0; a < 3; ++a)
        deep = deep && p[a] > w.blocks[b].lo_m[a] + s.radius_m[i] && p[a] < w.blocks[b].hi_m[a] - s.radius_m[i];
      if (deep) {
        std::ostringstream m;
        m << "particle " << i << " went into wall block " << b << " at step " << s.step;
        return m.str();
      }
    }
  }
  return {};
}

}  // namespace demcal
