#include "flatfloor/can/frame.hpp"

#include <algorithm>

namespace flatfloor::can {

bool Frame::operator==(const Frame& other) const {
  // Bytes beyond the DLC are not part of the frame; the timestamp is when, not what.
  return id == other.id && extended == other.extended && remote == other.remote &&
         error == other.error && dlc == other.dlc &&
         std::equal(data.begin(), data.begin() + std::min<std::size_t>(dlc, max_dlc),
                    other.data.begin());
}

std::uint32_t raw_id(const Frame& frame) {
  if (frame.error) return (frame.id & eff_mask) | err_flag;
  std::uint32_t id = frame.id & (frame.extended ? eff_mask : sff_mask);
  if (frame.extended) id |= eff_flag;
  if (frame.remote) id |= rtr_flag;
  return id;
}

bool matches(const Filter& filter, const Frame& frame) {
  const std::uint32_t mask = filter.mask;
  const bool equal = (raw_id(frame) & mask) == (filter.id & mask);
  return (filter.id & inv_filter) != 0 ? !equal : equal;
}

}  // namespace flatfloor::can
