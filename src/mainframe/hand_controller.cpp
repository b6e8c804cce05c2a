// HNDCTL and FUDGE (listing lines 3549 and 3726); the file format is docs/omm-svx.md's "HNDSGL.DAT".

#include "flatfloor/mainframe/hand_controller.hpp"

#include <fstream>
#include <string>

namespace flatfloor::mainframe {

namespace {

// FUDGE: bits k and k+1 (0-based here) are the + and - of one axis; both on or both off is
// neither, as the listing's T = SL(K) + SL(K+1), IF (T .EQ. 1) does.
Eigen::Vector3d fudge(const HandWord& word, std::size_t first_bit, const Eigen::Vector3d& size) {
  Eigen::Vector3d r = Eigen::Vector3d::Zero();
  for (int j = 0; j < 3; ++j) {
    const bool plus = word[first_bit + 2 * j];
    const bool minus = word[first_bit + 2 * j + 1];
    if (plus != minus) r[j] = plus ? size[j] : -size[j];
  }
  return r;
}

std::string describe(char c) {
  const auto code = static_cast<unsigned char>(c);
  if (code >= 0x21 && code <= 0x7e) return std::string("'") + c + "'";
  return "byte " + std::to_string(code);
}

[[noreturn]] void fail(const std::filesystem::path& file, std::size_t line, const std::string& what) {
  throw InputError(file.string() + ":" + std::to_string(line) + ": " + what);
}

HandWord parse_line(const std::string& text, const std::filesystem::path& file, std::size_t line) {
  HandWord word;
  std::size_t digits = 0;
  for (std::size_t column = 0; column < text.size(); ++column) {
    const char c = text[column];
    if (c == ' ' || c == '\t') continue;
    if (c != '0' && c != '1')
      fail(file, line, "column " + std::to_string(column + 1) + ": " + describe(c) +
                           " where a hand-controller bit (0 or 1) was expected");
    if (digits == word.size())
      fail(file, line, "more than 12 bits; expected exactly 12 digits 0/1");
    word[digits++] = c == '1';
  }
  if (digits == 0)
    fail(file, line, "blank line; expected 12 digits 0/1 (000000000000 for no command)");
  if (digits != word.size())
    fail(file, line, std::to_string(digits) + " bits; expected exactly 12 digits 0/1");
  return word;
}

}  // namespace

BodyDemand decode(const HandWord& word, const ModelParameters& model) {
  return {fudge(word, 0, model.acceleration), fudge(word, 6, model.body_rate)};
}

std::vector<HandWord> read_hand_file(const std::filesystem::path& file) {
  std::error_code ec;
  if (std::filesystem::is_directory(file, ec))
    throw InputError(file.string() + ": a folder, not a hand-controller file");
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InputError(file.string() + ": cannot open the hand-controller file");
  std::vector<HandWord> words;
  std::string text;
  for (std::size_t line = 1; std::getline(in, text); ++line) {
    if (!text.empty() && text.back() == '\r') text.pop_back();
    words.push_back(parse_line(text, file, line));
  }
  if (in.bad()) throw InputError(file.string() + ": read error");
  return words;
}

}  // namespace flatfloor::mainframe
