// Synthetic truth (docs/calibration.md, "Synthetic truth"): 50 seeded campaigns, each with its
// sensor, thrust and friction parameters drawn from the stated ranges and flown on the plant with
// noise, vibration, bias drift, thrust drop and floor tilt on. Every true value must lie within
// 2 sigma of its estimate in at least 90 % of the campaigns, and the reported sigma must match the
// actual spread of the errors within a factor of 3 (RMS of error / sigma in [1/3, 3]).

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdlib>
#include <vector>

#include <fmt/format.h>

#include "flatfloor/calib/fit.hpp"
#include "synthetic.hpp"

namespace flatfloor::calib {
namespace {

constexpr int trials = 50;

TEST(CalibTruth, EstimatesCoverTheTruthWithHonestSigmas) {
  const int n = std::getenv("CALIB_TRIALS") ? std::atoi(std::getenv("CALIB_TRIALS")) : trials;
  std::array<int, parameter_count> covered{};
  std::array<double, parameter_count> sum_z2{}, sum_zc2{}, sum_zj2{};
  std::array<int, parameter_count> fitted{};
  const auto plan = tests::standard_plan();
  for (int trial = 0; trial < n; ++trial) {
    const auto campaign = tests::random_campaign(static_cast<std::uint64_t>(trial) + 1);
    const auto simulation = tests::simulation(campaign, plan);
    const auto truth = true_parameters(campaign.plant, campaign.sensors, simulation);
    const auto result = fit(simulation.runs);
    for (std::size_t i = 0; i < parameter_count; ++i) {
      const auto& e = result.estimates[i];
      if (!e.fitted) continue;
      ++fitted[i];
      const double error = e.value - truth[i];
      covered[i] += std::abs(error) <= 2.0 * e.sigma;
      sum_z2[i] += std::pow(error / e.sigma, 2);
      sum_zc2[i] += std::pow(error / e.sigma_covariance, 2);
      sum_zj2[i] += std::pow(error / e.sigma_jackknife, 2);
    }
  }
  for (std::size_t i = 0; i < parameter_count; ++i) {
    const auto name = info(static_cast<Parameter>(i)).name;
    const double rms = std::sqrt(sum_z2[i] / fitted[i]);
    fmt::print("{:<22} within 2 sigma {:2}/{}  rms(error/sigma) {:.2f}  covariance alone {:.2f}  "
               "jackknife alone {:.2f}\n",
               name, covered[i], fitted[i], rms, std::sqrt(sum_zc2[i] / fitted[i]),
               std::sqrt(sum_zj2[i] / fitted[i]));
    EXPECT_EQ(fitted[i], n) << name;
    EXPECT_GE(covered[i], static_cast<int>(std::ceil(0.9 * n))) << name;
    EXPECT_GE(rms, 1.0 / 3.0) << name;
    EXPECT_LE(rms, 3.0) << name;
  }
}

}  // namespace
}  // namespace flatfloor::calib
