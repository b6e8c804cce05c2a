#include "flatfloor/calib/output.hpp"

#include <cmath>
#include <stdexcept>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "flatfloor/log/output.hpp"

namespace flatfloor::calib {
namespace {

nlohmann::json number(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
}

// Shortest text that reads back to the same double; "nan" for a missing value (CSV only).
std::string text(double v) { return std::isfinite(v) ? fmt::format("{}", v) : "nan"; }

}  // namespace

void write_result_json(const FitResult& r, const std::vector<std::string>& inputs,
                       const std::filesystem::path& file) {
  using nlohmann::json;
  json parameters = json::array();
  for (std::size_t i = 0; i < parameter_count; ++i) {
    const auto& e = r.estimates[i];
    const auto& about = info(static_cast<Parameter>(i));
    parameters.push_back({{"name", about.name},
                          {"unit", about.unit},
                          {"value", number(e.value)},
                          {"sigma", number(e.sigma)},
                          {"sigma_covariance", number(e.sigma_covariance)},
                          {"sigma_jackknife", number(e.sigma_jackknife)},
                          {"fitted", e.fitted}});
  }
  json names = json::array();
  for (const auto p : r.correlated) names.push_back(info(p).name);
  json matrix = json::array();
  for (Eigen::Index i = 0; i < r.correlation.rows(); ++i) {
    json row = json::array();
    for (Eigen::Index j = 0; j < r.correlation.cols(); ++j)
      row.push_back(number(r.correlation(i, j)));
    matrix.push_back(row);
  }
  json runs = json::array();
  for (const auto& run : r.runs) {
    json segments = json::array();
    for (const auto& s : run.segments)
      segments.push_back({{"kind", segment_name(s.kind)}, {"begin", s.begin}, {"end", s.end}});
    runs.push_back({{"name", run.name},
                    {"kind", kind_name(run.kind)},
                    {"used", run.used},
                    {"heading", number(run.used ? run.heading : NAN)},
                    {"accel_bias", {number(run.used ? run.bias[0] : NAN),
                                    number(run.used ? run.bias[1] : NAN)}},
                    {"segments", segments}});
  }
  const auto& o = r.options;
  const json out = {
      {"format", "flatfloor-calib result"},
      {"version", 1},
      {"inputs", inputs},
      {"parameters", parameters},
      {"correlation", {{"parameters", names}, {"matrix", matrix}}},
      {"noise",
       {{"gyro", r.inertial_noise[gyro]},
        {"accel_x", r.inertial_noise[accel_x]},
        {"accel_y", r.inertial_noise[accel_y]},
        {"unit", "count per sample"},
        {"navigation_position", r.navigation_noise[0]},
        {"navigation_heading", r.navigation_noise[2]},
        {"accel_bias_spread", {r.accel_bias_spread[0], r.accel_bias_spread[1]}}}},
      {"reduced_chi_square", number(r.reduced_chi_square)},
      {"residuals", r.residuals},
      {"free_parameters", r.free_parameters},
      {"runs", runs},
      {"warnings", r.warnings},
      {"solver", {{"brief", r.solver_brief}, {"full", r.solver_full}}},
      {"options",
       {{"bin_width", o.bin_width},
        {"loss", o.loss == Loss::huber ? "huber" : o.loss == Loss::cauchy ? "cauchy" : "none"},
        {"loss_scale", o.loss_scale},
        {"jackknife", o.jackknife}}},
  };
  log::write_output(file, [&](std::ostream& stream) { stream << out.dump(2) << '\n'; });
}

void write_fragment(const FitResult& r, const std::optional<onboard::VehicleConfig>& base,
                    const std::filesystem::path& file) {
  std::array<double, channel_count> snrc{}, snrb{};
  std::vector<std::string> kept;
  for (std::size_t c = 0; c < channel_count; ++c) {
    const auto& scale = r.estimates[2 * c];
    const auto& offset = r.estimates[2 * c + 1];
    snrc[c] = scale.value;
    snrb[c] = offset.value;
    const bool have_scale = std::isfinite(scale.value);
    const bool have_offset = offset.fitted && std::isfinite(offset.value);
    if (have_scale && have_offset) {
      if (!scale.fitted) kept.push_back(fmt::format("{} scale (the prior)", channel_name(c)));
      continue;
    }
    if (!base)
      throw InputError(fmt::format("{}: cannot write the on-board fragment: {} was not calibrated "
                                   "(see the warnings) and no vehicle config (--vehicle) gives a "
                                   "value to keep",
                                   file.string(), channel_name(c)));
    snrc[c] = base->snrc[c];
    snrb[c] = base->snrb[c];
    kept.push_back(fmt::format("{} (the vehicle config's)", channel_name(c)));
  }
  log::write_output(file, [&](std::ostream& out) {
  out << "# flatfloor-calib: the sensors' scale and offset for INITOM "
         "(value = raw * SNRC + SNRB).\n"
         "# Load it over the vehicle file: flatfloor-onboard --config config/vehicle.toml "
         "--calibration THIS_FILE\n";
  for (const auto& k : kept) out << "# not calibrated, kept: " << k << '\n';
  out << fmt::format("# reduced chi-square {:.3f}; sigmas (1 sigma) in the result file\n",
                     r.reduced_chi_square);
  out << "[initom]\n";
  out << fmt::format("snrc = [{:.17g}, {:.17g}, {:.17g}]  # gyro rad/s, accel x, y m/s^2 "
                     "per count\n",
                     snrc[0], snrc[1], snrc[2]);
  out << fmt::format("snrb = [{:.17g}, {:.17g}, {:.17g}]  # rad/s, m/s^2, m/s^2\n", snrb[0],
                     snrb[1], snrb[2]);
  });
}

void write_plot_data(const FitResult& r, const std::filesystem::path& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec)
    throw std::runtime_error(
        fmt::format("{}: cannot create the folder: {}", dir.string(), ec.message()));

  const auto write = [&](const std::string& name, const auto& body) {
    log::write_output(dir / name, body);
  };
  write("parameters.csv", [&](std::ostream& out) {
    out << "name,unit,value,sigma,fitted\n";
    for (std::size_t i = 0; i < parameter_count; ++i) {
      const auto& e = r.estimates[i];
      const auto& about = info(static_cast<Parameter>(i));
      out << about.name << ',' << about.unit << ',' << text(e.value) << ',' << text(e.sigma) << ','
          << (e.fitted ? 1 : 0) << '\n';
    }
  });
  write("runs.csv", [&](std::ostream& out) {
    out << "index,name,kind,used,heading\n";
    for (std::size_t k = 0; k < r.runs.size(); ++k) {
      const auto& run = r.runs[k];
      out << k + 1 << ',' << run.name << ',' << kind_name(run.kind) << ',' << (run.used ? 1 : 0)
          << ',' << text(run.used ? run.heading : NAN) << '\n';
    }
  });
  write("segments.csv", [&](std::ostream& out) {
    out << "index,kind,begin,end\n";
    for (std::size_t k = 0; k < r.runs.size(); ++k)
      for (const auto& s : r.runs[k].segments)
        out << k + 1 << ',' << segment_name(s.kind) << ',' << text(s.begin) << ','
            << text(s.end) << '\n';
  });
  for (std::size_t k = 0; k < r.runs.size(); ++k) {
    const auto& run = r.runs[k];
    if (!run.used) continue;
    write(fmt::format("run_{}_bins.csv", k + 1), [&](std::ostream& out) {
      out << "begin,end,kind";
      for (std::size_t c = 0; c < channel_count; ++c) {
        const auto name = channel_name(c);
        out << ',' << name << "_measured," << name << "_model," << name << "_residual";
      }
      out << '\n';
      for (const auto& b : run.bins) {
        out << text(b.begin) << ',' << text(b.end) << ',' << segment_name(b.kind);
        for (std::size_t c = 0; c < channel_count; ++c)
          out << ',' << text(b.measured[c]) << ',' << text(b.modelled[c]) << ','
              << text(b.residual[c]);
        out << '\n';
      }
    });
    write(fmt::format("run_{}_fixes.csv", k + 1), [&](std::ostream& out) {
      out << "t,heading,heading_model,along,along_model\n";
      for (const auto& f : run.fixes)
        out << text(f.t) << ',' << text(f.heading) << ',' << text(f.heading_model) << ','
            << text(f.along) << ',' << text(f.along_model) << '\n';
    });
  }
}

}  // namespace flatfloor::calib
