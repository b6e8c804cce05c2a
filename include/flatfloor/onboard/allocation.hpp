#pragma once
// The minimum-propellant thruster allocator (allocator = "optimal", docs/onboard.md, "The optimal
// allocator"): each major cycle it turns the impulse the control law asks for (body x, y in N s,
// yaw in N m s) into every jet's on time, with the least total on time (every jet has the same
// thrust, so propellant is proportional to it). A linear programme solved by enumerating the
// bases of a 3-row problem: bounded time, no heap, no library.

#include <Eigen/Core>
#include <array>
#include <cstdint>

#include "flatfloor/onboard/devices.hpp"
#include "flatfloor/onboard/vehicle_config.hpp"

namespace flatfloor::onboard {

// The most columns the solver takes: 24 jets (or fewer merged groups) plus the demand's own.
constexpr int max_lp_columns = 2 * static_cast<int>(firing_table_capacity) + 1;

// One bounded LP with three equality rows: minimise cost . x subject to sum_j a_j x_j = rhs and
// 0 <= x_j <= upper_j. Solved by enumerating every basis of three independent columns: for each,
// the duals lambda = B^-T c_B fix each other column at its bound by the sign of its reduced cost
// (c_j - a_j . lambda), ties broken by the lexicographic perturbation c_j + eps^(j+1), which makes
// the problem dual non-degenerate, so the optimal basis of the perturbed problem is among those
// enumerated and passes; the basic three are then solved and accepted within their bounds. The
// cheapest accepted basis is optimal. Worst case C(n, 3) bases of a 3x3 solve and n dot products
// each (n = 25: 2300). `feasible` false: no basis passed (rhs is not reachable, or the columns
// have rank < 3).
struct LpProblem {
  std::array<Eigen::Vector3d, max_lp_columns> column{};
  std::array<double, max_lp_columns> cost{};
  std::array<double, max_lp_columns> upper{};
  int size = 0;
  Eigen::Vector3d rhs = Eigen::Vector3d::Zero();
};
struct LpSolution {
  std::array<double, max_lp_columns> x{};
  double cost = 0.0;
  bool feasible = false;
};
LpSolution solve_bounded_lp(const LpProblem& problem);

// Bit k: JETBUF channel k + 1.
using JetMask = std::uint64_t;

class Allocator {
 public:
  // The jets of both firing tables with their geometry ("Thruster geometry" in docs/onboard.md):
  // the X pair's side 1 at body y = -LX, side 2 at +LX, the Y pair's side 1 at x = +LY, side 2 at
  // -LY, each entry group side 1 forward, side 2 forward, side 1 reverse, side 2 reverse. The
  // config's failed jets are left out from the start.
  explicit Allocator(const VehicleConfig& config);

  // The jets that must not be fired (stuck off), the config's included.
  void set_failed(JetMask failed);
  JetMask failed() const { return failed_; }
  // The working jets can still push the base along +/-x, +/-y and turn it both ways, so every
  // demand can be delivered in direction (they positively span the three axes).
  bool controllable() const { return controllable_; }

  struct Allocation {
    JetBuffer jets{};
    // The share of the demand delivered: 1 when it is reachable within a major cycle; otherwise
    // the largest s for which s * demand is (the demand scaled down along its own direction).
    double delivered = 0.0;
    double on_time = 0.0;  // s, summed over the jets, before rounding to ticks
  };
  // demand: body x and y impulse (N s), yaw angular impulse (N m s); finite. Never fires a
  // failed jet. No heap.
  Allocation allocate(const Eigen::Vector3d& demand) const;

 private:
  struct Jet {
    int channel = 0;
    double counts_per_cycle = 0.0;  // SCLX or SCLY
    Eigen::Vector3d column = Eigen::Vector3d::Zero();  // per second on: x, y impulse and yaw / LX
  };
  // Jets with the same column: one LP variable with the sum of their bounds.
  struct Group {
    Eigen::Vector3d column = Eigen::Vector3d::Zero();
    std::array<int, jet_channel_count> jets{};  // indices into jets_, working jets only
    int size = 0;
  };
  // s* for `demand`: the largest s in [0, 1] with s * demand reachable.
  double reachable_share(const Eigen::Vector3d& demand) const;
  LpSolution least_time(const Eigen::Vector3d& demand) const;

  VehicleConfig config_;
  std::array<Jet, 2 * firing_table_capacity> jets_{};
  int jet_count_ = 0;
  std::array<Group, 2 * firing_table_capacity> groups_{};
  int group_count_ = 0;
  JetMask failed_ = 0;
  bool controllable_ = false;
};

}  // namespace flatfloor::onboard
