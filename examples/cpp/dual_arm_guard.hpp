// Header-only C++17 RAII wrapper over the dual-arm-guard C ABI (include/dual_arm_guard.h).
//
// Errors are exceptions: every call that the C ABI can refuse throws dag::Error, which carries
// the DagStatus and the library's message (dag_last_error()). std::expected would need C++23,
// and a refused guard call is a programming error in a control loop (NaN from a sensor, a
// wrong time step), not a routine outcome, so it should not be silently ignorable.
//
// dag::Guard owns one DagGuard handle: move-only, freed by the destructor. A moved-from Guard
// holds no handle; calling it throws dag::Error with DAG_NULL_POINTER. Like the handle it
// wraps, a Guard is used from one thread at a time.
#ifndef DUAL_ARM_GUARD_HPP
#define DUAL_ARM_GUARD_HPP

#include "dual_arm_guard.h"

#include <array>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace dag {

/// A refused call: the status and the library's explanation.
class Error : public std::runtime_error {
public:
    Error(DagStatus status, const std::string& message)
        : std::runtime_error(message), status_(status) {}

    /// Which check failed.
    DagStatus status() const noexcept { return status_; }

private:
    DagStatus status_;
};

namespace detail {
inline void check(DagStatus status) {
    if (status != DAG_OK) {
        throw Error(status, dag_last_error());
    }
}
}  // namespace detail

/// Joint angles (rad) or velocities (rad/s) of one arm.
using Joints = std::array<double, DAG_DOF>;

/// How the minimum distance is found.
enum class Mode : DagDistanceMode {
    Hierarchical = DAG_MODE_HIERARCHICAL,
    AllPairs = DAG_MODE_ALL_PAIRS,
};

/// The library version.
inline std::string version() { return dag_version(); }

/// The default configuration (the paper's cell and tuned gains).
inline DagConfig default_config() {
    DagConfig c;
    detail::check(dag_config_default(&c));
    return c;
}

/// The distance between the convex hulls of two flat `x, y, z, x, y, z, ...` vertex arrays.
inline DagProximity polytope_distance(const std::vector<double>& a, const std::vector<double>& b) {
    DagProximity p;
    detail::check(dag_polytope_distance(a.data(), a.size(), b.data(), b.size(), &p));
    return p;
}

/// One guard instance.
class Guard {
public:
    /// Throws dag::Error if `config` is invalid.
    explicit Guard(const DagConfig& config = default_config()) {
        detail::check(dag_guard_new(&config, &handle_));
    }

    ~Guard() { dag_guard_free(handle_); }

    Guard(const Guard&) = delete;
    Guard& operator=(const Guard&) = delete;

    Guard(Guard&& other) noexcept : handle_(std::exchange(other.handle_, nullptr)) {}

    Guard& operator=(Guard&& other) noexcept {
        if (this != &other) {
            dag_guard_free(handle_);
            handle_ = std::exchange(other.handle_, nullptr);
        }
        return *this;
    }

    /// One control sample; see dag_guard_step. On a throw the guard's state is unchanged.
    DagOutput step(double dt, const Joints& q1, const Joints& dq1, const Joints& q2,
                   const Joints& dq2) {
        DagOutput out;
        detail::check(
            dag_guard_step(handle_, dt, q1.data(), dq1.data(), q2.data(), dq2.data(), &out));
        return out;
    }

    /// The minimum distance only; the impedance state is not touched.
    DagSeparation distance(const Joints& q1, const Joints& q2, Mode mode = Mode::Hierarchical) {
        DagSeparation out;
        detail::check(dag_guard_distance(handle_, q1.data(), q2.data(),
                                         static_cast<DagDistanceMode>(mode), &out));
        return out;
    }

    /// Clears the state kept between samples.
    void reset() { detail::check(dag_guard_reset(handle_)); }

    /// The C handle, still owned by this Guard (NULL once moved from).
    DagGuard* get() const noexcept { return handle_; }

private:
    DagGuard* handle_ = nullptr;
};

}  // namespace dag

#endif  // DUAL_ARM_GUARD_HPP
