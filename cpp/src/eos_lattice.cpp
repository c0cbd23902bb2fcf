// Lattice (BQS Taylor) + HRG EoS: table interpolation, derivatives, domain, seeds (eos_lattice.hpp).
#include "relsph/eos_lattice.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <string>

#include "relsph/error.hpp"

namespace relsph {

namespace {

constexpr int kMaxCharge = 64;  // |effective charge| supported by the power tables

}  // namespace

double LatticeTable::T_min() const { return std::exp(x0) / units::hbarc; }
double LatticeTable::T_max() const { return std::exp(x0 + dx * (n_nodes - 1)) / units::hbarc; }
double LatticeTable::T_hrg_max() const { return std::exp(x0 + dx * (hrg_nodes - 1)) / units::hbarc; }

void LatticeTable::validate() const {
  const std::string where = "eos: lattice table: ";
  if (!(dx > 0.0) || !std::isfinite(x0) || n_nodes < 2) throw Error(where + "grid needs dx > 0 and >= 2 nodes");
  if (orders.size() != weights.size()) throw Error(where + "orders and weights differ in length");
  if (chi.size() != static_cast<std::size_t>(n_nodes) * orders.size() * 3)
    throw Error(where + "chi has " + std::to_string(chi.size()) + " values, expected nodes x terms x 3");
  for (const auto& o : orders) {
    const int n = o[0] + o[1] + o[2];
    if (o[0] < 0 || o[1] < 0 || o[2] < 0 || n > 4 || n % 2 != 0)
      throw Error(where + "Taylor orders must be >= 0 with i+j+k in {0, 2, 4}");
  }
  if (hrg_nodes < 0 || hrg_nodes > n_nodes) throw Error(where + "hrg_nodes must be in [0, n_nodes]");
  if (hrg.size() != static_cast<std::size_t>(hrg_nodes) * charges.size() * 3)
    throw Error(where + "hrg has " + std::to_string(hrg.size()) + " values, expected hrg_nodes x classes x 3");
  for (const auto& q : charges)
    for (int X = 0; X < 3; ++X)
      if (std::abs(q[X]) >= kMaxCharge) throw Error(where + "effective charge beyond " + std::to_string(kMaxCharge));
  if (threshold_charges.size() != threshold_mass.size())
    throw Error(where + "threshold charges and masses differ in length");
  for (double v : chi)
    if (!std::isfinite(v)) throw Error(where + "chi contains non-finite values");
  for (double v : hrg)
    if (!std::isfinite(v)) throw Error(where + "hrg contains non-finite values");
}

LatticeEoS::LatticeEoS(std::shared_ptr<const LatticeTable> table, const LatticeEoSParameters& par)
    : table_(std::move(table)), par_(par) {
  if (!table_) throw Error("eos: lattice: no table");
  table_->validate();
  T_min_ = table_->T_min();
  T_max_ = table_->T_max();
  T_hrg_max_ = table_->hrg_nodes >= 2 ? table_->T_hrg_max() : 0.0;
  const double hb = units::hbarc;
  if (!(par_.dT_switch > 0.0)) throw Error("eos: lattice: dT_switch must be > 0");
  if (!(par_.T_switch > T_min_ && par_.T_switch < T_max_))
    throw Error("eos: lattice: T_switch = " + std::to_string(par_.T_switch * hb) + " GeV outside the table [" +
                std::to_string(T_min_ * hb) + ", " + std::to_string(T_max_ * hb) + "] GeV");
  if (!(par_.mu_over_T_max > 0.0) || !(par_.search_mu_over_T >= par_.mu_over_T_max))
    throw Error("eos: lattice: need 0 < mu_over_T_max <= search_mu_over_T");
  // The switching window must lie inside the table, and the HRG must have died out where its
  // part of the table ends.
  if (!(par_.T_switch - par_.dT_switch >= T_min_))
    throw Error("eos: lattice: T_switch - dT_switch below the table's T_min = " + std::to_string(T_min_ * hb) + " GeV");
  if (table_->n_classes() > 0 && !(par_.T_switch + par_.dT_switch <= T_hrg_max_))
    throw Error("eos: lattice: T_switch + dT_switch above the HRG table's end " + std::to_string(T_hrg_max_ * hb) +
                " GeV");
  for (const auto& q : table_->charges)
    for (int X = 0; X < 3; ++X) max_charge_[X] = std::max(max_charge_[X], std::abs(q[X]));
  // Seed tables along mu = 0.
  const int N = table_->n_nodes;
  seed_e_.resize(N);
  seed_s_.resize(N);
  seed_chi_.resize(9 * static_cast<std::size_t>(N));
  const double zero[3] = {0.0, 0.0, 0.0};
  for (int i = 0; i < N; ++i) {
    const double T = std::exp(table_->x0 + table_->dx * i) / hb;
    const PressureDerivatives d = derivatives(T, zero);
    seed_s_[i] = d.g[0];
    seed_e_[i] = T * d.g[0] - d.p;
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) seed_chi_[9 * i + 3 * a + b] = d.h[1 + a][1 + b];
  }
}

void LatticeEoS::switch_function(double T, double& f, double& f1, double& f2) const {
  // C^2 "smootherstep" on [T_switch - dT, T_switch + dT]: exactly 0 below, exactly 1 above.
  const double w = par_.dT_switch;
  const double v = 0.5 * ((T - par_.T_switch) / w + 1.0);
  if (v <= 0.0) {
    f = f1 = f2 = 0.0;
  } else if (v >= 1.0) {
    f = 1.0;
    f1 = f2 = 0.0;
  } else {
    const double v2 = v * v, u = 1.0 - v;
    f = v2 * v * (10.0 - 15.0 * v + 6.0 * v2);
    f1 = 30.0 * v2 * u * u / (2.0 * w);
    f2 = 60.0 * v * u * (1.0 - 2.0 * v) / (4.0 * w * w);
  }
}

double LatticeEoS::switch_weight(double T) const {
  double f, f1, f2;
  switch_function(T, f, f1, f2);
  return f;
}

LatticeEoS::Hermite LatticeEoS::hermite(double T, int nodes) const {
  const double x = std::log(T * units::hbarc);
  const double u = (x - table_->x0) / table_->dx;
  int i = static_cast<int>(std::floor(u));
  i = std::min(std::max(i, 0), nodes - 2);
  const double t = u - i, t2 = t * t, t3 = t2 * t, t4 = t3 * t, t5 = t4 * t;
  const double h = table_->dx;
  Hermite H;
  H.node = i;
  // Quintic Hermite basis on [0, 1]: value, first and second derivative at both ends.
  const double b0[6] = {1 - 10 * t3 + 15 * t4 - 6 * t5,
                        t - 6 * t3 + 8 * t4 - 3 * t5,
                        0.5 * (t2 - 3 * t3 + 3 * t4 - t5),
                        10 * t3 - 15 * t4 + 6 * t5,
                        -4 * t3 + 7 * t4 - 3 * t5,
                        0.5 * (t3 - 2 * t4 + t5)};
  const double b1[6] = {-30 * t2 + 60 * t3 - 30 * t4,
                        1 - 18 * t2 + 32 * t3 - 15 * t4,
                        0.5 * (2 * t - 9 * t2 + 12 * t3 - 5 * t4),
                        30 * t2 - 60 * t3 + 30 * t4,
                        -12 * t2 + 28 * t3 - 15 * t4,
                        0.5 * (3 * t2 - 8 * t3 + 5 * t4)};
  const double b2[6] = {-60 * t + 180 * t2 - 120 * t3,
                        -36 * t + 96 * t2 - 60 * t3,
                        0.5 * (2 - 18 * t + 36 * t2 - 20 * t3),
                        60 * t - 180 * t2 + 120 * t3,
                        -24 * t + 84 * t2 - 60 * t3,
                        0.5 * (6 * t - 24 * t2 + 20 * t3)};
  // Data per node: f, f_x, f_xx -> scale derivative data by h, h^2 (basis in t = (x - x_i)/h).
  const double scale[6] = {1.0, h, h * h, 1.0, h, h * h};
  for (int k = 0; k < 6; ++k) {
    H.w[0][k] = b0[k] * scale[k];
    H.w[1][k] = b1[k] * scale[k] / h;
    H.w[2][k] = b2[k] * scale[k] / (h * h);
  }
  return H;
}

namespace {

/// Interpolate column c of a [node][column][3] array: value and x-derivatives.
inline void interpolate(const double* data, int n_columns, int node, int c, const double (&w)[3][6], double out[3]) {
  const double* a = data + (static_cast<std::size_t>(node) * n_columns + c) * 3;
  const double* b = a + static_cast<std::size_t>(n_columns) * 3;
  for (int k = 0; k < 3; ++k)
    out[k] = w[k][0] * a[0] + w[k][1] * a[1] + w[k][2] * a[2] + w[k][3] * b[0] + w[k][4] * b[1] + w[k][5] * b[2];
}

}  // namespace

void LatticeEoS::add_lattice(double T, const double (&mu)[3], const Hermite& H, double weight,
                             PressureDerivatives& d) const {
  const LatticeTable& tb = *table_;
  const int nt = tb.n_terms();
  double pw[3][5];
  for (int X = 0; X < 3; ++X) {
    pw[X][0] = 1.0;
    for (int k = 1; k < 5; ++k) pw[X][k] = pw[X][k - 1] * mu[X];
  }
  const double Tpow[5] = {1.0, T, T * T, T * T * T, T * T * T * T};
  const double invT = 1.0 / T;
  for (int m = 0; m < nt; ++m) {
    double c[3];
    interpolate(tb.chi.data(), nt, H.node, m, H.w, c);
    const double chi_T = c[1] * invT, chi_TT = (c[2] - c[1]) * invT * invT;
    const auto& o = tb.orders[m];
    const int n = o[0] + o[1] + o[2], q = 4 - n;  // g = w chi T^q, q in {0, 2, 4}
    const double w = weight * tb.weights[m];
    const double g = w * c[0] * Tpow[q];
    const double g1 = w * (chi_T * Tpow[q] + (q >= 1 ? q * c[0] * Tpow[q - 1] : 0.0));
    const double g2 = w * (chi_TT * Tpow[q] + (q >= 1 ? 2.0 * q * chi_T * Tpow[q - 1] : 0.0) +
                           (q >= 2 ? q * (q - 1) * c[0] * Tpow[q - 2] : 0.0));
    // Monomial mu_B^i mu_S^j mu_Q^k with gradient and Hessian.
    const double M = pw[0][o[0]] * pw[1][o[1]] * pw[2][o[2]];
    double dM[3], d2M[3][3];
    for (int X = 0; X < 3; ++X) {
      double v = (o[X] >= 1) ? o[X] * pw[X][o[X] - 1] : 0.0;
      for (int Y = 0; Y < 3; ++Y)
        if (Y != X) v *= pw[Y][o[Y]];
      dM[X] = v;
      for (int Y = 0; Y < 3; ++Y) {
        double u;
        if (X == Y) {
          u = (o[X] >= 2) ? o[X] * (o[X] - 1) * pw[X][o[X] - 2] : 0.0;
          for (int Z = 0; Z < 3; ++Z)
            if (Z != X) u *= pw[Z][o[Z]];
        } else {
          u = (o[X] >= 1 && o[Y] >= 1) ? o[X] * pw[X][o[X] - 1] * o[Y] * pw[Y][o[Y] - 1] : 0.0;
          const int Z = 3 - X - Y;
          u *= pw[Z][o[Z]];
        }
        d2M[X][Y] = u;
      }
    }
    d.p += g * M;
    d.g[0] += g1 * M;
    d.h[0][0] += g2 * M;
    for (int X = 0; X < 3; ++X) {
      d.g[1 + X] += g * dM[X];
      d.h[0][1 + X] += g1 * dM[X];
      for (int Y = 0; Y < 3; ++Y) d.h[1 + X][1 + Y] += g * d2M[X][Y];
    }
  }
  for (int X = 0; X < 3; ++X) d.h[1 + X][0] = d.h[0][1 + X];
}

void LatticeEoS::add_hrg(double T, const double (&mu)[3], const Hermite& H_full, PressureDerivatives& d) const {
  const LatticeTable& tb = *table_;
  // The HRG part of the table may be shorter than the grid: clamp the interval to it.
  const Hermite H = (H_full.node <= tb.hrg_nodes - 2) ? H_full : hermite(T, tb.hrg_nodes);
  const int nc = tb.n_classes();
  // exp(q mu_X / T) for q = -max..max, via integer powers (no exp per class).
  double powtab[3][2 * kMaxCharge + 1];
  for (int X = 0; X < 3; ++X) {
    const int M = max_charge_[X];
    const double b = std::exp(mu[X] / T), binv = 1.0 / b;
    double* p = powtab[X] + kMaxCharge;
    p[0] = 1.0;
    for (int k = 1; k <= M; ++k) {
      p[k] = p[k - 1] * b;
      p[-k] = p[-k + 1] * binv;
    }
  }
  const double invT = 1.0 / T, T2 = T * T, T3 = T2 * T, T4 = T3 * T;
  double P = 0, PT = 0, PTT = 0, PX[3] = {0, 0, 0}, PTX[3] = {0, 0, 0}, PXY[3][3] = {{0, 0, 0}, {0, 0, 0}, {0, 0, 0}};
  for (int c = 0; c < nc; ++c) {
    double a[3];
    interpolate(tb.hrg.data(), nc, H.node, c, H.w, a);
    const double aT = a[1] * invT, aTT = (a[2] - a[1]) * invT * invT;
    const double h = T4 * a[0], h1 = 4.0 * T3 * a[0] + T4 * aT, h2 = 12.0 * T2 * a[0] + 8.0 * T3 * aT + T4 * aTT;
    const auto& q = tb.charges[c];
    const double y = (q[0] * mu[0] + q[1] * mu[1] + q[2] * mu[2]) * invT;
    const double E = powtab[0][kMaxCharge + q[0]] * powtab[1][kMaxCharge + q[1]] * powtab[2][kMaxCharge + q[2]];
    const double yT = y * invT;
    P += h * E;
    PT += E * (h1 - h * yT);
    PTT += E * (h2 - 2.0 * h1 * yT + h * yT * yT + 2.0 * h * yT * invT);
    if (q[0] == 0 && q[1] == 0 && q[2] == 0) continue;
    const double hE = h * E * invT;
    const double cT = E * (h1 * invT - h * invT * invT - h * yT * invT);
    for (int X = 0; X < 3; ++X) {
      if (q[X] == 0) continue;
      PX[X] += hE * q[X];
      PTX[X] += cT * q[X];
      for (int Y = 0; Y < 3; ++Y) PXY[X][Y] += hE * invT * q[X] * q[Y];
    }
  }
  d.p += P;
  d.g[0] += PT;
  d.h[0][0] += PTT;
  for (int X = 0; X < 3; ++X) {
    d.g[1 + X] += PX[X];
    d.h[0][1 + X] += PTX[X];
    d.h[1 + X][0] += PTX[X];
    for (int Y = 0; Y < 3; ++Y) d.h[1 + X][1 + Y] += PXY[X][Y];
  }
}

PressureDerivatives LatticeEoS::lattice_derivatives(double T, const double (&mu)[3]) const {
  PressureDerivatives d;
  add_lattice(T, mu, hermite(T, table_->n_nodes), 1.0, d);
  return d;
}

PressureDerivatives LatticeEoS::hrg_derivatives(double T, const double (&mu)[3]) const {
  PressureDerivatives d;
  if (table_->n_classes() > 0 && table_->hrg_nodes >= 2) add_hrg(T, mu, hermite(T, table_->n_nodes), d);
  return d;
}

PressureDerivatives LatticeEoS::derivatives(double T, const double (&mu)[3]) const {
  double f, f1, f2;
  switch_function(T, f, f1, f2);
  const Hermite H = hermite(T, table_->n_nodes);
  PressureDerivatives L, R;  // lattice side, HRG side
  const bool use_lat = f > 0.0;
  const bool use_hrg = f < 1.0 && table_->n_classes() > 0 && table_->hrg_nodes >= 2;
  if (use_lat) add_lattice(T, mu, H, 1.0, L);
  if (!use_hrg) return L;  // f = 1 exactly (or a table without HRG: pure lattice)
  add_hrg(T, mu, H, R);
  if (!use_lat) return R;  // f = 0 exactly
  const double g = 1.0 - f;
  PressureDerivatives d;
  const double dp = L.p - R.p;
  d.p = g * R.p + f * L.p;
  for (int a = 0; a < 4; ++a) d.g[a] = g * R.g[a] + f * L.g[a];
  d.g[0] += f1 * dp;
  for (int a = 0; a < 4; ++a)
    for (int b = 0; b < 4; ++b) d.h[a][b] = g * R.h[a][b] + f * L.h[a][b];
  d.h[0][0] += 2.0 * f1 * (L.g[0] - R.g[0]) + f2 * dp;
  for (int X = 1; X < 4; ++X) {
    const double v = f1 * (L.g[X] - R.g[X]);
    d.h[0][X] += v;
    d.h[X][0] += v;
  }
  return d;
}

bool LatticeEoS::hrg_thresholds_ok(const double (&mu)[3]) const {
  const LatticeTable& tb = *table_;
  for (std::size_t k = 0; k < tb.threshold_mass.size(); ++k) {
    const auto& q = tb.threshold_charges[k];
    if (!(std::fabs(q[0] * mu[0] + q[1] * mu[1] + q[2] * mu[2]) < tb.threshold_mass[k])) return false;
  }
  return true;
}

bool LatticeEoS::in_search_box(double T, const double (&mu)[3]) const {
  if (!(T >= T_min_ && T <= T_max_)) return false;
  const double lim = par_.search_mu_over_T * T;
  return std::fabs(mu[0]) <= lim && std::fabs(mu[1]) <= lim && std::fabs(mu[2]) <= lim;
}

bool LatticeEoS::in_domain(const ChargedThermo& th, const PressureDerivatives& d) const {
  if (!(th.T >= T_min_ && th.T <= T_max_) || !is_physical(th) || !is_stable(d)) return false;
  const double f = switch_weight(th.T);
  if (f > 0.0) {
    const double lim = par_.mu_over_T_max * th.T;
    if (!(std::fabs(th.mu[0]) <= lim && std::fabs(th.mu[1]) <= lim && std::fabs(th.mu[2]) <= lim)) return false;
  }
  if (f < 1.0 && !hrg_thresholds_ok(th.mu)) return false;
  return true;
}

bool LatticeEoS::in_domain(double T, const double (&mu)[3]) const {
  if (!(T >= T_min_ && T <= T_max_) || !std::isfinite(mu[0]) || !std::isfinite(mu[1]) || !std::isfinite(mu[2]))
    return false;
  const PressureDerivatives d = derivatives(T, mu);
  return in_domain(thermo_from_derivatives(T, mu, d), d);
}

void LatticeEoS::seed(InversionTarget target, double value, const double (&n)[3], double (&v)[4]) const {
  const std::vector<double>& y = (target == InversionTarget::Energy) ? seed_e_ : seed_s_;
  const int N = table_->n_nodes;
  int i;
  double T;
  if (value <= y.front()) {
    i = 0;
    T = T_min_;
  } else if (value >= y.back()) {
    i = N - 1;
    T = T_max_;
  } else {
    // y is increasing in T along mu = 0; interpolate ln y linearly in x.
    i = static_cast<int>(std::upper_bound(y.begin(), y.end(), value) - y.begin()) - 1;
    i = std::min(std::max(i, 0), N - 2);
    const double la = std::log(y[i]), lb = std::log(y[i + 1]);
    const double t = (lb > la) ? (std::log(value) - la) / (lb - la) : 0.0;
    T = std::exp(table_->x0 + table_->dx * (i + t)) / units::hbarc;
  }
  v[0] = std::min(std::max(T, T_min_), T_max_);
  // Linear response mu = chi^{-1} n with the susceptibilities of the nearest node.
  double A[4][4] = {{1, 0, 0, 0}, {0, 0, 0, 0}, {0, 0, 0, 0}, {0, 0, 0, 0}};
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) A[1 + a][1 + b] = seed_chi_[9 * static_cast<std::size_t>(i) + 3 * a + b];
  double rhs[4] = {0, n[0], n[1], n[2]}, x[4];
  if (eos_detail::solve4(A, rhs, x)) {
    const double lim = par_.mu_over_T_max * v[0];
    for (int X = 0; X < 3; ++X) v[1 + X] = std::max(-lim, std::min(lim, x[1 + X]));
  } else {
    v[1] = v[2] = v[3] = 0.0;
  }
}

InversionResult LatticeEoS::from_densities(double e, const double (&n)[3], const double* guess) const {
  return invert_numerically(*this, InversionTarget::Energy, e, n, guess, par_.options);
}

InversionResult LatticeEoS::from_entropy_densities(double s, const double (&n)[3], const double* guess) const {
  return invert_numerically(*this, InversionTarget::Entropy, s, n, guess, par_.options);
}

}  // namespace relsph
