#pragma once
// What the fit writes (docs/calibration.md, "Output"): the result as JSON, the on-board config
// fragment (INITOM's SNRC/SNRB) that `flatfloor-onboard --calibration FILE` overlays on the
// vehicle file, and the CSV files tools/plot_calib.py plots. Each throws std::runtime_error
// naming the file it cannot write.

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "flatfloor/calib/fit.hpp"
#include "flatfloor/onboard/vehicle_config.hpp"

namespace flatfloor::calib {

void write_result_json(const FitResult& result, const std::vector<std::string>& inputs,
                       const std::filesystem::path& file);

// [initom] snrc and snrb. A scale or offset the fit could not determine is taken from `base`
// (the vehicle config) and the file's comment says so; without `base` that is an InputError.
void write_fragment(const FitResult& result, const std::optional<onboard::VehicleConfig>& base,
                    const std::filesystem::path& file);

// DIR/parameters.csv (name, unit, value, sigma, fitted), DIR/runs.csv (index, name, kind, used,
// heading), DIR/segments.csv (index, kind, begin, end), and per used run DIR/run_<k>_bins.csv
// (measured and modelled traces, normalized residuals) and DIR/run_<k>_fixes.csv (navigation
// against model). Creates DIR.
void write_plot_data(const FitResult& result, const std::filesystem::path& dir);

}  // namespace flatfloor::calib
