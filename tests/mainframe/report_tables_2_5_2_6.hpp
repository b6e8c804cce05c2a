#pragma once
// Report Tables 2-5 and 2-6 (lines 604-632) as printed, 4 decimals, for the golden tests of SVX
// (test_tables_svx.cpp) and of the hand scripts that fly them (test_hand_scripts.cpp).

#include <cstdio>
#include <string>

namespace flatfloor::mainframe::test {

constexpr int kCyclesPerRow = 40;  // the tables print every 4 s; a major cycle is 0.1 s

// The report prints F-format with 4 decimals; compare the same digits.
inline std::string four_decimals(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%.4f", value);
  return text;
}

// Table 2-5 (lines 604-618): pure pitch, Time, Pitch, X, Z in flat floor coordinates.
struct PitchRow {
  int time_s;
  const char* pitch;
  const char* x;
  const char* z;
};
constexpr PitchRow kTable25[] = {
    {0, "0.0000", "5.0000", "2.4384"},  {4, "0.0698", "5.0010", "2.3852"},
    {8, "0.1396", "5.0074", "2.3324"},  {12, "0.2094", "5.0167", "2.2800"},
    {16, "0.2793", "5.0295", "2.2284"}, {20, "0.3491", "5.0460", "2.1778"},
    {24, "0.4189", "5.0659", "2.1285"},
};
// X at 4 s is a misprint of 5.0019 (docs/omm-svx.md): excluded from the comparison.
inline bool is_table25_typo(int time_s, const std::string& column) { return time_s == 4 && column == "X"; }

// Table 2-6 (lines 620-632): X, Y, Z, Yaw.
struct TranslateYawRow {
  int time_s;
  const char* x;
  const char* y;
  const char* z;
  const char* yaw;
};
constexpr TranslateYawRow kTable26[] = {
    {0, "0.0000", "11.6680", "2.4384", "0.0000"}, {4, "0.2752", "11.2418", "2.4390", "0.3470"},
    {8, "1.0709", "11.0039", "2.4433", "0.6940"}, {12, "2.2919", "11.1199", "2.4545", "1.0410"},
    {16, "3.7925", "11.7135", "2.4750", "1.3880"}, {20, "5.3934", "12.8512", "2.5062", "1.7350"},
    {24, "6.9035", "14.5350", "2.5480", "2.0820"},
};

}  // namespace flatfloor::mainframe::test
