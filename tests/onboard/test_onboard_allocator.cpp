// The optimal allocator (allocation.hpp) against an independent solver: a dense tableau simplex
// with Bland's rule, written here, on the same LPs.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "fakes.hpp"
#include "flatfloor/onboard/allocation.hpp"
#include "flatfloor/onboard/executive.hpp"
#include "flatfloor/onboard/thrusters.hpp"

namespace flatfloor::onboard {
namespace {

// min c.x, A x = b (3 rows), 0 <= x <= u, by the textbook method: x + s = u, big-M artificials
// on the three rows, Bland's rule (no cycling). Returns the optimal cost, or NaN if infeasible.
double dense_simplex(const std::vector<Eigen::Vector3d>& a, const std::vector<double>& c,
                     const std::vector<double>& u, Eigen::Vector3d b) {
  const int n = static_cast<int>(a.size());
  const int rows = 3 + n;
  const int cols = 2 * n + 3;  // x, s, artificials
  const double big = 1e6;
  Eigen::MatrixXd t = Eigen::MatrixXd::Zero(rows, cols + 1);
  std::vector<int> basis(static_cast<std::size_t>(rows));
  for (int r = 0; r < 3; ++r) {
    const double sign = b[r] < 0.0 ? -1.0 : 1.0;
    for (int j = 0; j < n; ++j) t(r, j) = sign * a[static_cast<std::size_t>(j)][r];
    t(r, 2 * n + r) = 1.0;
    t(r, cols) = sign * b[r];
    basis[static_cast<std::size_t>(r)] = 2 * n + r;
  }
  for (int j = 0; j < n; ++j) {
    t(3 + j, j) = 1.0;
    t(3 + j, n + j) = 1.0;
    t(3 + j, cols) = u[static_cast<std::size_t>(j)];
    basis[static_cast<std::size_t>(3 + j)] = n + j;
  }
  Eigen::VectorXd cost = Eigen::VectorXd::Zero(cols);
  for (int j = 0; j < n; ++j) cost[j] = c[static_cast<std::size_t>(j)];
  for (int r = 0; r < 3; ++r) cost[2 * n + r] = big;
  for (int iteration = 0; iteration < 10000; ++iteration) {
    Eigen::VectorXd cb(rows);
    for (int r = 0; r < rows; ++r) cb[r] = cost[basis[static_cast<std::size_t>(r)]];
    int enter = -1;
    for (int j = 0; j < cols && enter < 0; ++j)
      if (cost[j] - cb.dot(t.col(j)) < -1e-12) enter = j;
    if (enter < 0) break;
    int leave = -1;
    double ratio = 0.0;
    for (int r = 0; r < rows; ++r) {
      if (t(r, enter) <= 1e-12) continue;
      const double q = t(r, cols) / t(r, enter);
      if (leave < 0 || q < ratio - 1e-12 ||
          (q < ratio + 1e-12 && basis[static_cast<std::size_t>(r)] < basis[static_cast<std::size_t>(leave)])) {
        leave = r;
        ratio = q;
      }
    }
    if (leave < 0) return std::nan("");  // unbounded: cannot happen with bounded x
    t.row(leave) /= t(leave, enter);
    for (int r = 0; r < rows; ++r)
      if (r != leave) t.row(r) -= t(r, enter) * t.row(leave);
    basis[static_cast<std::size_t>(leave)] = enter;
  }
  double value = 0.0;
  for (int r = 0; r < rows; ++r) {
    const int j = basis[static_cast<std::size_t>(r)];
    if (j >= 2 * n && t(r, cols) > 1e-9) return std::nan("");  // an artificial stays: infeasible
    value += cost[j] * t(r, cols);
  }
  return value;
}

// TOM-B's 24 jets as LP columns (allocation.cpp's scaling: per second on, over the thrust, yaw
// over LX), one column per jet: duplicates and ties everywhere.
std::vector<Eigen::Vector3d> tom_b_columns(const VehicleConfig& c) {
  std::vector<Eigen::Vector3d> out;
  for (int pair = 0; pair < 2; ++pair)
    for (int k = 0; k < 12; ++k) {
      const int group = k / 3;
      const double push = group < 2 ? 1.0 : -1.0;
      const double side = group % 2 == 0 ? 1.0 : -1.0;
      const double arm = (pair == 0 ? c.lx : c.ly) / c.lx;
      out.push_back(pair == 0 ? Eigen::Vector3d(push, 0, push * side * arm)
                              : Eigen::Vector3d(0, push, push * side * arm));
    }
  return out;
}

LpProblem problem(const std::vector<Eigen::Vector3d>& columns, double upper,
                  const Eigen::Vector3d& rhs) {
  LpProblem lp;
  for (std::size_t j = 0; j < columns.size(); ++j) {
    lp.column[j] = columns[j];
    lp.cost[j] = 1.0;
    lp.upper[j] = upper;
  }
  lp.size = static_cast<int>(columns.size());
  lp.rhs = rhs;
  return lp;
}

void expect_solves(const LpProblem& lp, const LpSolution& s) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (int j = 0; j < lp.size; ++j) {
    const auto k = static_cast<std::size_t>(j);
    EXPECT_GE(s.x[k], 0.0);
    EXPECT_LE(s.x[k], lp.upper[k]);
    sum += lp.column[k] * s.x[k];
  }
  EXPECT_LT((sum - lp.rhs).norm(), 1e-8);
}

// Random reachable demands (B t for a random t within the bounds), on TOM-B's 24 jets and on a
// random geometry of 12 jets: the same optimum as the dense simplex.
TEST(BoundedLp, SameOptimumAsADenseSimplexOnRandomDemands) {
  std::mt19937 random(18);
  std::uniform_real_distribution<double> on(0.0, 0.1);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  const std::vector<Eigen::Vector3d> tom_b = tom_b_columns(VehicleConfig{});
  std::vector<Eigen::Vector3d> scattered;
  for (int j = 0; j < 12; ++j) scattered.emplace_back(unit(random), unit(random), unit(random));
  for (const std::vector<Eigen::Vector3d>* columns :
       std::array<const std::vector<Eigen::Vector3d>*, 2>{&tom_b, &scattered})
    for (int trial = 0; trial < 100; ++trial) {
      Eigen::Vector3d d = Eigen::Vector3d::Zero();
      for (const auto& b : *columns) d += b * on(random) * (trial % 3 == 0 ? 0.3 : 1.0);
      const auto lp = problem(*columns, 0.1, d);
      const auto s = solve_bounded_lp(lp);
      ASSERT_TRUE(s.feasible) << "trial " << trial;
      expect_solves(lp, s);
      const double reference = dense_simplex(*columns, std::vector<double>(columns->size(), 1.0),
                                             std::vector<double>(columns->size(), 0.1), d);
      EXPECT_NEAR(s.cost, reference, 1e-7) << "trial " << trial;
    }
}

TEST(BoundedLp, AnUnreachableDemandOrRankDeficientColumnsIsInfeasible) {
  const auto tom_b = tom_b_columns(VehicleConfig{});
  // Six X jets push forward at most 0.6 s of thrust in a cycle.
  const auto far = problem(tom_b, 0.1, {0.7, 0.0, 0.0});
  EXPECT_FALSE(solve_bounded_lp(far).feasible);
  EXPECT_TRUE(std::isnan(dense_simplex(tom_b, std::vector<double>(24, 1.0),
                                       std::vector<double>(24, 0.1), {0.7, 0.0, 0.0})));
  // Only the X pair: no y at all, the columns span a plane.
  const std::vector<Eigen::Vector3d> x_pair(tom_b.begin(), tom_b.begin() + 12);
  EXPECT_FALSE(solve_bounded_lp(problem(x_pair, 0.1, {0.1, 0.0, 0.05})).feasible);
}

// The impulse the loaded counts give, body x, y (N s) and yaw (N m s).
Eigen::Vector3d delivered(const JetBuffer& jets, const VehicleConfig& c) {
  const auto columns = tom_b_columns(c);
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (int k = 0; k < 24; ++k) {
    const double on = jets[static_cast<std::size_t>(k < 12 ? c.frtblx[static_cast<std::size_t>(k)] - 1
                                                           : c.frtbly[static_cast<std::size_t>(k - 12)] - 1)] *
                      c.major_cycle / 1000.0;
    sum += columns[static_cast<std::size_t>(k)] * on;
  }
  return sum.cwiseProduct(Eigen::Vector3d(c.thrust, c.thrust, c.thrust * c.lx));
}

// The allocator's share for an unreachable demand is the largest s with s * d reachable, as the
// dense simplex finds it (max s: a column -d with cost -1 and bound 1).
TEST(Allocator, AnUnreachableDemandIsScaledDownAlongItsDirection) {
  VehicleConfig c;
  Allocator allocator(c);
  const auto tom_b = tom_b_columns(c);
  std::mt19937 random(7);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  for (int trial = 0; trial < 30; ++trial) {
    // s of thrust (yaw over LX); x beyond the 0.6 s six jets give in a cycle.
    const Eigen::Vector3d d(unit(random) < 0.0 ? -1.0 : 1.0, unit(random), unit(random));
    auto columns = tom_b;
    columns.push_back(-d);
    std::vector<double> cost(24, 0.0);
    cost.push_back(-1.0);
    std::vector<double> upper(24, 0.1);
    upper.push_back(1.0);
    const double best = -dense_simplex(columns, cost, upper, Eigen::Vector3d::Zero());
    const Eigen::Vector3d demand = d.cwiseProduct(Eigen::Vector3d(c.thrust, c.thrust, c.thrust * c.lx));
    const auto a = allocator.allocate(demand);
    EXPECT_NEAR(a.delivered, std::min(best, 1.0), 1e-7) << "trial " << trial;
    EXPECT_LT(a.delivered, 0.6 + 1e-9);
    // Delivered along the demand's own direction, within the rounding to ticks.
    const Eigen::Vector3d got = delivered(a.jets, c);
    EXPECT_LT((got - a.delivered * demand).norm(), 4e-3 * demand.norm()) << "trial " << trial;
  }
}

TEST(Allocator, DeliversAReachableDemandWithTheLeastOnTime) {
  VehicleConfig c;
  const Allocator allocator(c);
  // 1.2 N s forward and 0.4 N m s of yaw: one X side alone would need a torque of the pair's
  // difference; the least on time is |Fx| / F = 0.0899 s, the yaw from the difference of sides.
  const Eigen::Vector3d demand(1.2, 0.0, 0.4);
  const auto a = allocator.allocate(demand);
  EXPECT_EQ(a.delivered, 1.0);
  EXPECT_NEAR(a.on_time, 1.2 / c.thrust, 1e-9);
  const auto got = delivered(a.jets, c);
  // Rounding to the 0.1 ms tick: within a tick of thrust per jet.
  EXPECT_LT((got - demand).cwiseAbs().maxCoeff(), 4 * 1e-4 * c.thrust);
  // The table logic spends more on the same demand when the Y pair takes the torque.
  const Eigen::Vector3d turn(0.1, 0.3, 1.5);
  const auto tables = firing_tables(control_law(turn.z(), turn.head<2>(), c), c);
  const auto table_jets = jet_buffer(tables.x, tables.y);
  long table_counts = 0;
  long optimal_counts = 0;
  const auto optimal = allocator.allocate(turn).jets;
  for (std::size_t k = 0; k < table_jets.size(); ++k) {
    table_counts += table_jets[k];
    optimal_counts += optimal[k];
  }
  EXPECT_LE(optimal_counts, table_counts);
}

TEST(Allocator, NeverFiresAFailedJetAndShortFiringsRespectTheMinimumOnTime) {
  VehicleConfig c;
  c.failed_jets = (1U << 0) | (1U << 1);  // channels 1 and 2: side 1 forward keeps channel 3
  const Allocator allocator(c);
  EXPECT_TRUE(allocator.controllable());
  const auto a = allocator.allocate({3.0, 0.5, 1.0});
  EXPECT_EQ(a.jets[0], 0);
  EXPECT_EQ(a.jets[1], 0);
  for (const auto count : a.jets) EXPECT_TRUE(count == 0 || count >= 20) << count;  // 2 ms
  const auto tiny = allocator.allocate({0.001, 0.0, 0.0});  // 75 us of one jet: rounds to none
  for (const auto count : tiny.jets) EXPECT_EQ(count, 0);
}

// Degenerate geometry: the columns no longer positively span the three axes.
TEST(Allocator, EveryJetPushingOneWayFailedOrAPairGoneIsNotControllable) {
  VehicleConfig c;
  c.failed_jets = 0x3F;  // channels 1-6: every X jet that pushes forward
  EXPECT_FALSE(Allocator(c).controllable());
  c.failed_jets = 0xFFFULL << 12;  // the whole Y pair: y cannot be pushed at all
  EXPECT_FALSE(Allocator(c).controllable());
  // One side of the vehicle (X side 1, forward and reverse, channels 1-3 and 7-9): the other
  // side and the Y pair still push and turn every way.
  c.failed_jets = 0x7 | (0x7 << 6);
  EXPECT_TRUE(Allocator(c).controllable());
}

TEST(Allocator, TheExecutiveHoldsWithACauseWhenTheJetsLeftCannotControl) {
  testing::FakeVehicle vehicle;
  VehicleConfig c;
  c.allocation = ThrusterAllocation::optimal;
  c.dof = 3;
  c.inertial_node = false;
  Executive executive(c);
  Command command;
  command.mode = CommandMode::position;
  command.x = 0.1;
  auto t = executive.major_cycle(&command, vehicle.devices);
  EXPECT_EQ(t.hold, Hold::none);
  EXPECT_GT(t.thrusters_fired, 0);
  EXPECT_EQ(t.failed_jets, 0U);
  for (int channel = 1; channel <= 6; ++channel) executive.mark_jet_failed(channel);
  t = executive.major_cycle(&command, vehicle.devices);
  EXPECT_EQ(t.hold, Hold::jets_failed);
  EXPECT_EQ(t.failed_jets, 0x3FU);
  EXPECT_EQ(t.thrusters_fired, 0);
}

TEST(Allocator, TheExecutiveLeavesAMarkedJetOut) {
  testing::FakeVehicle vehicle;
  VehicleConfig c;
  c.allocation = ThrusterAllocation::optimal;
  c.dof = 3;
  c.inertial_node = false;
  Executive executive(c);
  Command command;
  command.mode = CommandMode::position;
  command.x = 0.1;
  executive.mark_jet_failed(1);
  const auto t = executive.major_cycle(&command, vehicle.devices);
  EXPECT_EQ(t.hold, Hold::none);
  EXPECT_EQ(t.failed_jets, 1U);
  ASSERT_EQ(vehicle.counters.loads, 1);
  EXPECT_EQ(vehicle.counters.remaining[0], 0);
  EXPECT_GT(vehicle.counters.remaining[1], 0);
}

}  // namespace
}  // namespace flatfloor::onboard
