#pragma once
// The plant's configuration file (config/plant.toml, docs/plant.md): TOM-B's body and the ch. 4.4
// effects, the propellant, the floor, where TOM-B starts, the sensors, the resolvers and the
// device nodes. The built-in defaults are the file's values.

#include <array>
#include <cstddef>
#include <filesystem>
#include <string>

#include "flatfloor/config/error.hpp"
#include "flatfloor/plant/dynamics.hpp"
#include "flatfloor/plant/sensors.hpp"

namespace flatfloor::plant {

// What the resolver node reads: motor position = counts * scale + offset, counts of 1/65536
// turn (the executive's MTRPCL/MTRPOF), quantised to `bits` a turn by the converter.
struct ResolverModel {
  std::array<double, motor_count> scale{1e-5, 1e-5, 1e-5};  // m or rad per count
  std::array<double, motor_count> offset{0.0, 0.0, 0.0};
  int bits = 12;
  friend bool operator==(const ResolverModel&, const ResolverModel&) = default;
};

// The device nodes' CAN identifiers (drivers::NodeIds' defaults, docs/can.md).
struct NodeIdSettings {
  int counters = 0x10;
  int dacs = 0x11;
  int resolvers = 0x12;
  int inertial = 0x13;
  int navigation = 0x14;
  friend bool operator==(const NodeIdSettings&, const NodeIdSettings&) = default;
};

struct PlantSettings {
  // The thruster corners (+/-ly, +/-lx), m: body.thrusters is corner_thrusters(lx, ly).
  double lx = 32 * 0.0254;
  double ly = 31 * 0.0254;
  PlantConfig body;
  BodyState initial;         // position and yaw; at rest
  SensorModel sensors;
  int inertial_samples = 6;  // per channel per major cycle (GYRBUF: 3 x 6)
  ResolverModel resolvers;
  NodeIdSettings nodes;
  friend bool operator==(const PlantSettings&, const PlantSettings&) = default;
};

// The values of config/plant.toml.
PlantSettings default_settings();

// Every key is required; an unknown key, a wrong type or an out-of-range value is a
// config::ConfigError naming the file, the line and what was expected.
PlantSettings load_settings(const std::filesystem::path& file);

// The checks that involve several values (the dynamics', the sensors', TOM-B inside the floor);
// throws config::ConfigError naming `source`.
void validate(const PlantSettings& settings, const std::string& source);

}  // namespace flatfloor::plant
