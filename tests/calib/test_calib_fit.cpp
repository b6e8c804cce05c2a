// The fit on synthetic ACE campaigns: what it recovers, what it says when the runs cannot give a
// parameter, its outputs, the plant log's way in, and the command line.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <set>
#include <string>
#include <thread>

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <toml++/toml.h>

#include "flatfloor/calib/fit.hpp"
#include "flatfloor/calib/output.hpp"
#include "flatfloor/calib/readers.hpp"
#include "flatfloor/log/log.hpp"
#include "synthetic.hpp"
#include "temp_dir.hpp"

namespace flatfloor::calib {
namespace {

using ::testing::HasSubstr;

std::string warnings_of(const FitResult& r) {
  std::string out;
  for (const auto& w : r.warnings) out += w + "\n";
  return out;
}

double z(const Estimate& e, double truth) { return (e.value - truth) / e.sigma; }

AcePlan only(const std::vector<RunKind>& kinds, double heading) {
  AcePlan plan;
  for (const auto& run : tests::standard_plan().runs)
    if (std::find(kinds.begin(), kinds.end(), run.type) != kinds.end()) {
      plan.runs.push_back(run);
      plan.runs.back().heading = heading;
    }
  return plan;
}

// One campaign, fitted once for the tests that only read the result.
class CalibFit : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    campaign_ = new tests::Campaign(tests::random_campaign(7));
    const auto simulation = tests::simulation(*campaign_, tests::standard_plan());
    truth_ = new std::array<double, parameter_count>(
        true_parameters(campaign_->plant, campaign_->sensors, simulation));
    result_ = new FitResult(fit(simulation.runs));
  }
  static void TearDownTestSuite() {
    delete result_;
    delete truth_;
    delete campaign_;
  }
  static tests::Campaign* campaign_;
  static std::array<double, parameter_count>* truth_;
  static FitResult* result_;
};
tests::Campaign* CalibFit::campaign_ = nullptr;
std::array<double, parameter_count>* CalibFit::truth_ = nullptr;
FitResult* CalibFit::result_ = nullptr;

TEST_F(CalibFit, RecoversEveryParameterOfOneCampaign) {
  const auto& truth = *truth_;
  for (std::size_t i = 0; i < parameter_count; ++i) {
    const auto& e = result_->estimates[i];
    const auto name = info(static_cast<Parameter>(i)).name;
    EXPECT_TRUE(e.fitted) << name;
    EXPECT_LT(std::abs(z(e, truth[i])), 4.0) << name << " " << e.value << " +/- " << e.sigma
                                             << " true " << truth[i];
    EXPECT_GE(e.sigma, e.sigma_covariance) << name;
    EXPECT_GE(e.sigma, e.sigma_jackknife) << name;
  }
  EXPECT_TRUE(result_->warnings.empty()) << warnings_of(*result_);
  EXPECT_GT(result_->reduced_chi_square, 0.7);
  EXPECT_LT(result_->reduced_chi_square, 1.5);
  for (const auto& run : result_->runs) EXPECT_TRUE(run.used) << run.name;
  EXPECT_THAT(result_->solver_brief, HasSubstr("CONVERGENCE"));
}

TEST_F(CalibFit, TheCorrelationMatrixIsOneOnTheDiagonalAndSymmetric) {
  const auto& c = result_->correlation;
  ASSERT_EQ(c.rows(), static_cast<Eigen::Index>(parameter_count));
  for (Eigen::Index i = 0; i < c.rows(); ++i) {
    EXPECT_NEAR(c(i, i), 1.0, 1e-9);
    for (Eigen::Index j = 0; j < c.cols(); ++j) {
      EXPECT_NEAR(c(i, j), c(j, i), 1e-9);
      EXPECT_LE(std::abs(c(i, j)), 1.0 + 1e-9);
    }
  }
}

TEST_F(CalibFit, TheNoiseIsMeasuredOnTheStillSegments) {
  const auto& s = campaign_->sensors;
  const double gyro_counts = s.gyro.noise / s.gyro.scale;
  const double accel_counts = s.accel_x.noise / s.accel_x.scale;
  EXPECT_NEAR(result_->inertial_noise[gyro], gyro_counts, 0.1 * gyro_counts);
  EXPECT_NEAR(result_->inertial_noise[accel_x], accel_counts, 0.1 * accel_counts);
  EXPECT_NEAR(result_->navigation_noise[0], s.nav_noise[0], 0.2 * s.nav_noise[0]);
  EXPECT_NEAR(result_->navigation_noise[2], s.nav_noise[2], 0.2 * s.nav_noise[2]);
}

TEST_F(CalibFit, ModelledTracesFollowTheMeasuredOnes) {
  for (const auto& run : result_->runs) {
    ASSERT_FALSE(run.bins.empty()) << run.name;
    double sum = 0.0;
    int n = 0;
    for (const auto& b : run.bins)
      for (const double r : b.residual)
        if (std::isfinite(r)) {
          sum += r * r;
          ++n;
        }
    EXPECT_LT(std::sqrt(sum / n), 2.0) << run.name;  // normalized: about 1 where the model holds
  }
}

TEST(CalibFitCases, ReportsProgressThroughItsStages) {
  const auto c = tests::random_campaign(3);
  FitOptions options;
  options.jackknife = false;
  std::vector<std::string> stages;
  options.progress = [&](const Progress& p) {
    if (stages.empty() || stages.back() != p.stage) stages.push_back(p.stage);
  };
  fit(tests::simulate(c, tests::standard_plan()), options);
  ASSERT_GE(stages.size(), 3u);
  EXPECT_EQ(stages[0], "navigation");
  EXPECT_EQ(stages[1], "full");
}

// Given threads, the jackknife's groups are fitted at once, each on one thread: the same
// replicates as one after another (to rounding: the main fit's Schur steps then run on two
// threads), every group reported through the one progress callback.
TEST(CalibFitCases, TheJackknifesGroupsFitInParallelToTheSameSigmas) {
  const auto runs = tests::simulate(tests::random_campaign(3), tests::standard_plan());
  FitOptions options;
  const FitResult serial = fit(runs, options);
  std::set<std::string> stages;
  std::set<std::thread::id> jackknife_threads;
  options.threads = 2;
  options.progress = [&](const Progress& p) {
    stages.insert(p.stage);
    if (p.stage.rfind("jackknife", 0) == 0) jackknife_threads.insert(std::this_thread::get_id());
  };
  const FitResult parallel = fit(runs, options);
  for (std::size_t i = 0; i < parameter_count; ++i) {
    const auto& a = serial.estimates[i];
    const auto& b = parallel.estimates[i];
    const std::string name(info(static_cast<Parameter>(i)).name);
    ASSERT_EQ(std::isnan(a.sigma_jackknife), std::isnan(b.sigma_jackknife)) << name;
    if (std::isnan(a.sigma_jackknife)) continue;
    EXPECT_NEAR(b.sigma_jackknife, a.sigma_jackknife, 1e-6 * a.sigma_jackknife) << name;
    EXPECT_NEAR(b.value, a.value, 1e-6 * a.sigma) << name;
  }
  for (std::size_t g = 1; g <= runs.size(); ++g)
    EXPECT_TRUE(stages.count(fmt::format("jackknife {}/{}", g, runs.size()))) << g;
  // On the pool's threads, not the caller's (how many of the two took groups is the scheduler's).
  EXPECT_FALSE(jackknife_threads.empty());
  EXPECT_FALSE(jackknife_threads.count(std::this_thread::get_id()));
}

TEST(CalibFitCases, EveryLossAndBinWidthRecoversTheCampaign) {
  const auto c = tests::random_campaign(18);
  const auto simulation = tests::simulation(c, tests::standard_plan());
  const auto truth = true_parameters(c.plant, c.sensors, simulation);
  for (const auto& [loss, width] : {std::pair{Loss::cauchy, 0.05}, std::pair{Loss::none, 0.05},
                                    std::pair{Loss::huber, 0.1}}) {
    FitOptions options;
    options.loss = loss;
    options.bin_width = width;
    options.jackknife = false;
    const auto result = fit(simulation.runs, options);
    for (std::size_t i = 0; i < parameter_count; ++i)
      EXPECT_LT(std::abs(z(result.estimates[i], truth[i])), 4.0)
          << info(static_cast<Parameter>(i)).name << " loss " << static_cast<int>(loss)
          << " bins " << width;
  }
}

TEST(CalibFitCases, OneHeadingCannotTellTheTiltFromTheOffsets) {
  const auto c = tests::random_campaign(4);
  const double heading = 0.3;
  const auto plan = only({RunKind::translation_x, RunKind::translation_y}, heading);
  const auto result = fit(tests::simulate(c, plan));
  EXPECT_THAT(warnings_of(result),
              HasSubstr("the floor tilt cannot be told from the accelerometers' offsets"));
  EXPECT_FALSE(result[Parameter::tilt_x].fitted);
  EXPECT_EQ(result[Parameter::tilt_x].value, 0.0);
  // At rest an accelerometer reads its offset less the tilt turned into the body: the sum.
  const Eigen::Vector2d g = c.plant.floor_tilt;
  const double gx = g.x() * std::cos(heading) + g.y() * std::sin(heading);
  const double gy = -g.x() * std::sin(heading) + g.y() * std::cos(heading);
  EXPECT_LT(std::abs(z(result[Parameter::accel_x_offset], c.sensors.accel_x.offset - gx)), 4.0);
  EXPECT_LT(std::abs(z(result[Parameter::accel_y_offset], c.sensors.accel_y.offset - gy)), 4.0);
}

TEST(CalibFitCases, WithoutRotationRunsTheGyroScaleIsNotFitted) {
  const auto c = tests::random_campaign(5);
  const auto runs = tests::simulate(c, only({RunKind::translation_x, RunKind::translation_y}, 0.0));
  const auto result = fit(runs);
  EXPECT_THAT(warnings_of(result), HasSubstr("no usable rotation run: gyro_scale, thrust_turn and "
                                             "friction_rotation are not fitted"));
  EXPECT_FALSE(result[Parameter::gyro_scale].fitted);
  EXPECT_TRUE(std::isnan(result[Parameter::gyro_scale].value));
  EXPECT_TRUE(std::isnan(result[Parameter::gyro_offset].value));
  EXPECT_TRUE(std::isnan(result[Parameter::friction_rotation].value));
  EXPECT_TRUE(result[Parameter::thrust_x].fitted);

  FitOptions prior;  // a scale from elsewhere (the vehicle config) gives the offset at rest
  prior.prior_scale = {c.sensors.gyro.scale, 0.0, 0.0};
  const auto with_prior = fit(runs, prior);
  EXPECT_EQ(with_prior[Parameter::gyro_scale].value, c.sensors.gyro.scale);
  EXPECT_TRUE(with_prior[Parameter::gyro_offset].fitted);
  EXPECT_LT(std::abs(z(with_prior[Parameter::gyro_offset], c.sensors.gyro.offset)), 4.0);
}

TEST(CalibFitCases, ParametersThatCannotBeSeparatedAreNamed) {
  // Translations along X only, at one heading, the tilt forced free: nothing tells the tilt
  // across them from accelerometer Y's offset.
  const auto c = tests::random_campaign(6);
  FitOptions options;
  options.min_heading_spread = 0.0;
  options.prior_scale = {0.0, 0.0, c.sensors.accel_y.scale};
  options.jackknife = false;
  const auto result = fit(tests::simulate(c, only({RunKind::translation_x}, 0.0)), options);
  const auto w = warnings_of(result);
  EXPECT_THAT(w, HasSubstr("the covariance is rank-deficient"));
  EXPECT_THAT(w, HasSubstr("accel_y_offset"));
  EXPECT_THAT(w, HasSubstr("tilt_y"));
}

TEST(CalibFitCases, ShortFiringsLeaveTheDropUnfitted) {
  auto c = tests::random_campaign(8);
  c.plant.thrust_drop_factor = 1.0;
  auto plan = tests::standard_plan();
  for (auto& r : plan.runs) r.firing_time = std::min(r.firing_time, 0.6);
  const auto result = fit(tests::simulate(c, plan));
  EXPECT_THAT(warnings_of(result),
              HasSubstr("no firing lasts 0.80 s or more: the thrust drop is not fitted"));
  EXPECT_FALSE(result[Parameter::drop_factor].fitted);
  EXPECT_EQ(result[Parameter::drop_factor].value, 1.0);
  EXPECT_TRUE(std::isnan(result[Parameter::drop_after].value));
  EXPECT_TRUE(result[Parameter::thrust_turn].fitted);
}

TEST(CalibFitCases, ARunLeftOutIsNamedAndTheRestIsFitted) {
  const auto c = tests::random_campaign(9);
  auto runs = tests::simulate(c, tests::standard_plan());
  auto& cut = runs[4];  // ends while the base still coasts
  const double end = cut.drive.back().t + 0.5;
  std::erase_if(cut.inertial, [&](const InertialSample& s) { return s.t > end; });
  std::erase_if(cut.navigation, [&](const NavigationFix& f) { return f.t > end; });
  const auto result = fit(runs);
  EXPECT_THAT(warnings_of(result),
              HasSubstr("run 'sim#5' (simulation): too short: the base is still moving"));
  EXPECT_FALSE(result.runs[4].used);
  EXPECT_TRUE(result.runs[5].used);
  EXPECT_TRUE(result[Parameter::accel_x_scale].fitted);
}

// A late cycle loses its readings: no bin spans the gap, and the fit still finds the campaign.
TEST(CalibFitCases, ABinNeverSpansAGapInTheSamples) {
  const auto c = tests::random_campaign(11);
  const auto simulation = tests::simulation(c, tests::standard_plan());
  const auto truth = true_parameters(c.plant, c.sensors, simulation);
  auto runs = simulation.runs;
  std::vector<std::pair<double, double>> gaps;
  for (auto& run : runs) {
    // 0.1 s of the firing, and 0.1 s of the coast.
    const double on = run.drive.front().t;
    for (const double from : {on + 0.2, on + 3.0}) {
      gaps.push_back({from, from + 0.1});
      std::erase_if(run.inertial, [&](const InertialSample& s) { return s.t > from && s.t <= from + 0.1; });
    }
  }
  const auto result = fit(runs);
  std::size_t checked = 0;
  for (const auto& run : result.runs)
    for (const auto& bin : run.bins)
      for (const auto& [from, to] : gaps) {
        EXPECT_FALSE(bin.begin < from + 0.05 && bin.end > to - 0.05)
            << run.name << ": bin " << bin.begin << ".." << bin.end << " spans " << from << ".." << to;
        ++checked;
      }
  EXPECT_GT(checked, 0u);
  for (const auto p : {Parameter::gyro_scale, Parameter::accel_x_scale, Parameter::accel_y_scale,
                       Parameter::drop_factor, Parameter::friction_translation})
    EXPECT_LT(std::abs(z(result[p], truth[static_cast<std::size_t>(p)])), 3.0) << info(p).name;
}

// tests/calib/data/realtime-ace.fflog: the executive's log of test_ace_vehicle's plan flown in
// real time on a loaded machine (the plant of config/plant.toml with its frictions raised to
// 0.005 rad/s^2 and 0.02 m/s^2). Its fit once wandered to a drop after the 1.2 s firings (1.86 s)
// and stayed: a constant, lower thrust and the accelerometer scale 2.3 % high.
TEST(CalibFitCases, ARealTimeFlightsThrustDropIsFoundWithinItsFirings) {
  auto vehicle = onboard::load_vehicle_config(FLATFLOOR_SOURCE_DIR "/config/vehicle.toml");
  vehicle.navcal = {0.0005, 0.0005, 0.0001};  // config/scenarios/calibration/plant.toml's
  const auto read = read_log(FLATFLOOR_SOURCE_DIR "/tests/calib/data/realtime-ace.fflog",
                             LogLayout::from_vehicle(vehicle));
  ASSERT_EQ(read.runs.size(), 4u);
  const auto result = fit(read.runs);
  EXPECT_LT(result[Parameter::drop_after].value, 0.9);
  EXPECT_NEAR(result[Parameter::drop_factor].value, 0.8, 0.03);
  EXPECT_NEAR(result[Parameter::accel_x_scale].value, 1e-5, 0.005e-5);
  EXPECT_NEAR(result[Parameter::gyro_scale].value, 1e-5, 0.005e-5);
  EXPECT_NEAR(result[Parameter::friction_translation].value, 0.02, 0.0002);
}

class CalibFiles : public tests::TempDirTest {
 protected:
  CalibFiles() : TempDirTest("calib") {}
};

TEST_F(CalibFiles, TheResultFragmentAndPlotDataRoundTrip) {
  const auto c = tests::random_campaign(10);
  FitOptions options;
  options.jackknife = false;
  const auto result = fit(tests::simulate(c, tests::standard_plan()), options);

  write_result_json(result, {"a.log"}, dir_ / "result.json");
  const auto json = nlohmann::json::parse(tests::read_text(dir_ / "result.json"));
  EXPECT_EQ(json.at("format"), "flatfloor-calib result");
  ASSERT_EQ(json.at("parameters").size(), parameter_count);
  EXPECT_EQ(json.at("parameters")[0].at("name"), "gyro_scale");
  EXPECT_EQ(json.at("parameters")[0].at("unit"), "rad/s/count");
  EXPECT_EQ(json.at("parameters")[0].at("value").get<double>(),
            result[Parameter::gyro_scale].value);
  EXPECT_TRUE(json.at("parameters")[0].at("sigma_jackknife").is_null());
  EXPECT_EQ(json.at("correlation").at("matrix").size(), parameter_count);
  EXPECT_EQ(json.at("runs").size(), 10u);
  EXPECT_EQ(json.at("inputs")[0], "a.log");

  write_fragment(result, std::nullopt, dir_ / "calibration.toml");
  const auto fragment = toml::parse_file((dir_ / "calibration.toml").string());
  const auto* snrc = fragment["initom"]["snrc"].as_array();
  const auto* snrb = fragment["initom"]["snrb"].as_array();
  ASSERT_TRUE(snrc && snrb);
  for (std::size_t ch = 0; ch < channel_count; ++ch) {
    EXPECT_EQ(snrc->get(ch)->value<double>(), result.estimates[2 * ch].value);
    EXPECT_EQ(snrb->get(ch)->value<double>(), result.estimates[2 * ch + 1].value);
  }

  write_plot_data(result, dir_ / "plots");
  for (const char* f :
       {"parameters.csv", "runs.csv", "segments.csv", "run_1_bins.csv", "run_10_fixes.csv"})
    EXPECT_TRUE(std::filesystem::exists(dir_ / "plots" / f)) << f;
  EXPECT_THAT(tests::read_text(dir_ / "plots" / "run_1_bins.csv"),
              HasSubstr("begin,end,kind,gyro_measured,gyro_model,gyro_residual,accel_x_measured"));
}

// tools/plot_calib.py on the plot data: Debian's python3-matplotlib is for /usr/bin/python3.
TEST_F(CalibFiles, ThePlotToolDrawsEveryRunAndTheThrust) {
  if (std::system("/usr/bin/python3 -c 'import matplotlib' >/dev/null 2>&1") != 0)
    GTEST_SKIP() << "no /usr/bin/python3 that imports matplotlib";
  const auto c = tests::random_campaign(17);
  auto plan = tests::standard_plan();
  plan.runs.erase(plan.runs.begin() + 1, plan.runs.begin() + 7);  // a rotation and 3 translations
  FitOptions options;
  options.jackknife = false;
  write_plot_data(fit(tests::simulate(c, plan), options), dir_ / "plots");
  const auto command = fmt::format("/usr/bin/python3 {}/tools/plot_calib.py {} --out {} >{} 2>&1",
                                   FLATFLOOR_SOURCE_DIR, (dir_ / "plots").string(),
                                   (dir_ / "png").string(), (dir_ / "out.txt").string());
  ASSERT_EQ(std::system(command.c_str()), 0) << tests::read_text(dir_ / "out.txt");
  for (const char* name : {"run_1.png", "run_4.png", "thrust.png"}) {
    const auto file = dir_ / "png" / name;
    ASSERT_TRUE(std::filesystem::exists(file)) << file;
    EXPECT_EQ(tests::read_text(file).substr(0, 8), "\x89PNG\r\n\x1a\n") << file;
  }
  const auto missing = fmt::format("/usr/bin/python3 {}/tools/plot_calib.py {} >{} 2>&1",
                                   FLATFLOOR_SOURCE_DIR, dir_.string(),
                                   (dir_ / "out.txt").string());
  EXPECT_NE(std::system(missing.c_str()), 0);
  EXPECT_THAT(tests::read_text(dir_ / "out.txt"),
              HasSubstr("runs.csv: No such file or directory; expected the files of "
                        "flatfloor-calib --plots"));
}

TEST_F(CalibFiles, AFragmentNeedsEverySensorOrTheVehicleToKeepIt) {
  const auto c = tests::random_campaign(11);
  FitOptions options;
  options.jackknife = false;
  const auto plan = only({RunKind::rotation, RunKind::translation_x}, 0.0);
  const auto result = fit(tests::simulate(c, plan), options);
  try {
    write_fragment(result, std::nullopt, dir_ / "calibration.toml");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("accel_y was not calibrated"));
  }
  onboard::VehicleConfig vehicle;
  vehicle.snrc[accel_y] = 2e-5;
  vehicle.snrb[accel_y] = 0.5;
  write_fragment(result, vehicle, dir_ / "calibration.toml");
  const auto text = tests::read_text(dir_ / "calibration.toml");
  EXPECT_THAT(text, HasSubstr("# not calibrated, kept: accel_y (the vehicle config's)"));
  const auto fragment = toml::parse(text);
  EXPECT_EQ(fragment["initom"]["snrc"][2].value<double>(), 2e-5);
  EXPECT_EQ(fragment["initom"]["snrb"][2].value<double>(), 0.5);
  EXPECT_EQ(fragment["initom"]["snrc"][1].value<double>(), result[Parameter::accel_x_scale].value);
}

std::int64_t ns(double t) { return std::llround(t * 1e9); }

// A fix as the navigation's raw words.
std::array<double, 3> navigation_words(const NavigationFix& f,
                                       const onboard::VehicleConfig& vehicle) {
  return {std::round(f.x / vehicle.navcal[0]), std::round(f.y / vehicle.navcal[1]),
          std::round(f.heading / vehicle.navcal[2])};
}

// The plant's streams (src/plant/app/run_log.cpp) for a simulated campaign: raw counts, the
// counter node's remaining counts at each major cycle's start; with `markers`, the ACE command's
// ace.run stream around each run.
void write_plant_log(const std::filesystem::path& file, const std::vector<Run>& runs,
                     const AcePlan& plan, const onboard::VehicleConfig& vehicle, bool markers) {
  log::Writer w(file.string(), "flatfloor-plant");
  const auto marker_id = w.declare({"ace.run", {{"index", ""}}, false});
  log::StreamSpec counters{"plant.counters", {{"loaded", "count"}, {"on", "count"}}, false};
  for (int k = 1; k <= 40; ++k) counters.columns.push_back({fmt::format("ch{}", k), "count"});
  const auto counters_id = w.declare(counters);
  const auto inertial_id =
      w.declare({"plant.inertial",
                 {{"gyro", "count"}, {"accel_x", "count"}, {"accel_y", "count"},
                  {"gyro_true", "rad/s"}, {"accel_x_true", "m/s^2"}, {"accel_y_true", "m/s^2"},
                  {"firing", ""}},
                 false});
  const auto navigation_id = w.declare({"plant.navigation",
                                        {{"x", "count"}, {"y", "count"}, {"heading", "count"},
                                         {"x_true", "m"}, {"y_true", "m"}, {"heading_true", "rad"}},
                                        false});
  for (std::size_t r = 0; r < runs.size(); ++r) {
    const auto& run = runs[r];
    if (markers) {
      const std::array<double, 1> index{static_cast<double>(r + 1)};
      w.write(marker_id, ns(run.inertial.front().t - 0.005), index);
    }
    std::array<double, 42> row{};
    w.write(counters_id, ns(run.inertial.front().t), row);
    const double on = run.drive.front().t;
    const auto loads = ace_counter_loads(plan.runs[r], vehicle);
    for (std::size_t k = 0; k < loads.size(); ++k) {
      for (std::size_t ch = 0; ch < 40; ++ch) row[ch + 2] = loads[k][ch];
      w.write(counters_id, ns(on + static_cast<double>(k) * vehicle.major_cycle), row);
    }
    row.fill(0.0);
    w.write(counters_id, ns(on + static_cast<double>(loads.size()) * vehicle.major_cycle), row);
    for (const auto& s : run.inertial) {
      const std::array<double, 7> v{s.raw[0], s.raw[1], s.raw[2], 0.0, 0.0, 0.0, 0.0};
      w.write(inertial_id, ns(s.t), v);
    }
    for (const auto& f : run.navigation) {
      const auto words = navigation_words(f, vehicle);
      const std::array<double, 6> v{words[0], words[1], words[2], 0.0, 0.0, 0.0};
      w.write(navigation_id, ns(f.t), v);
    }
    if (markers) {
      const std::array<double, 1> none{0.0};
      w.write(marker_id, ns(run.inertial.back().t + 0.001), none);
    }
  }
}

onboard::VehicleConfig log_vehicle(const tests::Campaign& c) {
  auto v = tests::synthetic_vehicle();
  v.navcal = c.sensors.nav_scale;
  return v;
}

TEST_F(CalibFiles, ThePlantLogWithTheAceMarkersGivesTheSameRunsAndFit) {
  const auto c = tests::random_campaign(12);
  const auto plan = tests::standard_plan();
  const auto simulated = tests::simulate(c, plan);
  const auto vehicle = log_vehicle(c);
  write_plant_log(dir_ / "ace.log", simulated, plan, vehicle, true);

  const auto read = read_log(dir_ / "ace.log", LogLayout::from_vehicle(vehicle));
  EXPECT_TRUE(read.warnings.empty());
  ASSERT_EQ(read.runs.size(), simulated.size());
  for (std::size_t r = 0; r < simulated.size(); ++r) {
    const auto& a = read.runs[r];
    const auto& b = simulated[r];
    EXPECT_EQ(a.name, fmt::format("ace.log#{}", r + 1));
    ASSERT_EQ(a.drive.size(), 2u) << a.name;  // reloaded every cycle, it fires on without a break
    for (std::size_t k = 0; k < 2; ++k) {
      EXPECT_NEAR(a.drive[k].t, b.drive[k].t, 1e-9) << a.name;
      EXPECT_EQ(a.drive[k].x, b.drive[k].x);
      EXPECT_EQ(a.drive[k].y, b.drive[k].y);
      EXPECT_EQ(a.drive[k].turn, b.drive[k].turn);
    }
    ASSERT_EQ(a.inertial.size(), b.inertial.size()) << a.name;
    ASSERT_EQ(a.navigation.size(), b.navigation.size()) << a.name;
    EXPECT_EQ(a.inertial[7].raw, b.inertial[7].raw);
    EXPECT_NEAR(a.navigation[3].heading, b.navigation[3].heading, 1e-12);
  }
  FitOptions options;
  options.jackknife = false;
  const auto direct = fit(simulated, options);
  const auto logged = fit(read.runs, options);
  for (std::size_t i = 0; i < parameter_count; ++i)
    EXPECT_LT(std::abs(logged.estimates[i].value - direct.estimates[i].value),
              0.25 * direct.estimates[i].sigma)
        << info(static_cast<Parameter>(i)).name;
}

TEST_F(CalibFiles, WithoutMarkersALogIsSplitAtEachFiring) {
  const auto c = tests::random_campaign(16);
  auto plan = tests::standard_plan();
  for (auto& run : plan.runs)  // turning one way, the base's headings spread over the campaign
    if (run.type == RunKind::rotation) run.direction = 1;
  SimulationOptions continuous;  // the base stays where each run leaves it, as on the floor
  continuous.continuous = true;
  const auto vehicle = log_vehicle(c);
  const auto simulation = simulate_ace(plan, c.plant, c.sensors, vehicle, continuous);
  const auto& simulated = simulation.runs;
  write_plant_log(dir_ / "ace.log", simulated, plan, vehicle, false);

  const auto read = read_log(dir_ / "ace.log", LogLayout::from_vehicle(vehicle));
  EXPECT_TRUE(read.warnings.empty());
  ASSERT_EQ(read.runs.size(), simulated.size());
  for (std::size_t r = 0; r < simulated.size(); ++r) {
    EXPECT_NEAR(read.runs[r].drive.front().t, simulated[r].drive.front().t, 1e-9);
    EXPECT_LT(read.runs[r].inertial.front().t, simulated[r].drive.front().t - 1.0);
  }
  // The headings here rise with time as the accelerometers' biases drift: the jackknife, not
  // the covariance, sees how far that moves the tilt.
  const auto result = fit(read.runs);
  EXPECT_TRUE(result.warnings.empty()) << warnings_of(result);
  const auto truth = true_parameters(c.plant, c.sensors, simulation);
  for (std::size_t i = 0; i < parameter_count; ++i)
    EXPECT_LT(std::abs(z(result.estimates[i], truth[i])), 4.0)
        << info(static_cast<Parameter>(i)).name;
}

TEST_F(CalibFiles, ALogWithoutTheInertialStreamIsAnError) {
  {
    log::Writer w((dir_ / "bare.log").string(), "flatfloor-plant");
    const auto id = w.declare(
        {"plant.navigation", {{"x", "count"}, {"y", "count"}, {"heading", "count"}}, false});
    const std::array<double, 3> v{1, 2, 3};
    w.write(id, 0, v);
  }
  try {
    read_log(dir_ / "bare.log", LogLayout::from_vehicle({}));
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("bare.log: no samples of stream plant.inertial (streams: "
                                    "plant.navigation)"));
  }
}

TEST_F(CalibFiles, ALogStreamWithoutAChannelIsAnError) {
  {
    log::Writer w((dir_ / "bare.log").string(), "flatfloor-plant");
    const auto id = w.declare({"plant.inertial", {{"gyro", "count"}, {"accel_x", "count"}}, false});
    const std::array<double, 2> v{1, 2};
    w.write(id, 0, v);
  }
  try {
    read_log(dir_ / "bare.log", LogLayout::from_vehicle({}));
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("stream plant.inertial has no column 'accel_y' (its columns: "
                                    "gyro, accel_x)"));
  }
}

TEST_F(CalibFiles, AChannelOutsideTheFiringTablesIsAnError) {
  const auto c = tests::random_campaign(13);
  auto plan = tests::standard_plan();
  plan.runs.resize(1);
  const auto vehicle = log_vehicle(c);
  const auto runs = tests::simulate(c, plan);
  write_plant_log(dir_ / "ace.log", runs, plan, vehicle, false);
  auto narrow = vehicle;
  narrow.nthrx = 2;  // channels 1..8 only: the plan's channel 10 is in no table
  narrow.frtblx = {1, 2, 3, 4, 5, 6, 7, 8};
  try {
    read_log(dir_ / "ace.log", LogLayout::from_vehicle(narrow));
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("plant.counters sample 2 (t = 1.5000 s): channel 10 fires, "
                                    "but it is in neither firing table"));
  }
}

// The executive's device log (flatfloor-onboard --log) and its command stream, row by row.
class OnboardLog {
 public:
  explicit OnboardLog(const std::filesystem::path& file)
      : w_(file.string(), "flatfloor-onboard"),
        inertial_(w_.declare(counts("onboard.inertial", {"gyro", "accel_x", "accel_y"}))),
        navigation_(w_.declare(counts("onboard.navigation", {"x", "y", "heading"}))),
        counters_(w_.declare(counts("onboard.counters", channels()))),
        command_(w_.declare({"onboard.command",
                             {{"mode", ""}, {"yaw", "s"}, {"x", "s"}, {"y", "s"}, {"z", "m"},
                              {"pitch", "rad"}, {"roll", "rad"}},
                             false})) {}

  log::Writer& writer() { return w_; }
  void inertial(double t, const std::array<double, 3>& raw) { w_.write(inertial_, ns(t), raw); }
  void navigation(double t, const std::array<double, 3>& words) {
    w_.write(navigation_, ns(t), words);
  }
  // Major cycles [from, to) of a base at rest: a sample and a fix at each cycle's time.
  void at_rest(int from, int to) {
    for (int k = from; k < to; ++k) {
      inertial(0.1 * k, {0.0, 0.0, 0.0});
      navigation(0.1 * k, {0.0, 0.0, 0.0});
    }
  }
  // The ticks each loaded channel (1..40) is loaded with; the others are not loaded.
  void load(double t, const std::vector<std::pair<int, double>>& ticks) {
    std::array<double, 40> row{};
    for (const auto& [channel, n] : ticks) row[static_cast<std::size_t>(channel - 1)] = n;
    w_.write(counters_, ns(t), row);
  }
  void all_off(double t) { load(t, {}); }
  void command(double t, double mode, double yaw = 0.0, double x = 0.0, double y = 0.0) {
    const std::array<double, 7> row{mode, yaw, x, y, 0.0, 0.0, 0.0};
    w_.write(command_, ns(t), row);
  }

 private:
  static log::StreamSpec counts(std::string name, const std::vector<std::string>& columns) {
    log::StreamSpec spec{std::move(name), {}, false};
    for (const auto& c : columns) spec.columns.push_back({c, "count"});
    return spec;
  }
  static std::vector<std::string> channels() {
    std::vector<std::string> names;
    for (int k = 1; k <= 40; ++k) names.push_back(fmt::format("ch{}", k));
    return names;
  }

  log::Writer w_;
  log::StreamId inertial_, navigation_, counters_, command_;
};

void expect_drive(const Run& run, const std::vector<DriveStep>& expected) {
  ASSERT_EQ(run.drive.size(), expected.size()) << run.name;
  for (std::size_t k = 0; k < expected.size(); ++k) {
    EXPECT_NEAR(run.drive[k].t, expected[k].t, 1e-9) << run.name << " step " << k;
    EXPECT_NEAR(run.drive[k].x, expected[k].x, 1e-12) << run.name << " step " << k;
    EXPECT_NEAR(run.drive[k].y, expected[k].y, 1e-12) << run.name << " step " << k;
    EXPECT_NEAR(run.drive[k].turn, expected[k].turn, 1e-12) << run.name << " step " << k;
  }
}

// The default vehicle: a tick of 100 us; X channels 1-3 side 1 forward (+x, +turn), 4-6 side 2
// forward (+x, -turn), 7-9 side 1 reverse, 10-12 side 2 reverse (-x, +turn); Y channels 13-15
// and 16-18 the two sides forward (+y, -+LY/LX), which cancel in turn.
TEST_F(CalibFiles, TheExecutivesCounterLoadsAreTheDrive) {
  {
    OnboardLog log(dir_ / "onboard.log");
    log.at_rest(0, 200);
    const auto marker = log.writer().declare({"ace.run", {{"index", ""}}, false});
    for (const auto& [t, index] : {std::pair{1.0, 1.0}, {5.0, 0.0}, {10.0, 2.0}, {15.0, 0.0}})
      log.writer().write(marker, ns(t), std::array<double, 1>{index});
    // A rotation of five major cycles from one load; another couple's load at 2.2 leaves it
    // counting on.
    log.load(2.0, {{1, 5000}, {10, 5000}});
    log.load(2.2, {{2, 1000}, {11, 1000}});
    // A translation along Y, reloaded as its count runs out, cut short by an all-off.
    std::vector<std::pair<int, double>> y_forward;
    for (int ch = 13; ch <= 18; ++ch) y_forward.push_back({ch, 1000});
    log.load(11.0, y_forward);
    for (auto& [ch, n] : y_forward) n = 8000;
    log.load(11.1, y_forward);
    log.all_off(11.5);
  }
  const auto read = read_log(dir_ / "onboard.log", LogLayout::from_vehicle({}));
  EXPECT_TRUE(read.warnings.empty());
  ASSERT_EQ(read.runs.size(), 2u);
  EXPECT_EQ(read.runs[0].name, "onboard.log#1");
  expect_drive(read.runs[0], {{2.0, 0, 0, 2}, {2.2, 0, 0, 4}, {2.3, 0, 0, 2}, {2.5, 0, 0, 0}});
  EXPECT_EQ(read.runs[0].drive[0].where, 1u);
  EXPECT_EQ(read.runs[0].drive[1].where, 2u);
  EXPECT_EQ(read.runs[1].name, "onboard.log#2");
  expect_drive(read.runs[1], {{11.0, 0, 6, 0}, {11.5, 0, 0, 0}});
}

// Position commands, an ACE span (the still at 3 s, a rotation at 4 s), position commands that
// turn the base a little at 9 s, a second ACE span (a translation along X at 12 s), then rate
// commands; with `ace_run`, the ACE command's markers say otherwise.
void write_commanded_log(const std::filesystem::path& file, bool ace_run) {
  OnboardLog log(file);
  log.at_rest(0, 180);
  for (int k = 0; k < 180; ++k) {
    const double t = 0.1 * k;
    const double mode = t < 2.95 ? 1 : t < 7.95 ? 2 : t < 10.95 ? 1 : t < 15.95 ? 2 : 0;
    log.command(t, mode, t > 3.95 && t < 4.45 ? 0.5 : 0.0, t > 11.95 && t < 12.25 ? 0.3 : 0.0);
  }
  // The control law's last load still fires when the first ACE command comes; that cycle turns
  // it off.
  log.load(2.9, {{13, 2000}});
  log.all_off(3.0);
  log.load(4.0, {{1, 5000}, {10, 5000}});
  log.load(9.0, {{1, 500}, {10, 500}});
  std::vector<std::pair<int, double>> x_forward;
  for (int ch = 1; ch <= 6; ++ch) x_forward.push_back({ch, 3000});
  log.load(12.0, x_forward);
  if (ace_run) {
    const auto marker = log.writer().declare({"ace.run", {{"index", ""}}, false});
    log.writer().write(marker, ns(3.5), std::array<double, 1>{7.0});
    log.writer().write(marker, ns(6.0), std::array<double, 1>{0.0});
  }
}

TEST_F(CalibFiles, TheExecutivesAceCommandsMarkTheRuns) {
  write_commanded_log(dir_ / "onboard.log", false);
  const auto read = read_log(dir_ / "onboard.log", LogLayout::from_vehicle({}));
  EXPECT_TRUE(read.warnings.empty());
  ASSERT_EQ(read.runs.size(), 2u);
  const auto& first = read.runs[0];
  EXPECT_EQ(first.name, "onboard.log#1");
  // From the span's second command: the first cycle stopped the control law's firing.
  EXPECT_NEAR(first.inertial.front().t, 3.1, 1e-9);
  EXPECT_NEAR(first.inertial.back().t, 7.9, 1e-9);
  EXPECT_NEAR(first.navigation.front().t, 3.1, 1e-9);
  expect_drive(first, {{4.0, 0, 0, 2}, {4.5, 0, 0, 0}});
  const auto& second = read.runs[1];
  EXPECT_EQ(second.name, "onboard.log#2");
  EXPECT_NEAR(second.inertial.front().t, 11.1, 1e-9);
  EXPECT_NEAR(second.inertial.back().t, 15.9, 1e-9);
  expect_drive(second, {{12.0, 6, 0, 0}, {12.3, 0, 0, 0}});
}

TEST_F(CalibFiles, TheAceCommandsMarkersDecideOverTheExecutivesCommands) {
  write_commanded_log(dir_ / "onboard.log", true);
  const auto read = read_log(dir_ / "onboard.log", LogLayout::from_vehicle({}));
  ASSERT_EQ(read.runs.size(), 1u);
  EXPECT_EQ(read.runs[0].name, "onboard.log#7");
  EXPECT_NEAR(read.runs[0].inertial.front().t, 3.5, 1e-9);
  EXPECT_NEAR(read.runs[0].inertial.back().t, 5.9, 1e-9);
}

TEST_F(CalibFiles, CommandsWithoutAnAceFiringGiveNoRun) {
  {
    OnboardLog log(dir_ / "onboard.log");
    log.at_rest(0, 100);
    for (int k = 0; k < 100; ++k) log.command(0.1 * k, 1);
    log.load(4.0, {{1, 5000}, {10, 5000}});  // the executive turning the base
  }
  const auto read = read_log(dir_ / "onboard.log", LogLayout::from_vehicle({}));
  EXPECT_TRUE(read.runs.empty());
  ASSERT_EQ(read.warnings.size(), 1u);
  EXPECT_THAT(read.warnings[0], HasSubstr("onboard.log: onboard.command holds no ACE firing "
                                          "command (mode 2): nothing to calibrate from"));
}

std::string read_log_error(const std::filesystem::path& file) {
  try {
    read_log(file, LogLayout::from_vehicle({}));
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

TEST_F(CalibFiles, ALogWithThePlantsAndTheExecutivesStreamsIsAnError) {
  {
    OnboardLog log(dir_ / "both.log");
    log.at_rest(0, 10);
    const auto plant = log.writer().declare(
        {"plant.inertial", {{"gyro", "count"}, {"accel_x", "count"}, {"accel_y", "count"}}, false});
    log.writer().write(plant, ns(1.0), std::array<double, 3>{0.0, 0.0, 0.0});
  }
  EXPECT_THAT(read_log_error(dir_ / "both.log"),
              HasSubstr("both.log: holds both the on-board executive's streams (onboard.inertial) "
                        "and the plant's (plant.inertial); expected the one or the other"));
}

TEST_F(CalibFiles, AnExecutivesLogWithoutItsNavigationIsAnError) {
  {
    OnboardLog log(dir_ / "onboard.log");
    log.inertial(0.1, {0.0, 0.0, 0.0});
    log.load(0.1, {{1, 10}});
  }
  EXPECT_THAT(read_log_error(dir_ / "onboard.log"),
              HasSubstr("onboard.log: no samples of stream onboard.navigation (streams: "
                        "onboard.inertial, onboard.navigation, onboard.counters, onboard.command); "
                        "expected the plant's streams (plant.inertial, plant.navigation, "
                        "plant.counters) or the on-board executive's streams (onboard.inertial, "
                        "onboard.navigation, onboard.counters), all three from one of them"));
}

TEST_F(CalibFiles, AnExecutivesLoadThatIsNoWholeTickCountIsAnError) {
  for (const double bad : {70000.0, 2.5, -1.0}) {
    const auto file = dir_ / fmt::format("onboard{:g}.log", bad);
    {
      OnboardLog log(file);
      log.at_rest(0, 20);
      log.load(1.0, {{1, 500}, {10, 500}});
      log.load(1.2, {{5, bad}});
    }
    EXPECT_THAT(read_log_error(file),
                HasSubstr(fmt::format("onboard.counters sample 2 (t = 1.2000 s): ch5 is {:g}; "
                                      "expected a load of 1..65535 ticks, or 0 for a channel not "
                                      "loaded",
                                      bad)));
  }
}

TEST_F(CalibFiles, AnExecutivesCommandWithoutAKnownModeIsAnError) {
  int logs = 0;
  const auto with = [&](double mode, double yaw) {
    const auto file = dir_ / fmt::format("onboard{}.log", ++logs);
    {
      OnboardLog log(file);
      log.at_rest(0, 20);
      for (int k = 0; k < 3; ++k) log.command(0.1 * k, 2);
      log.command(0.3, mode, yaw);
    }
    return read_log_error(file);
  };
  EXPECT_THAT(with(3, 0), HasSubstr("onboard.command sample 4 (t = 0.3000 s): mode is 3; expected "
                                    "0 (rate), 1 (position) or 2 (ACE firing)"));
  EXPECT_THAT(with(1.5, 0), HasSubstr("onboard.command sample 4 (t = 0.3000 s): mode is 1.5;"));
  EXPECT_THAT(with(-1, 0), HasSubstr("onboard.command sample 4 (t = 0.3000 s): mode is -1;"));
  EXPECT_THAT(with(std::nan(""), 0),
              HasSubstr("onboard.command sample 4 (t = 0.3000 s): mode is nan; expected a number"));
  EXPECT_THAT(with(2, std::nan("")),
              HasSubstr("onboard.command sample 4 (t = 0.3000 s): yaw is nan; expected a number"));
}

TEST_F(CalibFiles, TheExecutivesCommandsAndLoadsOutOfOrderAreAnError) {
  {
    OnboardLog log(dir_ / "commands.log");
    log.at_rest(0, 20);
    log.command(1.0, 2);
    log.command(0.5, 2);
  }
  EXPECT_THAT(read_log_error(dir_ / "commands.log"),
              HasSubstr("onboard.command sample 2 (t = 0.500000 s): out of order, after "
                        "t = 1.000000 s"));
  {
    OnboardLog log(dir_ / "loads.log");
    log.at_rest(0, 20);
    log.load(1.0, {{1, 10}});
    log.all_off(0.5);
  }
  EXPECT_THAT(read_log_error(dir_ / "loads.log"),
              HasSubstr("onboard.counters sample 2 (t = 0.500000 s): out of order, after "
                        "t = 1.000000 s"));
}

// A simulated campaign as the executive logs it on the vehicle: one load per firing (the down
// counters carry it across the major cycles), an ACE command every major cycle of a run, the
// firing's for its duration, and a position command between runs.
void write_onboard_log(const std::filesystem::path& file, const std::vector<Run>& runs,
                       const AcePlan& plan, const onboard::VehicleConfig& vehicle) {
  OnboardLog log(file);
  for (std::size_t r = 0; r < runs.size(); ++r) {
    const auto& run = runs[r];
    const auto& ace = plan.runs[r];
    const double on = run.drive.front().t;
    const double off = run.drive.back().t;
    const double firing = ace.direction * ace.firing_time;
    // The run starts with its span's second command (the first cycle stops the control law):
    // the first just before it, in the simulated runs' back-to-back time.
    log.command(run.inertial.front().t - 0.006, 2);
    for (int k = 0;; ++k) {
      const double t = run.inertial.front().t - 0.005 + k * vehicle.major_cycle;
      if (t > run.inertial.back().t) break;
      const double f = t >= on && t < off ? firing : 0.0;
      log.command(t, 2, ace.type == RunKind::rotation ? f : 0.0,
                  ace.type == RunKind::translation_x ? f : 0.0,
                  ace.type == RunKind::translation_y ? f : 0.0);
    }
    log.command(run.inertial.back().t + 0.001, 1);
    std::vector<std::pair<int, double>> ticks;
    for (const int ch : ace_channels(ace, vehicle)) {
      double n = 0.0;
      for (const auto& cycle : ace_counter_loads(ace, vehicle))
        n += cycle[static_cast<std::size_t>(ch - 1)];
      ticks.push_back({ch, n});
    }
    log.load(on, ticks);
    for (const auto& s : run.inertial) log.inertial(s.t, s.raw);
    for (const auto& f : run.navigation) log.navigation(f.t, navigation_words(f, vehicle));
  }
}

TEST_F(CalibFiles, TheExecutivesLogGivesTheSameRunsAndFitAsThePlants) {
  const auto c = tests::random_campaign(12);
  const auto plan = tests::standard_plan();
  const auto simulated = tests::simulate(c, plan);
  const auto vehicle = log_vehicle(c);
  write_plant_log(dir_ / "plant.log", simulated, plan, vehicle, true);
  write_onboard_log(dir_ / "onboard.log", simulated, plan, vehicle);

  const auto layout = LogLayout::from_vehicle(vehicle);
  const auto plant = read_log(dir_ / "plant.log", layout);
  const auto onboard = read_log(dir_ / "onboard.log", layout);
  EXPECT_TRUE(onboard.warnings.empty());
  ASSERT_EQ(onboard.runs.size(), simulated.size());
  for (std::size_t r = 0; r < simulated.size(); ++r) {
    const auto& a = onboard.runs[r];
    EXPECT_EQ(a.name, fmt::format("onboard.log#{}", r + 1));
    expect_drive(a, simulated[r].drive);
    EXPECT_EQ(a.inertial.size(), simulated[r].inertial.size()) << a.name;
    EXPECT_EQ(a.navigation.size(), simulated[r].navigation.size()) << a.name;
  }
  FitOptions options;
  options.jackknife = false;
  const auto from_plant = fit(plant.runs, options);
  const auto from_onboard = fit(onboard.runs, options);
  // Not exactly equal: a firing's end, one load's ticks here and the sum of a load per cycle's
  // there, differs by up to 1e-14 s, and it falls on an inertial sample's time, where the fit
  // moves by up to about 0.2 sigma (the thrust drop's time).
  for (std::size_t i = 0; i < parameter_count; ++i)
    EXPECT_LT(std::abs(from_onboard.estimates[i].value - from_plant.estimates[i].value),
              0.5 * from_plant.estimates[i].sigma)
        << info(static_cast<Parameter>(i)).name;
}

// The runs in the CSV layout: a row per inertial sample, the fix on the same row when there is one.
void write_csv(const std::filesystem::path& file, const std::vector<Run>& runs) {
  std::ofstream out(file);
  out << "run,t,gyro,accel_x,accel_y,nav_x,nav_y,nav_heading,fire_x,fire_y,fire_turn\n";
  for (const auto& run : runs) {
    std::size_t fix = 0, step = 0;
    DriveStep drive;
    for (const auto& s : run.inertial) {
      while (step < run.drive.size() && run.drive[step].t <= s.t + 1e-9) drive = run.drive[step++];
      out << run.name << ',' << fmt::format("{},{},{},{},", s.t, s.raw[0], s.raw[1], s.raw[2]);
      if (fix < run.navigation.size() && run.navigation[fix].t == s.t) {
        const auto& f = run.navigation[fix++];
        out << fmt::format("{},{},{}", f.x, f.y, f.heading);
      } else {
        out << ",,";
      }
      out << ',' << drive.x << ',' << drive.y << ',' << drive.turn << '\n';
    }
  }
}

int run_cli(const std::string& arguments, const std::filesystem::path& output) {
  const auto command = fmt::format("{}/bin/flatfloor-calib {} >{} 2>&1", FLATFLOOR_BINARY_DIR,
                                   arguments, output.string());
  const int status = std::system(command.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::filesystem::path vehicle_file(const std::filesystem::path& dir,
                                   const onboard::VehicleConfig& v) {
  const auto source = std::filesystem::path(FLATFLOOR_SOURCE_DIR) / "config" / "vehicle.toml";
  auto text = tests::read_text(source);
  text = tests::replaced(text, "navcal = [1.0, 1.0, 1.0]",
                         fmt::format("navcal = [{}, {}, {}]", v.navcal[0], v.navcal[1],
                                     v.navcal[2]));
  text = tests::replaced(text, "sclx = 1000.0", fmt::format("sclx = {:.1f}", v.sclx));
  text = tests::replaced(text, "scly = 1000.0", fmt::format("scly = {:.1f}", v.scly));
  const auto file = dir / "vehicle.toml";
  std::ofstream(file) << text;
  return file;
}

TEST_F(CalibFiles, TheCommandLineFitsALogAndWritesItsFiles) {
  const auto c = tests::random_campaign(14);
  const auto plan = tests::standard_plan();
  const auto vehicle = log_vehicle(c);
  write_plant_log(dir_ / "ace.log", tests::simulate(c, plan), plan, vehicle, true);
  const auto config = vehicle_file(dir_, vehicle);
  const int code =
      run_cli(fmt::format("{} --vehicle {} -o {} --fragment {} --plots {} --no-jackknife",
                          (dir_ / "ace.log").string(), config.string(),
                          (dir_ / "result.json").string(), (dir_ / "calibration.toml").string(),
                          (dir_ / "plots").string()),
              dir_ / "out.txt");
  const auto out = tests::read_text(dir_ / "out.txt");
  EXPECT_EQ(code, 0) << out;
  EXPECT_THAT(out, HasSubstr("10 of 10 runs used"));
  EXPECT_THAT(out, HasSubstr("gyro_scale"));
  EXPECT_TRUE(std::filesystem::exists(dir_ / "result.json"));
  EXPECT_TRUE(std::filesystem::exists(dir_ / "calibration.toml"));
  EXPECT_TRUE(std::filesystem::exists(dir_ / "plots" / "run_10_bins.csv"));
}

TEST_F(CalibFiles, TheCommandLineReadsTheCsvLayout) {
  const auto c = tests::random_campaign(15);
  write_csv(dir_ / "runs.csv", tests::simulate(c, tests::standard_plan()));
  const int code = run_cli(fmt::format("--csv {} -o {} --no-jackknife -q",
                                       (dir_ / "runs.csv").string(),
                                       (dir_ / "result.json").string()),
                           dir_ / "out.txt");
  const auto out = tests::read_text(dir_ / "out.txt");
  EXPECT_EQ(code, 0) << out;
  const auto json = nlohmann::json::parse(tests::read_text(dir_ / "result.json"));
  const auto& gyro_scale = json.at("parameters")[0];
  EXPECT_LT(std::abs(gyro_scale.at("value").get<double>() - c.sensors.gyro.scale),
            4.0 * gyro_scale.at("sigma").get<double>());
}

TEST_F(CalibFiles, TheCommandLineSaysWhatIsWrong) {
  std::ofstream(dir_ / "empty.log") << "";
  const auto result = (dir_ / "r.json").string();
  EXPECT_EQ(run_cli(fmt::format("{} -o {}", (dir_ / "empty.log").string(), result),
                    dir_ / "out.txt"),
            1);
  EXPECT_THAT(tests::read_text(dir_ / "out.txt"), HasSubstr("reading a log needs --vehicle FILE"));
  std::ofstream(dir_ / "bad.csv") << "run,t\n";
  EXPECT_EQ(run_cli(fmt::format("--csv {} -o {}", (dir_ / "bad.csv").string(), result),
                    dir_ / "out.txt"),
            1);
  EXPECT_THAT(tests::read_text(dir_ / "out.txt"), HasSubstr("bad.csv:1: missing column 'gyro'"));
  EXPECT_FALSE(std::filesystem::exists(dir_ / "r.json"));
  // A bad command line is 2, as in every program (CLI11's own code for a missing file is 105).
  EXPECT_EQ(run_cli(fmt::format("{} -o {}", (dir_ / "no-such.log").string(), result),
                    dir_ / "out.txt"),
            2);
  EXPECT_THAT(tests::read_text(dir_ / "out.txt"), HasSubstr("no-such.log"));
}

}  // namespace
}  // namespace flatfloor::calib
