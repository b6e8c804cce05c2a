#pragma once
// The hand controller of report §2.5 A and Table 2-2: 12 bits, read once per major cycle.

#include <bitset>
#include <filesystem>
#include <vector>

#include <Eigen/Core>

#include "flatfloor/mainframe/config.hpp"

namespace flatfloor::mainframe {

// Bit k of Table 2-2 (1-based) is word[k - 1]: bits 1-6 translation +1 -1 +2 -2 +3 -3,
// bits 7-12 rotation +roll -roll +pitch -pitch +yaw -yaw.
using HandWord = std::bitset<12>;

// What the operator asks of the OMV during one major cycle, body frame (HNDCTL's A and W).
struct BodyDemand {
  Eigen::Vector3d acceleration = Eigen::Vector3d::Zero();  // m/s^2
  Eigen::Vector3d rate = Eigen::Vector3d::Zero();          // rad/s
};

// HNDCTL/FUDGE: +/- the configured acceleration and body rate per axis; both bits of an axis on
// means that axis off.
BodyDemand decode(const HandWord& word, const ModelParameters& model);

// HNDSGL.DAT: one line per major cycle, 12 digits 0/1 in Table 2-2's order; spaces and tabs are
// allowed anywhere on the line, and a CR before the LF is dropped. A blank line is an error, not a
// neutral word or the end (docs/omm-svx.md); an empty file is zero major cycles. Throws InputError
// naming the file and line (and column, for a bad character) for anything else.
std::vector<HandWord> read_hand_file(const std::filesystem::path& file);

class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace flatfloor::mainframe
