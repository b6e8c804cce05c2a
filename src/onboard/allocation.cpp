#include "flatfloor/onboard/allocation.hpp"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>

namespace flatfloor::onboard {

namespace {

// The problems are scaled to order one (seconds of one jet's thrust), so absolute tolerances do.
constexpr double singular = 1e-9;   // |det| of a basis below this: not a basis
constexpr double tie = 1e-10;       // a reduced cost this close to zero is a tie
constexpr double slack = 1e-9;      // s: a basic variable this far outside its bounds still passes

// The bound a nonbasic column takes: lower (0) for a positive reduced cost, upper for a
// negative one. A zero reduced cost is decided by the perturbation c_j + eps^(j+1): the lowest
// power with a non-zero coefficient in c_j(eps) - a_j . B^-T c_B(eps) is j itself (coefficient
// +1) or a basic column p with w_p = (B^-1 a_j)_p != 0 (coefficient -w_p).
bool at_upper(double reduced, int j, const std::array<int, 3>& basis, const Eigen::Vector3d& w) {
  if (reduced > tie) return false;
  if (reduced < -tie) return true;
  int lowest = j;
  double coefficient = 1.0;
  for (int p = 0; p < 3; ++p)
    if (std::abs(w[p]) > tie && basis[static_cast<std::size_t>(p)] < lowest) {
      lowest = basis[static_cast<std::size_t>(p)];
      coefficient = -w[p];
    }
  return coefficient < 0.0;
}

}  // namespace

LpSolution solve_bounded_lp(const LpProblem& lp) {
  LpSolution best;
  const auto n = static_cast<std::size_t>(lp.size);
  std::array<double, max_lp_columns> x{};
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j)
      for (std::size_t k = j + 1; k < n; ++k) {
        Eigen::Matrix3d b;
        b << lp.column[i], lp.column[j], lp.column[k];
        if (std::abs(b.determinant()) < singular) continue;
        const Eigen::Matrix3d inverse = b.inverse();
        const Eigen::Vector3d lambda =
            inverse.transpose() * Eigen::Vector3d(lp.cost[i], lp.cost[j], lp.cost[k]);
        const std::array<int, 3> basis{static_cast<int>(i), static_cast<int>(j),
                                       static_cast<int>(k)};
        Eigen::Vector3d rest = lp.rhs;
        for (std::size_t m = 0; m < n; ++m) {
          if (m == i || m == j || m == k) continue;
          const double reduced = lp.cost[m] - lp.column[m].dot(lambda);
          const bool upper =
              at_upper(reduced, static_cast<int>(m), basis, inverse * lp.column[m]);
          x[m] = upper ? lp.upper[m] : 0.0;
          rest -= lp.column[m] * x[m];
        }
        const Eigen::Vector3d xb = inverse * rest;
        bool within = true;
        for (int p = 0; p < 3; ++p) {
          const auto c = static_cast<std::size_t>(basis[static_cast<std::size_t>(p)]);
          within = within && xb[p] >= -slack && xb[p] <= lp.upper[c] + slack;
          x[c] = std::clamp(xb[p], 0.0, lp.upper[c]);
        }
        if (!within) continue;
        double cost = 0.0;
        for (std::size_t m = 0; m < n; ++m) cost += lp.cost[m] * x[m];
        if (!best.feasible || cost < best.cost - 1e-12) {
          best.x = x;
          best.cost = cost;
          best.feasible = true;
        }
      }
  return best;
}

Allocator::Allocator(const VehicleConfig& c) : config_(c) {
  // Per second on, over the thrust: x, y impulse in s and the angular impulse over LX.
  const auto add_table = [&](const std::array<int, firing_table_capacity>& table, int nt,
                             double counts, bool x_pair) {
    const double arm = (x_pair ? c.lx : c.ly) / c.lx;
    for (int k = 0; k < 4 * nt; ++k) {
      const int group = k / nt;  // side 1 fwd, side 2 fwd, side 1 rev, side 2 rev
      const double push = group < 2 ? 1.0 : -1.0;
      const double side = group % 2 == 0 ? 1.0 : -1.0;  // (f1 - f2) L: side 1 turns +z forward
      Jet& jet = jets_[static_cast<std::size_t>(jet_count_++)];
      jet.channel = table[static_cast<std::size_t>(k)];
      jet.counts_per_cycle = counts;
      jet.column = x_pair ? Eigen::Vector3d(push, 0.0, push * side * arm)
                          : Eigen::Vector3d(0.0, push, push * side * arm);
    }
  };
  add_table(c.frtblx, c.nthrx, c.sclx, true);
  add_table(c.frtbly, c.nthry, c.scly, false);
  set_failed(c.failed_jets);
}

void Allocator::set_failed(JetMask failed) {
  failed_ = failed;
  group_count_ = 0;
  for (int k = 0; k < jet_count_; ++k) {
    const Jet& jet = jets_[static_cast<std::size_t>(k)];
    if ((failed >> (jet.channel - 1)) & 1U) continue;
    auto* group = std::find_if(groups_.begin(), groups_.begin() + group_count_,
                               [&](const Group& g) { return g.column == jet.column; });
    if (group == groups_.begin() + group_count_) {
      *group = Group{jet.column, {}, 0};
      ++group_count_;
    }
    group->jets[static_cast<std::size_t>(group->size++)] = k;
  }
  controllable_ = true;
  for (int axis = 0; axis < 3; ++axis)
    for (const double sign : {1.0, -1.0}) {
      Eigen::Vector3d small = Eigen::Vector3d::Zero();
      small[axis] = sign * 1e-3;  // s of one jet: far inside a cycle, so reachable means s* = 1
      controllable_ = controllable_ && reachable_share(small) > 0.5;
    }
}

double Allocator::reachable_share(const Eigen::Vector3d& demand) const {
  LpProblem lp;
  for (int g = 0; g < group_count_; ++g) {
    const auto k = static_cast<std::size_t>(g);
    lp.column[k] = groups_[k].column;
    lp.upper[k] = groups_[k].size * config_.major_cycle;
  }
  const auto s = static_cast<std::size_t>(group_count_);
  lp.column[s] = -demand;
  lp.cost[s] = -1.0;
  lp.upper[s] = 1.0;
  lp.size = group_count_ + 1;
  const auto solution = solve_bounded_lp(lp);
  return solution.feasible ? solution.x[s] : 0.0;
}

LpSolution Allocator::least_time(const Eigen::Vector3d& demand) const {
  LpProblem lp;
  for (int g = 0; g < group_count_; ++g) {
    const auto k = static_cast<std::size_t>(g);
    lp.column[k] = groups_[k].column;
    lp.cost[k] = 1.0;
    lp.upper[k] = groups_[k].size * config_.major_cycle;
  }
  lp.size = group_count_;
  lp.rhs = demand;
  return solve_bounded_lp(lp);
}

Allocator::Allocation Allocator::allocate(const Eigen::Vector3d& demand) const {
  Allocation out;
  const Eigen::Vector3d d(demand.x() / config_.thrust, demand.y() / config_.thrust,
                          demand.z() / (config_.thrust * config_.lx));
  auto solution = least_time(d);
  out.delivered = 1.0;
  if (!solution.feasible) {
    // Out of reach within the cycle: the demand scaled down along its own direction, so that no
    // axis is given up for another (the control law's ratios stay), a hair inside the boundary.
    out.delivered = reachable_share(d) * (1.0 - 1e-9);
    solution = least_time(out.delivered * d);
    if (!solution.feasible) {
      out.delivered = 0.0;
      return out;
    }
  }
  const double cycle = config_.major_cycle;
  for (int g = 0; g < group_count_; ++g) {
    const Group& group = groups_[static_cast<std::size_t>(g)];
    const double total = solution.x[static_cast<std::size_t>(g)];
    out.on_time += total;
    if (total <= 0.0) continue;
    // NMTHR's split: as few jets of the group as keep each within the cycle, equal times.
    const int used = std::clamp(static_cast<int>(std::ceil(total / cycle - 1e-9)), 1, group.size);
    double each = total / used;
    // A valve's minimum on time: shorter firings are rounded to none or to the minimum.
    if (each < config_.min_on_time) each = each < config_.min_on_time / 2.0 ? 0.0 : config_.min_on_time;
    for (int u = 0; u < used; ++u) {
      const Jet& jet = jets_[static_cast<std::size_t>(group.jets[static_cast<std::size_t>(u)])];
      const double ticks = std::ceil(config_.min_on_time * jet.counts_per_cycle / cycle - 1e-9);
      double counts = std::round(each * jet.counts_per_cycle / cycle);
      if (each > 0.0) counts = std::max(counts, std::max(ticks, 1.0));
      counts = std::min(counts, std::min(jet.counts_per_cycle, 32767.0));
      out.jets[static_cast<std::size_t>(jet.channel - 1)] = static_cast<std::uint16_t>(counts);
    }
  }
  return out;
}

}  // namespace flatfloor::onboard
