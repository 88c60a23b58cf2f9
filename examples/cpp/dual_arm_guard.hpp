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
//
// A Guard is the paper's PUMA 560 cell (the constructor) or a cell file's (Guard::from_cell).
// The 6-joint calls (step, distance) take std::array; the calls for any joint count (step_n,
// distance_n) take std::vector and work on both.
#ifndef DUAL_ARM_GUARD_HPP
#define DUAL_ARM_GUARD_HPP

#include "dual_arm_guard.h"

#include <array>
#include <cstddef>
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

// Copies a text out of a `(buf, cap, len)` call: its length first, then the text.
template <typename Call>
std::string text(Call call) {
    std::size_t len = 0;
    check(call(nullptr, 0, &len));
    std::vector<char> buf(len + 1);
    check(call(buf.data(), buf.size(), &len));
    return std::string(buf.data(), len);
}
}  // namespace detail

/// Joint angles (rad) or velocities (rad/s) of one arm.
using Joints = std::array<double, DAG_DOF>;

/// Joint values of an arm of any joint count (Guard::dof).
using JointVector = std::vector<double>;

/// Who carries a body.
enum class Owner : DagOwner {
    Arm1 = DAG_OWNER_ARM1,
    Arm2 = DAG_OWNER_ARM2,
    Obstacle = DAG_OWNER_OBSTACLE,
};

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

    /// The cell of the cell file at `path`; throws dag::Error (DAG_INVALID_ARGUMENT, with the
    /// loader's file:line: key: message) if it cannot be read or is invalid.
    static Guard from_cell(const std::string& path) {
        DagGuard* handle = nullptr;
        detail::check(dag_guard_new_from_cell(path.c_str(), &handle));
        return Guard(handle);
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

    /// Joint counts of arm 1 and arm 2.
    std::pair<std::size_t, std::size_t> dof() const {
        std::size_t n1 = 0, n2 = 0;
        detail::check(dag_guard_dof(handle_, &n1, &n2));
        return {n1, n2};
    }

    /// One control sample for any joint count; see dag_guard_step_n. The torque corrections
    /// are written to `dtau1`, `dtau2`, resized to the joint counts (pass the same vectors
    /// every sample and the call does not allocate).
    DagCellOutput step_n(double dt, const JointVector& q1, const JointVector& dq1,
                         const JointVector& q2, const JointVector& dq2, JointVector& dtau1,
                         JointVector& dtau2) {
        const auto n = dof();
        dtau1.resize(n.first);
        dtau2.resize(n.second);
        DagCellOutput out;
        detail::check(dag_guard_step_n(handle_, dt, q1.data(), q1.size(), dq1.data(), dq1.size(),
                                       q2.data(), q2.size(), dq2.data(), dq2.size(),
                                       dtau1.data(), dtau1.size(), dtau2.data(), dtau2.size(),
                                       &out));
        return out;
    }

    /// The minimum distance for any joint count, with the closest bodies named.
    DagCellSeparation distance_n(const JointVector& q1, const JointVector& q2,
                                 Mode mode = Mode::Hierarchical) {
        DagCellSeparation out;
        detail::check(dag_guard_distance_n(handle_, q1.data(), q1.size(), q2.data(), q2.size(),
                                           static_cast<DagDistanceMode>(mode), &out));
        return out;
    }

    /// Number of bodies of `owner`.
    std::size_t body_count(Owner owner) const {
        std::size_t n = 0;
        detail::check(dag_guard_body_count(handle_, static_cast<DagOwner>(owner), &n));
        return n;
    }

    /// The link (or obstacle) name of body `index` of `owner`, e.g. for the `owner1`, `body1`
    /// of a DagCellOutput.
    std::string body_name(DagOwner owner, std::size_t index) const {
        return detail::text([&](char* buf, std::size_t cap, std::size_t* len) {
            return dag_guard_body_name(handle_, owner, index, buf, cap, len);
        });
    }

    /// The link (or obstacle) name of body `index` of `owner`.
    std::string body_name(Owner owner, std::size_t index) const {
        return body_name(static_cast<DagOwner>(owner), index);
    }

    /// The name of joint `index` of `arm` (Owner::Arm1 or Owner::Arm2).
    std::string joint_name(Owner arm, std::size_t index) const {
        return detail::text([&](char* buf, std::size_t cap, std::size_t* len) {
            return dag_guard_joint_name(handle_, static_cast<DagOwner>(arm), index, buf, cap,
                                        len);
        });
    }

    /// What the model does differently from what its cell asked (for a log).
    std::vector<std::string> warnings() const {
        std::size_t n = 0;
        detail::check(dag_guard_warning_count(handle_, &n));
        std::vector<std::string> out;
        for (std::size_t i = 0; i < n; ++i) {
            out.push_back(detail::text([&](char* buf, std::size_t cap, std::size_t* len) {
                return dag_guard_warning(handle_, i, buf, cap, len);
            }));
        }
        return out;
    }

    /// The C handle, still owned by this Guard (NULL once moved from).
    DagGuard* get() const noexcept { return handle_; }

private:
    explicit Guard(DagGuard* handle) noexcept : handle_(handle) {}

    DagGuard* handle_ = nullptr;
};

}  // namespace dag

#endif  // DUAL_ARM_GUARD_HPP
