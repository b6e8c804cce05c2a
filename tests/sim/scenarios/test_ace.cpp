// flatfloor ace: a plan becomes the command sequence the executive flies (a position command to
// the run's heading, then ACE still, firing, coast), with the run markers; the ACE log keeps the
// plant's samples, firings and fixes and places the markers among them.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <sstream>

#include "flatfloor/log/log.hpp"
#include "flatfloor/sim/ace.hpp"
#include "temp_dir.hpp"

namespace flatfloor::sim {
namespace {

using ::testing::HasSubstr;

class Ace : public tests::TempDirTest {
 protected:
  Ace() : TempDirTest("flatfloor-ace") {}
  calib::AcePlan plan(const std::string& runs) {
    return calib::load_ace_plan(write("plan.toml", "[defaults]\nthrusters = 3\nstill_before = 2.0\n"
                                                   "still_after = 1.0\ncoast_limit = 10.0\n" + runs));
  }
};

TEST_F(Ace, EachRunIsAHeadingThenAStillAFiringAndACoast) {
  const auto p = plan("[[run]]\ntype = \"translation_x\"\ndirection = \"reverse\"\nfiring_time = 1.5\n"
                      "heading = 0.5\n[[run]]\ntype = \"rotation\"\ndirection = \"ccw\"\n"
                      "firing_time = 0.25\nheading = 0.0\n");
  const auto s = ace_schedule(p, onboard::VehicleConfig{}, 30.0);
  EXPECT_EQ(s.commands_csv,
            "t,yaw,x,y,z,pitch,roll,mode\n"
            "0,0.5,0,0,0,0,0,1\n"     // run 1: to its heading, the executive's own control
            "30,0,0,0,0,0,0,2\n"      // still
            "32,0,-1.5,0,0,0,0,2\n"   // the firing, reverse along X, repeated 1 s past its end
            "34.5,0,0,0,0,0,0,2\n"    // the coast
            "44.5,0,0,0,0,0,0,1\n"    // run 2 (coast limit 10 s, still after 1 s)
            "74.5,0,0,0,0,0,0,2\n"
            "76.5,0.25,0,0,0,0,0,2\n"
            "77.75,0,0,0,0,0,0,2\n");
  ASSERT_EQ(s.markers.size(), 4u);
  EXPECT_EQ(s.markers[1].t, 30.0);
  EXPECT_EQ(s.markers[1].run, 1);
  EXPECT_EQ(s.markers[2].run, 0);
  EXPECT_EQ(s.markers[3].t, 74.5);
  EXPECT_EQ(s.markers[3].run, 2);
  EXPECT_DOUBLE_EQ(s.duration, 87.75);
}

TEST_F(Ace, RefusesWhatTheExecutiveCannotFire) {
  const auto one = calib::load_ace_plan(write("one.toml", "[[run]]\ntype = \"translation_y\"\n"
                                                          "direction = \"forward\"\nfiring_time = 1.0\n"
                                                          "thrusters = 1\nheading = 0.0\n"));
  try {
    ace_schedule(one, onboard::VehicleConfig{}, 30.0);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("run 1: 1 thruster(s) per side, but the executive's ACE "
                                    "firing fires all 3 of a side (vehicle NTHRY)"));
  }
  const auto long_one = plan("[[run]]\ntype = \"rotation\"\ndirection = \"cw\"\nfiring_time = 3.3\nheading = 0.0\n");
  EXPECT_THROW(
      {
        try {
          ace_schedule(long_one, onboard::VehicleConfig{}, 30.0);
        } catch (const std::invalid_argument& e) {
          EXPECT_THAT(e.what(), HasSubstr("run 1: a 3.3 s firing is 33000 down-counter counts"));
          throw;
        }
      },
      std::invalid_argument);
  EXPECT_THROW(ace_schedule(long_one, onboard::VehicleConfig{}, 0.0), std::invalid_argument);
}

TEST_F(Ace, TheAceLogKeepsThePlantsSamplesAndPlacesTheMarkers) {
  const auto plant = (dir_ / "plant.fflog").string();
  {
    log::Writer w(plant, "flatfloor-plant");
    const auto state = w.declare({"plant.state", {{"x", "m"}}});
    const auto inertial = w.declare({"plant.inertial", {{"gyro", "count"}}});
    for (int k = 0; k < 5; ++k) {
      w.write(state, k * 1'000'000'000LL, std::vector<double>{0.1 * k});
      w.write(inertial, k * 1'000'000'000LL, std::vector<double>{10.0 * k});
    }
  }
  AceSchedule s;
  s.markers = {{0.0, 0}, {2.5, 1}};
  const auto out = dir_ / "ace.fflog";
  EXPECT_EQ(write_ace_log(plant, s, out), "");
  log::Reader r(out.string());
  std::vector<std::string> order;
  log::Sample sample;
  while (r.next(sample))
    order.push_back(r.streams()[sample.stream].name + "@" + std::to_string(sample.t_ns / 500'000'000));
  EXPECT_EQ(order, (std::vector<std::string>{"ace.run@0", "plant.inertial@0", "plant.inertial@2",
                                             "plant.inertial@4", "ace.run@5", "plant.inertial@6",
                                             "plant.inertial@8"}));
  EXPECT_EQ(log::read_stream(out.string(), "ace.run").at(1).values, std::vector<double>{1.0});
}

}  // namespace
}  // namespace flatfloor::sim
