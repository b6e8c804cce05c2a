#include "flatfloor/calib/run.hpp"

#include <fmt/format.h>

namespace flatfloor::calib {

std::string_view channel_name(std::size_t channel) {
  constexpr std::string_view names[channel_count] = {"gyro", "accel_x", "accel_y"};
  return channel < channel_count ? names[channel] : "?";
}

std::string_view kind_name(RunKind kind) {
  switch (kind) {
    case RunKind::rotation: return "rotation";
    case RunKind::translation_x: return "translation_x";
    case RunKind::translation_y: return "translation_y";
  }
  return "?";
}

std::string describe(const Run& run, std::uint64_t where, double t) {
  return fmt::format("run '{}' ({}), {} {} (t = {:.4f} s)", run.name, run.source, run.where,
                     where, t);
}

}  // namespace flatfloor::calib
