#pragma once
/// Explicit Runge-Kutta time stepping on a flat state vector. Knows no physics: the caller
/// supplies rhs(t, y, dydt) and, after the first stage has been evaluated at (t, y), a
/// choose_dt(t) that may read what that evaluation computed (signal speeds for the CFL step).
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

/// Butcher tableaux:
///   rk2: Heun's method = SSP-RK2 (Shu & Osher 1988);
///   rk3: SSP-RK3 (Shu & Osher 1988, Gottlieb & Shu 1998), c = (0, 1, 1/2);
///   rk4: the classical fourth-order method.
class RungeKutta {
 public:
  explicit RungeKutta(RKMethod method = RKMethod::RK2) : method_(method) {}

  RKMethod method() const { return method_; }
  int stages() const { return method_ == RKMethod::RK2 ? 2 : (method_ == RKMethod::RK3 ? 3 : 4); }
  int order() const { return stages(); }

  /// Advances y from t by one step and returns the dt taken. Stage buffers are sized once and
  /// reused, so the time loop does not allocate. A choose_dt that returns exactly 0 cancels the
  /// step after the first stage: y is left unchanged and 0 is returned.
  template <class Rhs, class ChooseDt>
  double step(double t, std::vector<double>& y, Rhs&& rhs, ChooseDt&& choose_dt) {
    const std::size_t n = y.size();
    const int s = stages();
    if (k_.size() != static_cast<std::size_t>(s) || (s > 0 && k_[0].size() != n)) {
      k_.assign(s, std::vector<double>(n));
      stage_.assign(n, 0.0);
    }
    rhs(t, y.data(), k_[0].data());
    const double dt = choose_dt(t);
    if (dt == 0.0) return 0.0;  // choose_dt cancelled the step: y unchanged
    // a[i][j] (lower triangular), b, c for each method.
    static constexpr double a2[4][4] = {{0}, {1.0}, {0}, {0}};
    static constexpr double a3[4][4] = {{0}, {1.0}, {0.25, 0.25}, {0}};
    static constexpr double a4[4][4] = {{0}, {0.5}, {0.0, 0.5}, {0.0, 0.0, 1.0}};
    static constexpr double b2[4] = {0.5, 0.5}, c2[4] = {0.0, 1.0};
    static constexpr double b3[4] = {1.0 / 6.0, 1.0 / 6.0, 2.0 / 3.0}, c3[4] = {0.0, 1.0, 0.5};
    static constexpr double b4[4] = {1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0}, c4[4] = {0.0, 0.5, 0.5, 1.0};
    const double(*a)[4] = method_ == RKMethod::RK2 ? a2 : (method_ == RKMethod::RK3 ? a3 : a4);
    const double* b = method_ == RKMethod::RK2 ? b2 : (method_ == RKMethod::RK3 ? b3 : b4);
    const double* c = method_ == RKMethod::RK2 ? c2 : (method_ == RKMethod::RK3 ? c3 : c4);

    double* ys = stage_.data();
    const double* y0 = y.data();
    for (int i = 1; i < s; ++i) {
      const double a0 = dt * a[i][0], a1 = dt * a[i][1], a2i = dt * a[i][2];
      const double *k0 = k_[0].data(), *k1 = k_[1].data(), *k2 = s > 2 ? k_[2].data() : nullptr;
      const long long nn = static_cast<long long>(n);
      if (i == 1) {
#pragma omp parallel for simd if (nn > 8 * kParallelMin)
        for (long long q = 0; q < nn; ++q) ys[q] = y0[q] + a0 * k0[q];
      } else if (i == 2) {
#pragma omp parallel for simd if (nn > 8 * kParallelMin)
        for (long long q = 0; q < nn; ++q) ys[q] = y0[q] + a0 * k0[q] + a1 * k1[q];
      } else {
#pragma omp parallel for simd if (nn > 8 * kParallelMin)
        for (long long q = 0; q < nn; ++q) ys[q] = y0[q] + a0 * k0[q] + a1 * k1[q] + a2i * k2[q];
      }
      rhs(t + c[i] * dt, ys, k_[i].data());
    }
    double* yw = y.data();
    const long long nn = static_cast<long long>(n);
    const double w0 = dt * b[0], w1 = dt * b[1], w2 = dt * b[2], w3 = dt * b[3];
    const double *k0 = k_[0].data(), *k1 = k_[1].data();
    const double *k2 = s > 2 ? k_[2].data() : k0, *k3 = s > 3 ? k_[3].data() : k0;
#pragma omp parallel for simd if (nn > 8 * kParallelMin)
    for (long long q = 0; q < nn; ++q) yw[q] += w0 * k0[q] + w1 * k1[q] + w2 * k2[q] + w3 * k3[q];
    return dt;
  }

 private:
  RKMethod method_;
  std::vector<std::vector<double>> k_;
  std::vector<double> stage_;
};

}  // namespace relsph
