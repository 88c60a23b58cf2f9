// The coal side of `benches/peer.rs`: builds coal 3 convex shapes from vertex lists handed
// over by the Rust driver and times, over all pairs of a class, coal's raw GJK and
// `coal::distance()`. Built by `cargo xtask bench` (xtask/src/peer.rs) against the PyPI
// `libcoal` wheel; never by the test command.
//
// The timing loops live here so coal runs as native C++ (one FFI call per round, not per
// query). Every entry point catches C++ exceptions: none may cross the C ABI.

#include <coal/collision_data.h>
#include <coal/distance.h>
#include <coal/narrowphase/gjk.h>
#include <coal/narrowphase/minkowski_difference.h>
#include <coal/narrowphase/narrowphase_defaults.h>
#include <coal/shape/convex.h>

#include <chrono>
#include <cstdint>
#include <cstring>
#include <exception>
#include <limits>
#include <memory>
#include <string>
#include <vector>

namespace {

using coal::CoalScalar;
using coal::Vec3s;

struct Peer {
  std::vector<std::shared_ptr<coal::ConvexBase>> shapes;
  // Reused across queries as `GJKSolver` reuses its own: `set` and `reset` before each
  // query return both to their cold state (see `raw_gjk`).
  coal::details::MinkowskiDiff md;
  coal::details::GJK gjk{coal::GJK_DEFAULT_MAX_ITERATIONS,
                         coal::GJK_DEFAULT_TOLERANCE};
  std::string error;
};

// What `GJKSolver::runGJKAndEPA` does before EPA for a distance request with the default
// settings (`GJKInitialGuess::DefaultGuess`: guess (1, 0, 0), zero support hint; no early
// break). The support data's last direction is cleared so nothing of the previous query
// warm-starts the large-convex support (a fresh solver, as `coal::distance` builds, has it
// zero too). Returns the distance, 0 where GJK reports a collision, NaN if it failed.
inline CoalScalar raw_gjk(Peer& p, const coal::ConvexBase* a,
                          const coal::ConvexBase* b) {
  p.md.set<coal::details::SupportOptions::NoSweptSphere>(a, b);
  p.md.data[0].last_dir.setZero();
  p.md.data[1].last_dir.setZero();
  p.gjk.reset(coal::GJK_DEFAULT_MAX_ITERATIONS, coal::GJK_DEFAULT_TOLERANCE);
  p.gjk.setDistanceEarlyBreak((std::numeric_limits<CoalScalar>::max)());
  const coal::support_func_guess_t hint = coal::support_func_guess_t::Zero();
  switch (p.gjk.evaluate(p.md, Vec3s(1, 0, 0), hint)) {
    case coal::details::GJK::NoCollision:
      return p.gjk.distance;
    case coal::details::GJK::Collision:
    case coal::details::GJK::CollisionWithPenetrationInformation:
      return 0.0;
    default:
      return std::numeric_limits<CoalScalar>::quiet_NaN();
  }
}

// `coal::distance` with a default request, as a user calls it. Negative (penetration
// depth) when the shapes overlap.
inline CoalScalar full_distance(const coal::ConvexBase* a,
                                const coal::ConvexBase* b) {
  const coal::Transform3s id = coal::Transform3s::Identity();
  coal::DistanceRequest request;
  coal::DistanceResult result;
  return coal::distance(a, id, b, id, request, result);
}

bool pair_ok(const Peer& p, uint32_t a, uint32_t b) {
  return a < p.shapes.size() && b < p.shapes.size();
}

template <typename F>
double time_pairs(Peer& p, const uint32_t* pairs, uint32_t npairs,
                  uint32_t passes, double* sink, F query) {
  for (uint32_t k = 0; k < npairs; ++k) {
    if (!pair_ok(p, pairs[2 * k], pairs[2 * k + 1])) {
      p.error = "pair index out of range";
      return -1.0;
    }
  }
  CoalScalar acc = 0.0;
  const auto t0 = std::chrono::steady_clock::now();
  for (uint32_t r = 0; r < passes; ++r) {
    for (uint32_t k = 0; k < npairs; ++k) {
      acc += query(p.shapes[pairs[2 * k]].get(), p.shapes[pairs[2 * k + 1]].get());
    }
  }
  const auto t1 = std::chrono::steady_clock::now();
  // Keeps the loop's results observable, so none of it can be dropped.
  *sink = acc;
  const double ns =
      std::chrono::duration<double, std::nano>(t1 - t0).count();
  return ns / (static_cast<double>(passes) * npairs);
}

}  // namespace

extern "C" {

const char* coal_peer_version() { return COAL_VERSION; }

void* coal_peer_new() {
  try {
    return new Peer();
  } catch (...) {
    return nullptr;
  }
}

void coal_peer_free(void* peer) { delete static_cast<Peer*>(peer); }

// The last error message (empty if none), valid until the next call on `peer`.
const char* coal_peer_error(void* peer) {
  return static_cast<Peer*>(peer)->error.c_str();
}

// Adds a `coal::Convex<Triangle>` of `n` vertices (`xyz`: 3n doubles) and `m` triangles
// (`tri`: 3m vertex indices, counter-clockwise seen from outside; `m` may be 0 for a
// segment, whose support coal then scans). Returns its index, or -1 (see coal_peer_error).
int32_t coal_peer_add_convex(void* peer, const double* xyz, uint32_t n,
                             const uint32_t* tri, uint32_t m) {
  Peer& p = *static_cast<Peer*>(peer);
  try {
    if (n == 0 || xyz == nullptr || (m > 0 && tri == nullptr)) {
      p.error = "empty vertex list";
      return -1;
    }
    auto points = std::make_shared<std::vector<Vec3s>>(n);
    for (uint32_t i = 0; i < n; ++i) {
      (*points)[i] = Vec3s(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]);
    }
    auto triangles = std::make_shared<std::vector<coal::Triangle>>(m);
    for (uint32_t f = 0; f < m; ++f) {
      for (int e = 0; e < 3; ++e) {
        if (tri[3 * f + e] >= n) {
          p.error = "triangle index out of range";
          return -1;
        }
      }
      (*triangles)[f].set(tri[3 * f], tri[3 * f + 1], tri[3 * f + 2]);
    }
    auto shape = std::make_shared<coal::Convex<coal::Triangle>>(points, n,
                                                                triangles, m);
    shape->computeLocalAABB();
    p.shapes.push_back(shape);
    return static_cast<int32_t>(p.shapes.size() - 1);
  } catch (const std::exception& e) {
    p.error = e.what();
    return -1;
  } catch (...) {
    p.error = "unknown C++ exception";
    return -1;
  }
}

// One raw GJK query (see raw_gjk) and one `coal::distance` query, for the checks. Return 0
// on success, -1 on error.
int32_t coal_peer_gjk(void* peer, uint32_t a, uint32_t b, double* out) {
  Peer& p = *static_cast<Peer*>(peer);
  try {
    if (!pair_ok(p, a, b)) {
      p.error = "shape index out of range";
      return -1;
    }
    *out = raw_gjk(p, p.shapes[a].get(), p.shapes[b].get());
    return 0;
  } catch (const std::exception& e) {
    p.error = e.what();
    return -1;
  }
}

int32_t coal_peer_distance(void* peer, uint32_t a, uint32_t b, double* out) {
  Peer& p = *static_cast<Peer*>(peer);
  try {
    if (!pair_ok(p, a, b)) {
      p.error = "shape index out of range";
      return -1;
    }
    *out = full_distance(p.shapes[a].get(), p.shapes[b].get());
    return 0;
  } catch (const std::exception& e) {
    p.error = e.what();
    return -1;
  }
}

// Mean ns per query over `passes` passes through the `npairs` shape-index pairs (`pairs`:
// 2 npairs indices); the sum of the results goes to `sink`. Negative on error.
double coal_peer_time_gjk(void* peer, const uint32_t* pairs, uint32_t npairs,
                          uint32_t passes, double* sink) {
  Peer& p = *static_cast<Peer*>(peer);
  try {
    return time_pairs(p, pairs, npairs, passes, sink,
                      [&p](const coal::ConvexBase* a, const coal::ConvexBase* b) {
                        return raw_gjk(p, a, b);
                      });
  } catch (const std::exception& e) {
    p.error = e.what();
    return -1.0;
  }
}

double coal_peer_time_distance(void* peer, const uint32_t* pairs,
                               uint32_t npairs, uint32_t passes, double* sink) {
  Peer& p = *static_cast<Peer*>(peer);
  try {
    return time_pairs(p, pairs, npairs, passes, sink, full_distance);
  } catch (const std::exception& e) {
    p.error = e.what();
    return -1.0;
  }
}

}  // extern "C"
