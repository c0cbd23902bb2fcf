#pragma once
/// Explicit Runge-Kutta time stepping on a flat state vector. Knows no physics: the caller
/// supplies rhs(t, y, dydt) and, after the first stage has been evaluated at (t, y), a
/// choose_dt(t) that may read what that evaluation computed (signal speeds for the CFL step).
///
/// Low storage: the stages are formed in place in y (rhs always sees the caller's vector), and
/// only the registers the method needs are kept: rk2 two (k0, k), rk3 two (y0, k), rk4 three
/// (y0, the weighted sum of the rates, k). The results equal the Butcher forms to round-off.
#include <cstddef>
#include <string>
#include <vector>

#include "relsph/error.hpp"
#include "relsph/particles.hpp"

namespace relsph {

enum class RKMethod { RK2, RK3, RK4 };

inline RKMethod parse_rk_method(const std::string& name) {
  if (name == "rk2") return RKMethod::RK2;
  if (name == "rk3") return RKMethod::RK3;
  if (name == "rk4") return RKMethod::RK4;
  throw Error("time.integrator must be one of rk2, rk3, rk4, got '" + name + "'");
}

/// The methods:
///   rk2: Heun's method = SSP-RK2 (Shu & Osher 1988): y1 = y + dt k0, y' = y1 + dt/2 (k1 - k0);
///   rk3: SSP-RK3 in Shu-Osher form (Shu & Osher 1988, Gottlieb & Shu 1998), c = (0, 1, 1/2);
///   rk4: the classical fourth-order method.
class RungeKutta {
 public:
  explicit RungeKutta(RKMethod method = RKMethod::RK2) : method_(method) {}

  RKMethod method() const { return method_; }
  int stages() const { return method_ == RKMethod::RK2 ? 2 : (method_ == RKMethod::RK3 ? 3 : 4); }
  int order() const { return stages(); }
  /// Registers of n values the method keeps besides y.
  int registers() const { return method_ == RKMethod::RK4 ? 3 : 2; }

  /// Sizes the registers for states of n values (done by step() too).
  void reserve(std::size_t n) {
    if (registers_.size() != static_cast<std::size_t>(registers()) || registers_[0].size() != n) {
      registers_.resize(registers());
      for (auto& r : registers_) r.assign(n, 0.0);  // one by one: no temporary copy at the peak
    }
  }
  /// A register of n values the caller may use between steps (its content is not kept).
  double* scratch(std::size_t n) {
    reserve(n);
    return registers_.back().data();
  }
  /// Bytes held by the registers.
  std::size_t bytes() const {
    std::size_t b = 0;
    for (const auto& r : registers_) b += r.capacity() * sizeof(double);
    return b;
  }

  /// Advances y from t by one step and returns the dt taken. If an evaluation throws, y holds
  /// the stage it was evaluated at. The registers are sized once and reused (no allocation in
  /// the time loop).
  /// A choose_dt that returns exactly 0 cancels the step after the first evaluation: y is left
  /// unchanged and 0 is returned.
  template <class Rhs, class ChooseDt>
  double step(double t, std::vector<double>& y, Rhs&& rhs, ChooseDt&& choose_dt) {
    const std::size_t n = y.size();
    reserve(n);
    const long long nn = static_cast<long long>(n);
    double* yw = y.data();
    double* k = registers_.back().data();  // the rates of the current stage
    if (method_ == RKMethod::RK2) {
      double* k0 = registers_[0].data();
      rhs(t, yw, k0);
      const double dt = choose_dt(t);
      if (dt == 0.0) return 0.0;  // cancelled: y unchanged
#pragma omp parallel for simd if (nn > 8 * kParallelMin)
      for (long long q = 0; q < nn; ++q) yw[q] += dt * k0[q];
      rhs(t + dt, yw, k);
      const double h = 0.5 * dt;
#pragma omp parallel for simd if (nn > 8 * kParallelMin)
      for (long long q = 0; q < nn; ++q) yw[q] += h * (k[q] - k0[q]);
      return dt;
    }
    double* y0 = registers_[0].data();
    rhs(t, yw, k);
    const double dt = choose_dt(t);
    if (dt == 0.0) return 0.0;  // cancelled: y unchanged
    if (method_ == RKMethod::RK3) {
#pragma omp parallel for simd if (nn > 8 * kParallelMin)
      for (long long q = 0; q < nn; ++q) {
        y0[q] = yw[q];
        yw[q] += dt * k[q];
      }
      rhs(t + dt, yw, k);
#pragma omp parallel for simd if (nn > 8 * kParallelMin)
      for (long long q = 0; q < nn; ++q) yw[q] = 0.75 * y0[q] + 0.25 * (yw[q] + dt * k[q]);
      rhs(t + 0.5 * dt, yw, k);
      const double third = 1.0 / 3.0, two_thirds = 2.0 / 3.0;
#pragma omp parallel for simd if (nn > 8 * kParallelMin)
      for (long long q = 0; q < nn; ++q) yw[q] = third * y0[q] + two_thirds * (yw[q] + dt * k[q]);
      return dt;
    }
    // rk4: sum = k0 + 2 k1 + 2 k2, the stages y0 + c dt k_{i-1}
    double* sum = registers_[1].data();
    const double h = 0.5 * dt;
#pragma omp parallel for simd if (nn > 8 * kParallelMin)
    for (long long q = 0; q < nn; ++q) {
      y0[q] = yw[q];
      sum[q] = k[q];
      yw[q] = y0[q] + h * k[q];
    }
    rhs(t + h, yw, k);
#pragma omp parallel for simd if (nn > 8 * kParallelMin)
    for (long long q = 0; q < nn; ++q) {
      sum[q] += 2.0 * k[q];
      yw[q] = y0[q] + h * k[q];
    }
    rhs(t + h, yw, k);
#pragma omp parallel for simd if (nn > 8 * kParallelMin)
    for (long long q = 0; q < nn; ++q) {
      sum[q] += 2.0 * k[q];
      yw[q] = y0[q] + dt * k[q];
    }
    rhs(t + dt, yw, k);
    const double w = dt / 6.0;
#pragma omp parallel for simd if (nn > 8 * kParallelMin)
    for (long long q = 0; q < nn; ++q) yw[q] = y0[q] + w * (sum[q] + k[q]);
    return dt;
  }

 private:
  RKMethod method_;
  std::vector<std::vector<double>> registers_;
};

}  // namespace relsph
