// Scenario A of the paper through the C++ wrapper: the same loop as examples/c/scenario_a.c
// (arm 1's joint 1 on a linear ramp at 15 deg/s from 0 to 150 deg in 10 s, arm 2 still at
// (-15, 50, -170, 0, 0, 0) deg, 1 kHz), plus the wrapper's error and move behaviour.
//
// Usage: scenario_a_cpp          distance every 0.5 s
//        scenario_a_cpp --raw    every sample with %.17g, in the C example's format
#include "dual_arm_guard.hpp"

#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>

namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

void print(const double* v, std::size_t n) {
    for (std::size_t i = 0; i < n; ++i) {
        std::printf(" %.17g", v[i]);
    }
}

template <std::size_t N>
void print(const std::array<double, N>& v) {
    print(v.data(), N);
}

void print_raw(double dt, const dag::Joints& q1, const dag::Joints& dq1, const dag::Joints& q2,
               const dag::Joints& dq2, const DagOutput& o) {
    std::printf("step %.17g", dt);
    print(q1);
    print(dq1);
    print(q2);
    print(dq2);
    std::printf(" |");
    print(o.dtau1, DAG_DOF);
    print(o.dtau2, DAG_DOF);
    print(&o.distance, 1);
    print(&o.distance_rate, 1);
    print(o.p1, 3);
    print(o.p2, 3);
    print(o.normal, 3);
    print(&o.force, 1);
    print(&o.z, 1);
    print(&o.f, 1);
    print(&o.df, 1);
    print(&o.ddf, 1);
    std::printf(" %u %u %d %d %u %u %u %u\n", unsigned(o.link1), unsigned(o.link2),
                int(o.collision), int(o.limit_warning), unsigned(o.limit_mask1),
                unsigned(o.limit_mask2), unsigned(o.gjk_calls), unsigned(o.gjk_iterations));
}

// The wrapper's contract: a refused call throws with the status and leaves the guard usable;
// a moved-from guard throws DAG_NULL_POINTER.
bool errors_behave(dag::Guard& guard, const dag::Joints& q2) {
    const dag::Joints zero{};
    dag::Joints bad{};
    bad[1] = std::numeric_limits<double>::quiet_NaN();
    try {
        guard.step(1e-3, bad, zero, q2, zero);
        return false;
    } catch (const dag::Error& e) {
        if (e.status() != DAG_NON_FINITE || std::strstr(e.what(), "q1[1]") == nullptr) {
            return false;
        }
    }
    try {
        dag::polytope_distance({0.0, 0.0}, {1.0, 2.0, 3.0});
        return false;
    } catch (const dag::Error& e) {
        if (e.status() != DAG_WRONG_LENGTH) {
            return false;
        }
    }
    dag::Guard other = std::move(guard);
    bool moved_from_throws = false;
    try {
        guard.reset();
    } catch (const dag::Error& e) {
        moved_from_throws = e.status() == DAG_NULL_POINTER;
    }
    guard = std::move(other);
    return moved_from_throws && guard.get() != nullptr;
}

}  // namespace

int main(int argc, char** argv) {
    const bool raw = argc > 1 && std::strcmp(argv[1], "--raw") == 0;
    const double dt = 0.001;
    const double rate = 15.0 * kDeg;
    const long steps = 10000;
    const dag::Joints q2{-15.0 * kDeg, 50.0 * kDeg, -170.0 * kDeg, 0.0, 0.0, 0.0};
    const dag::Joints dq2{};
    try {
        dag::Guard guard;
        if (!raw) {
            std::printf("dual-arm-guard %s (C++), scenario A\n", dag::version().c_str());
        }
        for (long k = 0; k <= steps; ++k) {
            const double t = static_cast<double>(k) * dt;
            dag::Joints q1{0.0, 0.0, -180.0 * kDeg, 0.0, 0.0, 0.0};
            dag::Joints dq1{};
            q1[0] = rate * t;
            dq1[0] = rate;
            const DagOutput out = guard.step(dt, q1, dq1, q2, dq2);
            if (raw) {
                print_raw(dt, q1, dq1, q2, dq2, out);
            } else if (k % 500 == 0) {
                std::printf("t = %6.3f s  d = %.4f m  links %u-%u  F = %7.2f N%s\n", t,
                            out.distance, unsigned(out.link1), unsigned(out.link2), out.force,
                            out.collision ? "  contact" : "");
            }
        }
        const dag::Joints q1_end{150.0 * kDeg, 0.0, -180.0 * kDeg, 0.0, 0.0, 0.0};
        const DagSeparation sep = guard.distance(q1_end, q2, dag::Mode::AllPairs);
        if (raw) {
            std::printf("distance");
            print(q1_end);
            print(q2);
            std::printf(" |");
            print(&sep.distance, 1);
            print(sep.p1, 3);
            print(sep.p2, 3);
            std::printf(" %u %u %d\n", unsigned(sep.link1), unsigned(sep.link2),
                        int(sep.collision));
        } else {
            std::printf("at 150 deg (all pairs): d = %.4f m between links %u and %u\n",
                        sep.distance, unsigned(sep.link1), unsigned(sep.link2));
        }
        if (!errors_behave(guard, q2)) {
            std::fprintf(stderr, "the wrapper's error handling is broken\n");
            return 1;
        }
        guard.step(dt, q1_end, dq2, q2, dq2);  // still usable after the refused calls
    } catch (const dag::Error& e) {
        std::fprintf(stderr, "dual-arm-guard error %d: %s\n", int(e.status()), e.what());
        return 1;
    }
    return 0;
}
