// OMM (report ch. 2, Appendix 4). docs/omm-svx.md gives the equations, the frames, and every place where
// Integrator::report follows the printed listing rather than the text. Line numbers are those of
// the report's .txt file. This file is compiled with -ffp-contract=off: the report integrator must
// round after every operation as the FORTRAN did, or it drifts from the report's printed digits.

#include "flatfloor/mainframe/omm.hpp"

#include "flatfloor/mainframe/omm_math.hpp"

#include <array>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>
#include <variant>

namespace flatfloor::mainframe {

namespace {

using omm::Vector6d;

// MOTION's 2 pi (line 4128): PI = 355.0 / 113.0 divides two REAL*4 constants, in single precision.
constexpr double listing_two_pi = static_cast<double>(355.0f / 113.0f) * 2.0;

// MOTION's bookkeeping (lines 4139-4141): E grows by the rate times the time and is brought back
// by 2 pi when it passes 2 pi; negative angles are left as they are.
void advance_euler(Eigen::Vector3d& e, const Eigen::Vector3d& step, double two_pi) {
  for (int j = 0; j < 3; ++j) {
    e[j] += step[j];
    if (e[j] > two_pi) e[j] -= two_pi;
  }
}

// The listing's method: MOTION (line 4112) turns the body N times per major cycle and stores the
// LVF acceleration after each turn; SOLVE (line 4363) takes N steps of the 3-step Adams-Bashforth
// method over them; INNIT (line 4451) starts it on the first call; F (line 4581) is eq. 8.
// Interleaving MOTION's and SOLVE's loops changes nothing: the attitude never depends on the
// translation, and SOLVE's step I only reads the accelerations stored before it.
class ReportIntegrator {
 public:
  ReportIntegrator(const MainframeConfig& config, double omega, const Eigen::Vector4d& q0)
      : n_(config.model.minor_steps),
        // H = CYCLE / FLOAT(STEP) (line 4126): H is implicitly REAL (MOTION's symbol table, line
        // 4192), as in ADAM (DATA N,H, line 5141; symbol table line 5192).
        h_(minor_step_of(config)),
        hd12_(h_ / 12.0),  // HD12 = DBLE(H)/12.0, line 4488
        omega_(omega),
        wx2_(2 * omega),
        wxw_(omega * omega),
        wxwx3_(3 * wxw_),
        // INNIT's DO J = 1,6 (line 4499) runs over the 3 rows of AA(3,13): AA(4..6,3) is AA(1..3,4),
        // where SOLVE has just packed the first acceleration of the run.
        zero_first_acceleration_(config.report_emulation.innit_zeroes_first_acceleration),
        q_(q0),
        e_(config.initial.euler) {
    innit(config.initial.position, config.initial.velocity);
  }

  void major_cycle(const BodyDemand& demand) {
    const Eigen::Vector3d ww = demand.rate * h_;  // WW(J) = W(J) * H
    if (ww != ww_) {
      ww_ = ww;
      qq_ = omm::detq(ww_);  // the same turn every minor step: DETQ once per demand
    }
    for (int kk = 0; kk < n_; ++kk) {
      advance_euler(e_, ww_, listing_two_pi);
      q_ = omm::updq(q_, qq_);
      Eigen::Vector3d aa = omm::dmul(omm::dcsinv(q_), demand.acceleration);
      if (zero_first_acceleration_) {
        aa.setZero();
        zero_first_acceleration_ = false;
      }
      // U(J,I) = U(J,I-1) + HD12*(23*F(J,I-1)-16*F(J,I-2)+5*F(J,I-3)), line 4396.
      Vector6d u;
      for (int j = 0; j < 6; ++j)
        u[j] = u_[j] + hd12_ * (23 * f_[0][j] - 16 * f_[1][j] + 5 * f_[2][j]);
      f_[2] = f_[1];
      f_[1] = f_[0];
      f_[0] = f(u, aa);
      u_ = u;
    }
  }

  Eigen::Vector3d position() const { return {u_[0], u_[2], u_[4]}; }
  Eigen::Vector3d velocity() const { return {u_[1], u_[3], u_[5]}; }
  const Eigen::Vector4d& quaternion() const { return q_; }
  const Eigen::Vector3d& euler() const { return e_; }
  double minor_step() const { return h_; }

 private:
  static double minor_step_of(const MainframeConfig& config) {
    const double h = config.model.major_cycle / config.model.minor_steps;
    return config.report_emulation.single_precision_minor_step
               ? static_cast<double>(static_cast<float>(h))
               : h;
  }

  // F(J,I) for J = 1..6, in U's order X1, V1, X2, V2, X3, V3.
  Vector6d f(const Vector6d& u, const Eigen::Vector3d& aa) const {
    Vector6d r;
    r << u[1], -(wx2_ * u[5]) + aa[0], u[3], -(wxw_ * u[2]) + aa[1], u[5],
        wx2_ * u[1] + wxwx3_ * u[4] + aa[2];
    return r;
  }

  // INNIT: U(:,3) is the initial state; U(:,1) and U(:,2) are the homogeneous analytic solution
  // at T = H*(I-3), two and one steps before the start; AA(:,1..3) are zero.
  void innit(const Eigen::Vector3d& x, const Eigen::Vector3d& v) {
    Vector6d u3;
    u3 << x[0], v[0], x[1], v[1], x[2], v[2];
    const Eigen::Vector3d none = Eigen::Vector3d::Zero();
    f_[2] = f(analytic(h_ * -2, x, v), none);
    f_[1] = f(analytic(h_ * -1, x, v), none);
    f_[0] = f(u3, none);
    u_ = u3;
  }

  // INNIT's lines 4517-4526, operation for operation. The listing divides by W; at W = 0 (which it
  // cannot run) the limit, free flight, is used.
  Vector6d analytic(double t, const Eigen::Vector3d& x, const Eigen::Vector3d& v) const {
    const double w = omega_;
    Vector6d u;
    if (w == 0.0) {
      u << x[0] + v[0] * t, v[0], x[1] + v[1] * t, v[1], x[2] + v[2] * t, v[2];
      return u;
    }
    const double cwt = std::cos(w * t), swt = std::sin(w * t);
    u[0] = x[0] + v[0] * (4 * swt - 3 * w * t) / w + 6 * x[2] * (swt - w * t) +
           2 * v[2] * (cwt - 1.0) / w;
    u[1] = v[0] * (4 * cwt - 3.0) + 6 * w * x[2] * (cwt - 1.0) - 2 * v[2] * swt;
    u[2] = x[1] * cwt + v[1] * swt / w;
    u[3] = -(x[1] * w * swt) + v[1] * cwt;
    u[4] = 2 * v[0] * (1.0 - cwt) / w + x[2] * (4.0 - 3 * cwt) + v[2] * swt / w;
    u[5] = 2 * v[0] * swt + 3 * x[2] * w * swt + v[2] * cwt;
    return u;
  }

  int n_;
  double h_, hd12_, omega_, wx2_, wxw_, wxwx3_;
  Vector6d u_;                 // U(:,I-1)
  std::array<Vector6d, 3> f_;  // F(:,I-1), F(:,I-2), F(:,I-3)
  bool zero_first_acceleration_;
  Eigen::Vector4d q_;
  Eigen::Vector3d e_;
  Eigen::Vector3d ww_ = Eigen::Vector3d::Zero();
  Eigen::Vector4d qq_{0.0, 0.0, 0.0, 1.0};  // DETQ(ww_)
};

// Exact discretisation: over each minor step the LVF acceleration is held at its mean over the
// step, and the CW system is then solved exactly; the body turns by the exponential map.
class ExactIntegrator {
 public:
  ExactIntegrator(const MainframeConfig& config, double omega, const Eigen::Vector4d& q0)
      : n_(config.model.minor_steps),
        cycle_(config.model.major_cycle),
        h_(cycle_ / n_),
        cw_(omm::cw_discretisation(omega, h_)),
        q_(q0),
        e_(config.initial.euler) {
    z_ << config.initial.position, config.initial.velocity;
  }

  void major_cycle(const BodyDemand& demand) {
    if (demand.rate != rate_) {
      rate_ = demand.rate;
      dq_ = omm::rotation_quaternion(rate_, h_);
      mean_ = omm::mean_rotation(rate_, h_);
    }
    const Eigen::Vector3d mean_body_acceleration = mean_ * demand.acceleration;
    for (int k = 0; k < n_; ++k) {
      const Eigen::Vector3d a = omm::dcsinv(q_) * mean_body_acceleration;
      const Vector6d step = cw_.delta * z_ + cw_.gamma * a;
      add_compensated(step);
      q_ = omm::updq(q_, dq_);
    }
    q_.normalize();
    advance_euler(e_, rate_ * cycle_, 2 * std::numbers::pi);
  }

  Eigen::Vector3d position() const { return z_.head<3>(); }
  Eigen::Vector3d velocity() const { return z_.tail<3>(); }
  const Eigen::Vector4d& quaternion() const { return q_; }
  const Eigen::Vector3d& euler() const { return e_; }
  double minor_step() const { return h_; }

 private:
  // z += step with the rounding error carried to the next step (Knuth's TwoSum): 360,000 steps
  // would otherwise lose up to 1e-8 m on a 700 m state.
  void add_compensated(const Vector6d& step) {
    for (int i = 0; i < 6; ++i) {
      const double b = step[i] + error_[i];
      const double s = z_[i] + b;
      const double bb = s - z_[i];
      error_[i] = (z_[i] - (s - bb)) + (b - bb);
      z_[i] = s;
    }
  }

  int n_;
  double cycle_, h_;
  omm::CwDiscretisation cw_;
  Vector6d z_;                         // X, Y, Z, Xdot, Ydot, Zdot
  Vector6d error_ = Vector6d::Zero();  // what the last additions to z_ rounded away
  Eigen::Vector4d q_;
  Eigen::Vector3d e_;
  Eigen::Vector3d rate_ = Eigen::Vector3d::Zero();
  Eigen::Vector4d dq_{0.0, 0.0, 0.0, 1.0};                     // exp(rate_ h / 2)
  Eigen::Matrix3d mean_ = Eigen::Matrix3d::Identity();        // mean_rotation(rate_, h_)
};

double checked_orbit_rate(const MainframeConfig& config) {
  if (config.model.minor_steps < 1)
    throw std::invalid_argument("OMM: minor_steps must be >= 1, got " +
                                std::to_string(config.model.minor_steps));
  if (!(std::isfinite(config.model.major_cycle) && config.model.major_cycle > 0.0))
    throw std::invalid_argument("OMM: major_cycle must be a finite time > 0 s");
  const double omega = orbit_rate(config);
  if (!(std::isfinite(omega) && omega >= 0.0))
    throw std::invalid_argument("OMM: the orbit rate must be finite and >= 0 rad/s");
  return omega;
}

}  // namespace

struct Omm::Impl {
  explicit Impl(const MainframeConfig& config)
      : omega(checked_orbit_rate(config)),
        cycle(config.model.major_cycle),
        inertia(config.model.inertia),
        integrator(make_integrator(config, omega)) {
    state.mass = config.model.mass;
    assemble(Eigen::Vector3d::Zero());
  }

  static std::variant<ReportIntegrator, ExactIntegrator> make_integrator(
      const MainframeConfig& config, double omega) {
    const Eigen::Vector4d q0 = omm::detq(config.initial.euler);  // OMV main, line 3233
    if (config.integrator == Integrator::report) return ReportIntegrator(config, omega, q0);
    return ExactIntegrator(config, omega, q0);
  }

  // STATE (listing lines 290-342, lost but for S(14) = MASS at line 3792), rebuilt from §2.4:
  // S(1..6) position and velocity, S(7..9) L = C^-1 (I w) with DOTPRD's component products,
  // S(10..13) the quaternion, S(14) the mass.
  void assemble(const Eigen::Vector3d& rate) {
    std::visit(
        [&](const auto& i) {
          state.position = i.position();
          state.velocity = i.velocity();
          state.quaternion = i.quaternion();
        },
        integrator);
    state.angular_momentum =
        omm::dmul(omm::dcsinv(state.quaternion), inertia.cwiseProduct(rate));
  }

  double omega;
  double cycle;
  Eigen::Vector3d inertia;
  std::variant<ReportIntegrator, ExactIntegrator> integrator;
  std::uint64_t cycles = 0;
  StateVector state;
};

Omm::Omm(const MainframeConfig& config) : impl_(std::make_unique<Impl>(config)) {}
Omm::~Omm() = default;
Omm::Omm(Omm&&) noexcept = default;
Omm& Omm::operator=(Omm&&) noexcept = default;

void Omm::major_cycle(const BodyDemand& demand) {
  std::visit([&](auto& i) { i.major_cycle(demand); }, impl_->integrator);
  ++impl_->cycles;
  impl_->assemble(demand.rate);
}

const StateVector& Omm::state() const { return impl_->state; }
double Omm::time() const { return static_cast<double>(impl_->cycles) * impl_->cycle; }
std::uint64_t Omm::cycles() const { return impl_->cycles; }
const Eigen::Vector3d& Omm::euler() const {
  return std::visit([](const auto& i) -> const Eigen::Vector3d& { return i.euler(); },
                    impl_->integrator);
}
double Omm::orbit_rate() const { return impl_->omega; }
double Omm::minor_step() const {
  return std::visit([](const auto& i) { return i.minor_step(); }, impl_->integrator);
}

}  // namespace flatfloor::mainframe
