// Unit tests of the source-term module (include/relsph/sources.hpp), built by cpp/tests/CMakeLists.txt:
//   cmake -S cpp/tests -B build/cpp-tests && cmake --build build/cpp-tests && ctest --test-dir build/cpp-tests
// (tests/cpp/test_cpp_units.py does this in pytest's temporary folder).
// Prints one line per check; exit status = number of failed checks (0: all passed).
#include "relsph/parallel.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include "relsph/kernel.hpp"
#include "relsph/sources.hpp"
#include "relsph/units.hpp"

using namespace relsph;

static int failures = 0;
static void check(bool ok, const std::string& what, double value = NAN, double bound = NAN) {
  if (!ok) ++failures;
  if (std::isnan(value))
    std::printf("%s  %s\n", ok ? "PASS" : "FAIL", what.c_str());
  else
    std::printf("%s  %s  (%.3e, bound %.1e)\n", ok ? "PASS" : "FAIL", what.c_str(), value, bound);
}
static bool throws_with(const std::function<void()>& f, const std::string& text) {
  try {
    f();
  } catch (const Error& e) {
    const std::string m = e.what();
    if (m.find(text) != std::string::npos) return true;
    std::printf("      message was: %s\n", m.c_str());
    return false;
  }
  std::printf("      no exception\n");
  return false;
}
static double rel(double a, double b) { return std::abs(a - b) / std::max(std::abs(b), 1e-300); }

/// A particle set with everything SourceInput needs.
struct Cloud {
  int D = 2;
  bool milne = true;
  Index n = 0;
  std::vector<double> pos[3], u[3], gamma, nu, sigma, s, T;
  double h = 0.2, h_eta = 0.2;

  void resize(Index m) {
    n = m;
    for (int k = 0; k < 3; ++k) {
      pos[k].assign(m, 0.0);
      u[k].assign(m, 0.0);
    }
    for (auto* f : {&gamma, &nu, &sigma, &s, &T}) f->assign(m, 0.0);
    gamma.assign(m, 1.0);
  }
  /// sigma*_a = sum_b nu_b W_ab with the fluid kernel (brute force).
  template <int DD, class C>
  void sigma_star_impl() {
    KernelEvaluator<DD, C> K(h, h_eta);
#pragma omp parallel for schedule(static)
    for (Index a = 0; a < n; ++a) {
      double sum = 0.0;
      for (Index b = 0; b < n; ++b) {
        double dx[3], W, g[2];
        for (int k = 0; k < DD; ++k) dx[k] = pos[k][a] - pos[k][b];
        if (K.factors(dx, W, g)) sum += nu[b] * W;
      }
      sigma[a] = sum;
    }
  }
  void compute_sigma_star() {
    if (D == 2)
      milne ? sigma_star_impl<2, Milne>() : sigma_star_impl<2, Cartesian>();
    else
      milne ? sigma_star_impl<3, Milne>() : sigma_star_impl<3, Cartesian>();
  }
  SourceInput input() const {
    SourceInput in;
    in.n = n;
    for (int k = 0; k < 3; ++k) {
      in.position[k] = pos[k].data();
      in.u_hat[k] = u[k].data();
    }
    in.gamma = gamma.data();
    in.weight = nu.data();
    in.sigma_star = sigma.data();
    in.entropy_density = s.data();
    in.temperature = T.data();
    in.h = h;
    in.h_eta = h_eta;
    return in;
  }
};

/// Output buffers for rates().
struct Rates {
  std::vector<double> P[4], N[3], dg;
  double* pP[4];
  double* pN[3];
  Rates(Index n, int globals) {
    for (int m = 0; m < 4; ++m) {
      P[m].assign(n, 7.0);  // garbage: rates() must overwrite
      pP[m] = P[m].data();
    }
    for (int X = 0; X < 3; ++X) {
      N[X].assign(n, 7.0);
      pN[X] = N[X].data();
    }
    dg.assign(globals, 7.0);
  }
  double sum(int m) const {
    double t = 0.0;
    for (double v : P[m]) t += v;
    return t;
  }
  double sumN(int X) const {
    double t = 0.0;
    for (double v : N[X]) t += v;
    return t;
  }
};

static Cloud random_cloud(int D, bool milne, Index n, unsigned seed, double box = 2.0, double eta_box = 0.6) {
  Cloud c;
  c.D = D;
  c.milne = milne;
  c.h = D == 3 ? 0.4 : 0.2;  // tens of neighbours in the fluid kernel's support
  c.h_eta = 0.15;
  c.resize(n);
  std::mt19937_64 g(seed);
  std::uniform_real_distribution<double> U(-1.0, 1.0), P(0.5, 1.5);
  for (Index a = 0; a < n; ++a) {
    for (int k = 0; k < D; ++k) {
      const double L = (k == 2 && milne) ? eta_box : box;
      c.pos[k][a] = L * U(g);
      c.u[k][a] = 0.8 * U(g);
    }
    double u2 = 0.0;
    for (int k = 0; k < D; ++k) u2 += c.u[k][a] * c.u[k][a];
    c.gamma[a] = std::sqrt(1.0 + u2);
    c.nu[a] = P(g);
    c.s[a] = 100.0 * P(g);
    c.T[a] = units::gev_to_inverse_fm(0.3) * P(g);
  }
  c.compute_sigma_star();
  return c;
}

/// Square (cubic) lattice of spacing dx, half-width L, static, uniform s and T.
static Cloud lattice(int D, bool milne, double dx, double L, double s, double T_gev) {
  Cloud c;
  c.D = D;
  c.milne = milne;
  const int m = static_cast<int>(std::round(2 * L / dx)) + 1;
  Index n = 1;
  for (int k = 0; k < D; ++k) n *= m;
  c.resize(n);
  for (Index a = 0; a < n; ++a) {
    Index r = a;
    for (int k = 0; k < D; ++k) {
      c.pos[k][a] = -L + dx * static_cast<double>(r % m);
      r /= m;
    }
    c.nu[a] = 1.0;
    c.s[a] = s;
    c.T[a] = units::gev_to_inverse_fm(T_gev);
  }
  c.h = 2.0 * dx;
  c.h_eta = 2.0 * dx;
  c.compute_sigma_star();
  return c;
}

static JetSource jet_at(double x, double y, double phi, const std::string& key = "sources[0]") {
  JetSource j;
  j.key = key;
  j.tau_form = 0.6;
  j.origin[0] = x;
  j.origin[1] = y;
  j.direction[0] = std::cos(phi);
  j.direction[1] = std::sin(phi);
  j.energy = 50.0;
  j.T_cut = 0.15;
  return j;
}

int main(int argc, char** argv) {
  // A scratch folder for the files this test writes (pytest passes its tmp_path).
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s SCRATCH_DIR\n", argv[0]);
    return 2;
  }
  const std::string scratch_dir = argv[1];
  const double tau = 1.0;

  // 1. Weights sum to 1 on a random particle set (every geometry).
  for (int D : {2, 3})
    for (bool milne : {true, false}) {
      Cloud c = random_cloud(D, milne, 3000, 11u + D + milne);
      SourceSet S(SourceGeometry{D, milne, {false, false, false}}, {}, {});
      std::vector<double> w(c.n);
      const double xs[3] = {0.13, -0.21, 0.05};
      const double Z = S.deposition_weights(tau, xs, 0.3, c.input(), w.data());
      double sum = 0.0;
      int inside = 0;
      for (double v : w) {
        sum += v;
        inside += v > 0.0;
      }
      // independent evaluation: w_a = W(|x_a - x_src|; h) V_a / sum_b (same), V = nu/sigma*
      double Zref = 0.0, worst = 0.0;
      std::vector<double> wref(c.n);
      for (Index a = 0; a < c.n; ++a) {
        double r2 = 0.0;
        for (int k = 0; k < D; ++k) {
          const double d = (c.pos[k][a] - xs[k]) * ((k == 2 && milne) ? tau : 1.0);
          r2 += d * d;
        }
        wref[a] = CubicSpline::f(std::sqrt(r2) / 0.3) * c.nu[a] / c.sigma[a];
        Zref += wref[a];
      }
      for (Index a = 0; a < c.n; ++a) worst = std::max(worst, std::abs(w[a] - wref[a] / Zref));
      check(worst < 1e-15, "weights = W V_a / sum W V_b, D=" + std::to_string(D) + (milne ? " milne" : " cartesian"),
            worst, 1e-15);
      check(Z > 0.0 && inside > 5 && std::abs(sum - 1.0) < 1e-14,
            "weights sum to 1, D=" + std::to_string(D) + (milne ? " milne" : " cartesian") + ", " +
                std::to_string(inside) + " particles in support",
            std::abs(sum - 1.0), 1e-14);
    }

  // 2. Deposited totals = the jet's loss (per unit eta in 2D), JetVelocity momentum along n_hat.
  for (int D : {2, 3})
    for (bool milne : {true, false}) {
      Cloud c = random_cloud(D, milne, 3000, 21u + D + milne);
      const double phi = 0.7;
      JetSource j = jet_at(0.1, -0.2, phi);
      j.slab_width = 0.1;
      SourceSet S(SourceGeometry{D, milne, {false, false, false}}, {j}, {});
      std::vector<double> g(S.global_count());
      S.initial_globals(g.data());
      Rates r(c.n, S.global_count());
      const double t = 0.9;
      S.rates(t, t, c.input(), g.data(), r.dg.data(), r.pP, r.pN);
      const double loss = -r.dg[S.jet_energy_slot(0)];
      const double slab = D == 2 ? 0.1 : 1.0;
      const std::string tag = " D=" + std::to_string(D) + (milne ? " milne" : " cartesian");
      check(loss > 0.0 && rel(r.sum(0) * slab, loss) < 1e-12, "sum dP^0 = jet loss / slab" + tag,
            rel(r.sum(0) * slab, loss), 1e-12);
      check(rel(r.dg[S.deposited_energy_slot()] * slab, loss) < 1e-15, "deposited-energy rate = loss / slab" + tag,
            rel(r.dg[S.deposited_energy_slot()] * slab, loss), 1e-15);
      double worst = 0.0;
      for (Index a = 0; a < c.n; ++a) {
        worst = std::max(worst, std::abs(r.P[1][a] - r.P[0][a] * std::cos(phi)));
        worst = std::max(worst, std::abs(r.P[2][a] - r.P[0][a] * std::sin(phi)));
        if (D == 3) worst = std::max(worst, std::abs(r.P[3][a]));
      }
      double maxP0 = 0.0;
      for (double v : r.P[0]) maxP0 = std::max(maxP0, v);
      check(worst <= 1e-15 * maxP0, "JetVelocity: dP^i = dP^0 n_hat^i per particle" + tag, worst / maxP0, 1e-15);
      check(rel(r.sum(1), r.sum(0) * std::cos(phi)) < 1e-12 && rel(r.sum(2), r.sum(0) * std::sin(phi)) < 1e-12 &&
                rel(r.dg[S.deposited_momentum_slot(0)], r.dg[S.deposited_energy_slot()] * std::cos(phi)) < 1e-15,
            "JetVelocity: total momentum = energy n_hat" + tag);
      bool untouched = true;
      for (int X = 0; X < 3; ++X)
        for (double v : r.N[X]) untouched &= v == 0.0;
      if (D == 2)
        for (double v : r.P[3]) untouched &= v == 7.0;  // only 1 + D arrays are written
      check(untouched, "charges zeroed, no extra momentum array written" + tag);
    }

  // 3. Uniform static medium on a lattice: loss rate = dE/dl|0 s/s0 (SPH interpolation).
  {
    const double s = 150.0;
    Cloud c = lattice(2, true, 0.1, 2.5, s, 0.3);
    JetSource j = jet_at(0.0, 0.0, 0.3);
    j.tau_form = 0.6;
    SourceSet S(SourceGeometry{2, true, {false, false, false}}, {j}, {});
    std::vector<double> g(S.global_count());
    S.initial_globals(g.data());
    Rates r(c.n, S.global_count());
    double worst = 0.0;
    for (double t : {0.6, 0.83, 1.17, 1.5, 2.0}) {
      S.rates(t, t, c.input(), g.data(), r.dg.data(), r.pP, r.pN);
      const double expect = units::gev_to_inverse_fm(30.0) * s / 200.0;
      worst = std::max(worst, rel(-r.dg[0], expect));
    }
    check(worst < 1e-3, "uniform medium (2D lattice): dE/dl = dE/dl|0 s/s0", worst, 1e-3);
    // direct interpolation of s and T at an off-lattice point
    const double x[3] = {0.037, -0.061, 0.0};
    const auto sT = S.interpolate(x, c.input());
    check(rel(sT[0], s) < 1e-3 && rel(sT[1], units::gev_to_inverse_fm(0.3)) < 1e-3, "interpolated s, T at an off-lattice point",
          std::max(rel(sT[0], s), rel(sT[1], units::gev_to_inverse_fm(0.3))), 1e-3);
  }
  {
    const double s = 150.0;
    Cloud c = lattice(3, false, 0.12, 0.9, s, 0.3);
    SourceSet S(SourceGeometry{3, false, {false, false, false}}, {jet_at(-0.05, 0.02, 1.0)}, {});
    std::vector<double> g(S.global_count());
    S.initial_globals(g.data());
    Rates r(c.n, S.global_count());
    S.rates(0.8, 0.8, c.input(), g.data(), r.dg.data(), r.pP, r.pN);
    const double expect = units::gev_to_inverse_fm(30.0) * s / 200.0;
    check(rel(-r.dg[0], expect) < 1e-3, "uniform medium (3D Cartesian lattice): dE/dl = dE/dl|0 s/s0",
          rel(-r.dg[0], expect), 1e-3);
  }

  // 4. FluidVelocity: deposit parallel to u, total energy conserved, momentum = sum w R u/gamma.
  for (int D : {2, 3}) {
    Cloud c = random_cloud(D, true, 3000, 41u + D);
    JetSource j = jet_at(0.0, 0.1, 2.0);
    j.deposition = Deposition::FluidVelocity;
    SourceSet S(SourceGeometry{D, true, {false, false, false}}, {j}, {});
    std::vector<double> g(S.global_count());
    S.initial_globals(g.data());
    Rates r(c.n, S.global_count());
    S.rates(1.0, 1.0, c.input(), g.data(), r.dg.data(), r.pP, r.pN);
    double worst = 0.0, maxP0 = 0.0;
    for (Index a = 0; a < c.n; ++a) {
      // u_mu dP^mu (tetrad, mostly minus), then dP^mu - (u.dP) u^mu
      double udP = c.gamma[a] * r.P[0][a];
      for (int k = 0; k < D; ++k) udP -= c.u[k][a] * r.P[1 + k][a];
      worst = std::max(worst, std::abs(r.P[0][a] - udP * c.gamma[a]));
      for (int k = 0; k < D; ++k) worst = std::max(worst, std::abs(r.P[1 + k][a] - udP * c.u[k][a]));
      maxP0 = std::max(maxP0, r.P[0][a]);
    }
    const std::string tag = " D=" + std::to_string(D);
    check(maxP0 > 0.0 && worst <= 1e-14 * maxP0, "FluidVelocity: u-orthogonal part of dP zero" + tag, worst / maxP0,
          1e-14);
    const double slab = D == 2 ? 0.1 : 1.0;
    check(rel(r.sum(0) * slab, -r.dg[0]) < 1e-12, "FluidVelocity: energy deposited = jet loss" + tag,
          rel(r.sum(0) * slab, -r.dg[0]), 1e-12);
    double worst_p = 0.0;
    for (int k = 0; k < D; ++k)
      worst_p = std::max(worst_p, std::abs(r.sum(1 + k) - r.dg[S.deposited_momentum_slot(k)]) / r.sum(0));
    check(worst_p < 1e-12, "FluidVelocity: deposited-momentum rate = sum of the particles' dP^i" + tag, worst_p, 1e-12);
  }

  // 5. (2+1)D Delta eta: the jet loses dE/dl, the fluid per unit eta gets dE/dl / Delta eta;
  //    a full time integration keeps E_jet + Delta eta E_dep = E0, until the energy is spent.
  {
    Cloud c = lattice(2, true, 0.1, 2.5, 200.0, 0.3);
    for (double deta : {0.1, 0.5}) {
      JetSource j = jet_at(-0.5, 0.0, 0.0);
      j.slab_width = deta;
      j.energy = 10.0;  // at s = s0 it is spent after 1/3 fm
      SourceSet S(SourceGeometry{2, true, {false, false, false}}, {j}, {});
      std::vector<double> g(S.global_count()), g1(S.global_count()), k1(S.global_count()), k2(S.global_count());
      S.initial_globals(g.data());
      Rates r(c.n, S.global_count());
      S.rates(0.7, 0.7, c.input(), g.data(), r.dg.data(), r.pP, r.pN);
      check(rel(r.sum(0) * deta, -r.dg[0]) < 1e-12 && rel(-r.dg[0], units::gev_to_inverse_fm(30.0)) < 1e-3,
            "(2+1)D Delta eta = " + std::to_string(deta) + ": fluid gets loss/Delta eta, jet loses 30 GeV/fm");
      // RK2 (Heun) on the globals with the medium frozen; steps land on next_event_time.
      double t = 0.6, fluid_energy = 0.0;
      const double dt = 0.01;
      for (int step = 0; step < 200; ++step) {
        const double t1 = std::min(t + dt, S.next_event_time(t));
        const double h = t1 - t;
        S.rates(t, t, c.input(), g.data(), k1.data(), r.pP, r.pN);
        const double e1 = r.sum(0);
        for (std::size_t q = 0; q < g.size(); ++q) g1[q] = g[q] + h * k1[q];
        S.rates(t1, t, c.input(), g1.data(), k2.data(), r.pP, r.pN);
        const double e2 = r.sum(0);
        for (std::size_t q = 0; q < g.size(); ++q) g[q] += 0.5 * h * (k1[q] + k2[q]);
        fluid_energy += 0.5 * h * (e1 + e2);
        t = t1;
      }
      const double E0 = units::gev_to_inverse_fm(10.0);
      const double Ejet = g[0], Edep = g[S.deposited_energy_slot()];
      check(rel(Ejet + deta * Edep, E0) < 1e-13, "E_jet + Delta eta * deposited = E0 after the jet is spent",
            rel(Ejet + deta * Edep, E0), 1e-13);
      check(rel(fluid_energy, Edep) < 1e-12, "sum over particles of the integrated dP^0 = deposited global",
            rel(fluid_energy, Edep), 1e-12);
      check(Ejet <= 0.0 && Ejet > -units::gev_to_inverse_fm(30.0) * dt, "jet energy spent (within one step's loss)",
            Ejet * units::hbarc, 0.0);
      S.rates(t, t, c.input(), g.data(), r.dg.data(), r.pP, r.pN);
      check(r.dg[0] == 0.0 && r.sum(0) == 0.0, "spent jet deposits nothing and loses nothing");
    }
  }

  // 6. Switches: before tau_form, below T_cut, energy spent, outside the particles.
  {
    Cloud c = lattice(2, true, 0.1, 2.5, 200.0, 0.3);
    JetSource j = jet_at(0.0, 0.0, 0.0);
    j.tau_form = 1.0;
    SourceSet S(SourceGeometry{2, true, {false, false, false}}, {j}, {});
    std::vector<double> g(S.global_count());
    S.initial_globals(g.data());
    Rates r(c.n, S.global_count());
    S.rates(0.99, 0.99, c.input(), g.data(), r.dg.data(), r.pP, r.pN);
    check(r.dg[0] == 0.0 && r.sum(0) == 0.0, "no deposit before tau_form");
    S.rates(1.0, 0.98, c.input(), g.data(), r.dg.data(), r.pP, r.pN);
    check(r.dg[0] == 0.0, "a stage at tau_form in a step that ends there sees no jet (step_start rule)");
    S.rates(1.0, 1.0, c.input(), g.data(), r.dg.data(), r.pP, r.pN);
    check(r.dg[0] < 0.0 && r.sum(0) > 0.0, "jet on at tau_form (step starting there)");
    S.rates(1.02, 1.0, c.input(), g.data(), r.dg.data(), r.pP, r.pN);
    check(r.dg[0] < 0.0, "jet on inside the first step");
    std::vector<double> g0 = g;
    g0[0] = 0.0;
    S.rates(1.1, 1.1, c.input(), g0.data(), r.dg.data(), r.pP, r.pN);
    check(r.dg[0] == 0.0 && r.sum(0) == 0.0, "no deposit once the energy is spent (E = 0)");
    // below T_cut: medium at 0.14 GeV < 0.15 GeV
    Cloud cold = lattice(2, true, 0.1, 2.5, 200.0, 0.14);
    S.rates(1.1, 1.1, cold.input(), g.data(), r.dg.data(), r.pP, r.pN);
    check(r.dg[0] == 0.0 && r.sum(0) == 0.0, "no deposit below T_cut");
    Cloud warm = lattice(2, true, 0.1, 2.5, 200.0, 0.16);
    S.rates(1.1, 1.1, warm.input(), g.data(), r.dg.data(), r.pP, r.pN);
    check(r.dg[0] < 0.0, "deposit just above T_cut");
    // jet that left the particles (x_jet = 4 fm at tau = 5): T interpolates to 0, nothing lost
    S.rates(5.0, 5.0, c.input(), g.data(), r.dg.data(), r.pP, r.pN);
    check(r.dg[0] == 0.0 && r.sum(0) == 0.0, "jet outside the medium: nothing lost, nothing deposited");
    // T_cut = 0 and a deposition kernel narrower than the gaps between particles: nothing lost
    Cloud sparse = lattice(2, true, 1.0, 3.0, 200.0, 0.3);
    JetSource jn = jet_at(0.5, 0.5, 0.0);
    jn.T_cut = 0.0;
    jn.h_jet = 0.2;
    jn.tau_form = 0.6;
    SourceSet Sn(SourceGeometry{2, true, {false, false, false}}, {jn}, {});
    std::vector<double> gn(Sn.global_count());
    Sn.initial_globals(gn.data());
    Rates rn(sparse.n, Sn.global_count());
    Sn.rates(0.6, 0.6, sparse.input(), gn.data(), rn.dg.data(), rn.pP, rn.pN);
    check(rn.dg[0] == 0.0 && rn.sum(0) == 0.0, "no particle in the deposition support: nothing lost, nothing deposited");
  }

  // 7. (3+1)D Milne: the eta distance is tau * delta eta.
  {
    Cloud c;
    c.D = 3;
    c.milne = true;
    c.resize(2);
    c.pos[2][1] = 0.35;  // particle 1 at delta eta = 0.35 from the source
    for (Index a = 0; a < 2; ++a) {
      c.nu[a] = 1.0;
      c.sigma[a] = 1.0;
    }
    SourceSet S(SourceGeometry{3, true, {false, false, false}}, {}, {});
    std::vector<double> w(2);
    const double xs[3] = {0.0, 0.0, 0.0};
    S.deposition_weights(1.0, xs, 0.3, c.input(), w.data());  // tau delta eta = 0.35 < 0.6
    const bool near = w[1] > 0.0;
    const double expect1 = CubicSpline::f(0.35 / 0.3) / (CubicSpline::f(0.0) + CubicSpline::f(0.35 / 0.3));
    S.deposition_weights(2.0, xs, 0.3, c.input(), w.data());  // tau delta eta = 0.7 > 0.6
    check(near && w[1] == 0.0 && w[0] == 1.0, "(3+1)D Milne: eta separation measured as tau * delta eta");
    S.deposition_weights(1.0, xs, 0.3, c.input(), w.data());
    check(rel(w[1], expect1) < 1e-14, "(3+1)D Milne: weight = W(tau delta eta)/sum", rel(w[1], expect1), 1e-14);
  }

  // 8. File deposits: windows, exact totals (RK2 landing on the window edges), charges.
  {
    Cloud c = random_cloud(3, true, 3000, 81u);
    FileDeposit d;
    d.key = "sources[1] (dep.txt line 2)";
    d.tau = 1.0;
    d.duration = 0.1;
    d.position[0] = 0.2;
    d.position[1] = -0.1;
    d.position[2] = 0.05;
    d.dE = 5.0;
    d.dp[0] = 1.0;
    d.dp[1] = -2.0;
    d.dp[2] = 0.5;
    d.dn[0] = 0.3;
    d.dn[2] = -0.1;
    FileDeposit d2 = d;
    d2.tau = 1.05;  // overlaps the first
    d2.dE = 2.0;
    SourceSet S(SourceGeometry{3, true, {true, true, true}}, {}, {d, d2});
    check(S.global_count() == 7, "global_count = jets + 7");
    std::vector<double> g(S.global_count()), g1(g.size()), k1(g.size()), k2(g.size());
    S.initial_globals(g.data());
    Rates r(c.n, S.global_count());
    S.rates(0.999, 0.999, c.input(), g.data(), r.dg.data(), r.pP, r.pN);
    check(r.sum(0) == 0.0 && r.dg[0] == 0.0, "deposit off before its window");
    S.rates(1.02, 1.02, c.input(), g.data(), r.dg.data(), r.pP, r.pN);
    const double R = units::gev_to_inverse_fm(5.0) / 0.1;
    check(rel(r.sum(0), R) < 1e-12 && rel(r.sum(3), units::gev_to_inverse_fm(0.5) / 0.1) < 1e-12 &&
              rel(r.sumN(0), 3.0) < 1e-12 && r.sumN(1) == 0.0 && rel(r.sumN(2), -1.0) < 1e-12,
          "deposit inside its window: rate = amount / duration (E, p_eta, B, Q)");
    S.rates(1.1, 1.1, c.input(), g.data(), r.dg.data(), r.pP, r.pN);
    check(rel(r.sum(0), units::gev_to_inverse_fm(2.0) / 0.1) < 1e-12, "first window closed at tau + duration, second open");
    // events: 1.0, 1.05, 1.1, 1.15
    const double e0 = S.next_event_time(0.5), e1 = S.next_event_time(e0), e2 = S.next_event_time(e1),
                 e3 = S.next_event_time(e2), e4 = S.next_event_time(e3);
    check(e0 == 1.0 && e1 == 1.05 && e2 == 1.0 + 0.1 && e3 == 1.05 + 0.1 && std::isinf(e4),
          "next_event_time: window starts and ends, then +inf");
    double t = 0.9;
    double fluid[4] = {0, 0, 0, 0};
    for (int step = 0; step < 100 && t < 1.4; ++step) {
      const double t1 = std::min(t + 0.03, S.next_event_time(t));
      const double h = t1 - t;
      S.rates(t, t, c.input(), g.data(), k1.data(), r.pP, r.pN);
      double a1[4], a2[4];
      for (int m = 0; m < 4; ++m) a1[m] = r.sum(m);
      for (std::size_t q = 0; q < g.size(); ++q) g1[q] = g[q] + h * k1[q];
      S.rates(t1, t, c.input(), g1.data(), k2.data(), r.pP, r.pN);
      for (int m = 0; m < 4; ++m) a2[m] = r.sum(m);
      for (std::size_t q = 0; q < g.size(); ++q) g[q] += 0.5 * h * (k1[q] + k2[q]);
      for (int m = 0; m < 4; ++m) fluid[m] += 0.5 * h * (a1[m] + a2[m]);
      t = t1;
    }
    const double Etot = units::gev_to_inverse_fm(7.0);
    check(rel(g[S.deposited_energy_slot()], Etot) < 1e-13 && rel(fluid[0], Etot) < 1e-12,
          "file deposits: integrated energy = the file's dE, exactly", rel(fluid[0], Etot), 1e-12);
    check(rel(g[S.deposited_momentum_slot(1)], units::gev_to_inverse_fm(-4.0)) < 1e-13 &&
              rel(fluid[2], units::gev_to_inverse_fm(-4.0)) < 1e-12 &&
              rel(g[S.deposited_charge_slot(0)], 0.6) < 1e-13 && rel(g[S.deposited_charge_slot(2)], -0.2) < 1e-13,
          "file deposits: integrated momentum and charges exact");
  }

  // 9. (2+1)D file deposit uses the slab normalisation too.
  {
    Cloud c = random_cloud(2, false, 2000, 91u);
    FileDeposit d;
    d.tau = 0.5;
    d.dE = 3.0;
    d.slab_width = 2.0;  // Delta z = 2 fm
    SourceSet S(SourceGeometry{2, false, {false, false, false}}, {}, {d});
    std::vector<double> g(S.global_count());
    S.initial_globals(g.data());
    Rates r(c.n, S.global_count());
    S.rates(0.55, 0.55, c.input(), g.data(), r.dg.data(), r.pP, r.pN);
    check(rel(r.sum(0), units::gev_to_inverse_fm(3.0) / 0.1 / 2.0) < 1e-12, "(2+1)D Cartesian deposit: / Delta z");
  }

  // 10. Validation messages name the key.
  {
    const SourceGeometry g3{3, true, {false, false, false}};
    JetSource j = jet_at(0, 0, 0, "sources[1]");
    j.energy = -3.0;
    check(throws_with([&] { SourceSet(g3, {j}, {}); }, "sources[1].energy must be > 0, got -3"),
          "error: sources[1].energy must be > 0, got -3");
    j = jet_at(0, 0, 0, "sources[0]");
    j.h_jet = 0.0;
    check(throws_with([&] { SourceSet(g3, {j}, {}); }, "sources[0].h_jet must be > 0, got 0"), "error: h_jet");
    j = jet_at(0, 0, 0, "sources[2]");
    j.direction[0] = 2.0;
    check(throws_with([&] { SourceSet(g3, {j}, {}); }, "sources[2].direction must be a unit vector"), "error: direction");
    j = jet_at(0, 0, 0, "sources[0]");
    j.tau_form = 0.0;
    check(throws_with([&] { SourceSet(g3, {j}, {}); }, "sources[0].tau_form must be finite and > 0, got 0"),
          "error: tau_form in Milne");
    j = jet_at(0, 0, 0, "sources[0]");
    j.T_cut = -0.1;
    check(throws_with([&] { SourceSet(g3, {j}, {}); }, "sources[0].T_cut must be >= 0, got -0.1"), "error: T_cut");
    j = jet_at(0, 0, 0, "sources[0]");
    j.slab_width = 0.0;
    check(throws_with([&] { SourceSet(SourceGeometry{2, true, {}}, {j}, {}); }, "sources[0].delta_eta must be > 0"),
          "error: delta_eta in (2+1)D Milne");
    check(throws_with([&] { SourceSet(SourceGeometry{2, false, {}}, {j}, {}); }, "sources[0].delta_z must be > 0"),
          "error: delta_z in (2+1)D Cartesian");
    check(throws_with([&] { parse_deposition("along_jet", "sources[3]"); },
                      "sources[3].deposition must be jet_velocity or fluid_velocity, got 'along_jet'"),
          "error: deposition name");
    check(parse_deposition("fluid_velocity", "k") == Deposition::FluidVelocity &&
              parse_deposition("jet_velocity", "k") == Deposition::JetVelocity,
          "deposition names parse");
    check(throws_with([&] { SourceSet(SourceGeometry{1, true, {}}, {}, {}); }, "(2+1)D or (3+1)D"), "error: dimension 1");
    FileDeposit d;
    d.key = "sources[4]";
    d.dn[0] = 1.0;
    check(throws_with([&] { SourceSet(g3, {}, {d}); }, "sources[4].dnB must be 0: charge B is not evolved"),
          "error: charge deposit without the charge");
    d.dn[0] = 0.0;
    d.dp[2] = 1.0;
    check(throws_with([&] { SourceSet(SourceGeometry{2, true, {}}, {}, {d}); }, "sources[4].dpeta must be 0 in (2+1)D"),
          "error: longitudinal momentum in (2+1)D");
    d.dp[2] = 0.0;
    d.duration = -1.0;
    check(throws_with([&] { SourceSet(g3, {}, {d}); }, "sources[4].duration must be > 0, got -1"), "error: duration");
  }

  // 11. Deposit files: reading and errors.
  {
    const std::string path = scratch_dir + "/deposits_test.txt";
    {
      std::ofstream f(path);
      f << "# two deposits\n"
        << "tau x y eta dE dpx dpy dpeta dnB dnS dnQ\n"
        << "1.0 0.5 -0.5 0.1 2.5 1.0 0.0 0.0 0 0 0\n"
        << "\n"
        << "1.2, 0.0, 0.0, 0.0, 1.5, 0, 1, 0.25, 0, 0, 0  # comma separated\n";
    }
    const SourceGeometry g3{3, true, {false, false, false}};
    const auto deps = read_deposit_file(path, g3, 0.2, 0.4, 0.1, "sources[2]");
    check(deps.size() == 2 && deps[0].tau == 1.0 && deps[0].position[0] == 0.5 && deps[0].position[2] == 0.1 &&
              deps[0].dE == 2.5 && deps[1].dp[1] == 1.0 && deps[1].dp[2] == 0.25 && deps[1].duration == 0.2 &&
              deps[1].h == 0.4 && deps[1].key.find("line 5") != std::string::npos,
          "deposit file parsed (blanks, commas, comments)");
    SourceSet S(g3, {}, deps);
    check(S.next_event_time(0.0) == 1.0 && S.next_event_time(1.0) == 1.2, "file deposits: next_event_time");
    {
      std::ofstream f(path);
      f << "tau x y eta dE dpx dpy dpeta dnB dnS dnQ\n1.0 0.5 -0.5 0.1 2.5 1.0 0.0 0.0 0 0\n";
    }
    check(throws_with([&] { read_deposit_file(path, g3, 0.1, 0.3, 0.1, "sources[2]"); },
                      "sources[2].path: " + path + " line 2: expected 11 numbers, got 10"),
          "error: short line names key, file and line");
    {
      std::ofstream f(path);
      f << "tau x y z dE dpx dpy dpz dnB dnS dnQ\n";
    }
    check(throws_with([&] { read_deposit_file(path, g3, 0.1, 0.3, 0.1, "sources[2]"); }, "expected the header"),
          "error: Cartesian header in a Milne run");
    check(read_deposit_file(path, SourceGeometry{3, false, {}}, 0.1, 0.3, 1.0, "s").empty(),
          "Cartesian header accepted in a Cartesian run");
    {
      std::ofstream f(path);
      f << "tau x y eta dE dpx dpy dpeta dnB dnS dnQ\n1.0 0.5 nan 0.1 2.5 1.0 0.0 0.0 0 0 0\n";
    }
    check(throws_with([&] { read_deposit_file(path, g3, 0.1, 0.3, 0.1, "sources[2]"); }, "column 3 is not a finite number"),
          "error: non-finite value");
    check(throws_with([&] { read_deposit_file("/nonexistent/x.txt", g3, 0.1, 0.3, 0.1, "sources[2]"); },
                      "sources[2].path: cannot open"),
          "error: missing file");
  }

  // 12. next_event_time with jets; sampling of directions.
  {
    JetSource a = jet_at(0, 0, 0), b = jet_at(0, 0, 0);
    a.tau_form = 0.8;
    b.tau_form = 1.5;
    SourceSet S(SourceGeometry{3, true, {}}, {a, b}, {});
    check(S.next_event_time(0.6) == 0.8 && S.next_event_time(0.8) == 1.5 && std::isinf(S.next_event_time(1.5)),
          "next_event_time: formation times, strictly after tau");
    check(sample_transverse_angle(42) == sample_transverse_angle(42) &&
              sample_transverse_angle(42) != sample_transverse_angle(43),
          "sampled angle deterministic per seed");
    const auto phis = sample_transverse_angles(7, 200000);
    double mean = 0.0, c1 = 0.0, s1 = 0.0;
    bool range = true;
    for (double p : phis) {
      mean += p;
      c1 += std::cos(p);
      s1 += std::sin(p);
      range &= p >= 0.0 && p < 2.0 * units::pi;
    }
    mean /= phis.size();
    check(range && std::abs(mean - units::pi) < 0.02 && std::abs(c1 / phis.size()) < 0.01 &&
              std::abs(s1 / phis.size()) < 0.01 && phis[0] == sample_transverse_angle(7),
          "sampled angles uniform in [0, 2 pi)", std::abs(mean - units::pi), 0.02);
    const auto bb = back_to_back(5.0);
    check(std::abs(bb[0] - 5.0) < 1e-15 && std::abs(bb[1] - (5.0 - units::pi)) < 1e-15, "back_to_back(5) = (5, 5 - pi)");
    const auto pair = make_dijet(jet_at(0, 0, 0), 0.4);
    check(pair[0].direction[0] == -pair[1].direction[0] && pair[0].direction[1] == -pair[1].direction[1] &&
              std::abs(pair[0].direction[0] - std::cos(0.4)) < 1e-16,
          "make_dijet: exactly opposite directions");
  }

  // 13. Determinism across thread counts (n above kParallelMin), and the history.
  {
    Cloud c = random_cloud(3, true, 6000, 131u, 1.0, 0.3);
    JetSource j1 = jet_at(0.0, 0.0, 0.2), j2 = jet_at(0.0, 0.0, 0.2 + units::pi);
    j2.deposition = Deposition::FluidVelocity;
    FileDeposit d;
    d.tau = 0.9;
    d.dE = 1.0;
    SourceSet S(SourceGeometry{3, true, {}}, {j1, j2}, {d});
    std::vector<double> g(S.global_count());
    S.initial_globals(g.data());
    Rates r1(c.n, S.global_count()), r2(c.n, S.global_count());
    omp_set_num_threads(1);
    S.rates(0.95, 0.95, c.input(), g.data(), r1.dg.data(), r1.pP, r1.pN);
    omp_set_num_threads(std::max(4, omp_get_num_procs()));
    S.rates(0.95, 0.95, c.input(), g.data(), r2.dg.data(), r2.pP, r2.pN);
    bool same = r1.dg == r2.dg;
    for (int m = 0; m < 4; ++m) same &= r1.P[m] == r2.P[m];
    check(same && r1.dg[0] < 0.0 && r1.dg[1] < 0.0, "rates bitwise identical on 1 and " +
                                                         std::to_string(std::max(4, omp_get_num_procs())) + " threads");
    S.record(0.95, c.input(), g.data());
    S.record(0.5, c.input(), g.data());
    std::vector<double> g0 = g;
    g0[0] = 0.0;
    S.record(0.95, c.input(), g0.data());
    const auto& hst = S.history();
    check(hst.size() == 6 && !hst[4].active && hst[4].rate == 0.0 && hst[5].active, "history: a spent jet is inactive");
    check(hst.size() == 6 && hst[0].jet == 0 && hst[1].jet == 1 && hst[0].active && rel(hst[0].rate, -r1.dg[0]) < 1e-15 &&
              std::abs(hst[0].position[0] - 0.35 * std::cos(0.2)) < 1e-15 && !hst[2].active && hst[2].rate == 0.0 &&
              hst[0].energy == g[0],
          "history: one record per jet, rate = the loss in rates()");
  }

  // 14. medium_entropy (sources.hpp, MEDIUM ENTROPY): a lattice at s = 150 with s doubled within
  //     0.5 fm of the jet (a stand-in for its own deposit). local reads the bump; undisturbed reads
  //     the medium 2 (h_jet + h) = 1 fm ahead, outside the bump's reach (0.5 + 2h = 0.9 fm), and
  //     deposits with the same weights at x_jet.
  {
    const double s = 150.0;
    Cloud c = lattice(2, true, 0.1, 2.5, s, 0.3);
    const double xj = -0.5, yj = 0.2;
    for (Index a = 0; a < c.n; ++a)
      if (std::hypot(c.pos[0][a] - xj, c.pos[1][a] - yj) < 0.5) c.s[a] = 2.0 * s;
    double loss[2], P0[2][2];
    std::vector<double> shape[2];
    for (int m = 0; m < 2; ++m) {
      JetSource j = jet_at(xj, yj, 0.0);
      j.tau_form = 1.0;
      j.medium = m == 0 ? MediumEntropy::Local : MediumEntropy::Undisturbed;
      SourceSet S(SourceGeometry{2, true, {false, false, false}}, {j}, {});
      std::vector<double> g(S.global_count());
      S.initial_globals(g.data());
      Rates r(c.n, S.global_count());
      S.rates(1.0, 1.0, c.input(), g.data(), r.dg.data(), r.pP, r.pN);
      loss[m] = -r.dg[0];
      shape[m] = r.P[0];
      P0[m][0] = r.sum(0);
      P0[m][1] = r.dg[S.deposited_energy_slot()];
    }
    const double expect = units::gev_to_inverse_fm(30.0) * s / 200.0;
    check(rel(loss[1], expect) < 1e-3, "undisturbed: dE/dl of the medium ahead, not of the bump at the jet",
          rel(loss[1], expect), 1e-3);
    check(loss[0] > 1.5 * expect, "local: dE/dl reads the bump at the jet (x " + std::to_string(loss[0] / expect) + ")");
    double worst = 0.0;
    for (Index a = 0; a < c.n; ++a) worst = std::max(worst, std::abs(shape[1][a] - shape[0][a] * loss[1] / loss[0]));
    double maxP = 0.0;
    for (double v : shape[1]) maxP = std::max(maxP, v);
    check(maxP > 0.0 && worst <= 1e-14 * maxP, "undisturbed deposits with the weights at x_jet (those of local)",
          worst / maxP, 1e-14);
    check(rel(P0[1][0] * 0.1, loss[1]) < 1e-12 && rel(P0[1][1] * 0.1, loss[1]) < 1e-15,
          "undisturbed: deposited = loss / slab");
    check(parse_medium_entropy("undisturbed", "k") == MediumEntropy::Undisturbed &&
              std::string(medium_entropy_name(MediumEntropy::Local)) == "local" &&
              throws_with([] { parse_medium_entropy("ahead", "sources[2]"); },
                          "sources[2].medium_entropy must be local or undisturbed, got 'ahead'"),
          "medium_entropy: names and the error naming the key");
  }

  // 15. JET EXHAUSTION: a 1 GeV jet at s = s0 (30 GeV/fm: spent after 1/30 fm) and RK2 steps of
  //     0.05 fm/c with the step bookkeeping of the simulation. Without the cap the first step
  //     removes 1.5 GeV; with it the jet ends the step at 0 (never below), the fluid got exactly
  //     1 GeV / slab, and the jet is inactive from the next step on. jet_step_limit(): the dt at
  //     which the first stage's loss spends the jet.
  {
    Cloud c = lattice(2, true, 0.1, 2.5, 200.0, 0.3);
    JetSource j = jet_at(-0.5, 0.0, 0.0);
    j.slab_width = 0.1;
    j.energy = 1.0;
    SourceSet S(SourceGeometry{2, true, {false, false, false}}, {j}, {});
    std::vector<double> g(S.global_count()), g1(S.global_count()), k1(S.global_count()), k2(S.global_count());
    S.initial_globals(g.data());
    Rates r(c.n, S.global_count());
    const double E0 = units::gev_to_inverse_fm(1.0), full = units::gev_to_inverse_fm(30.0);
    // first stage with a short assumed length: uncapped; the limit is E0 / loss
    S.begin_step(g.data(), 0.01);
    S.rates(0.6, 0.6, c.input(), g.data(), k1.data(), r.pP, r.pN);
    check(rel(-k1[0], full) < 1e-3 && rel(S.jet_step_limit(), E0 / -k1[0]) < 1e-15,
          "jet_step_limit = E0 / first-stage loss (uncapped when E0/dt exceeds it)", S.jet_step_limit(), E0 / -k1[0]);
    S.end_step();
    check(std::isinf(S.jet_step_limit()), "jet_step_limit outside a step: +inf");
    double t = 0.6, fluid = 0.0;
    bool never_below = true, capped = false;
    for (int step = 0; step < 3; ++step) {
      const double dt = 0.05;
      S.begin_step(g.data(), dt);
      S.rates(t, t, c.input(), g.data(), k1.data(), r.pP, r.pN);
      capped |= step == 0 && rel(-k1[0], E0 / dt) < 1e-15;
      const double e1 = r.sum(0);
      S.set_step_length(dt);
      for (std::size_t q = 0; q < g.size(); ++q) g1[q] = g[q] + dt * k1[q];
      S.rates(t + dt, t, c.input(), g1.data(), k2.data(), r.pP, r.pN);
      const double e2 = r.sum(0);
      S.end_step();
      for (std::size_t q = 0; q < g.size(); ++q) g[q] += 0.5 * dt * (k1[q] + k2[q]);
      fluid += 0.5 * dt * (e1 + e2);
      never_below &= g[0] >= -1e-15 * E0;  // 0 to round-off: dt (E0/dt) is E0 to one ulp
      t += dt;
      if (step == 1) check(k1[0] == 0.0 && k2[0] == 0.0 && e1 == 0.0, "a spent jet is inactive in the next step");
    }
    check(capped, "first stage capped at E0/dt");
    check(never_below && std::abs(g[0]) < 1e-15 * E0, "capped: the jet ends at 0, never below", g[0] / E0, 1e-15);
    check(rel(0.1 * g[S.deposited_energy_slot()], E0) < 1e-14 && rel(fluid, g[S.deposited_energy_slot()]) < 1e-12,
          "capped: deposited = E0 / slab, the particles' dP^0 integrate to it",
          rel(0.1 * g[S.deposited_energy_slot()], E0), 1e-14);
  }

  std::printf("%s: %d failure(s)\n", failures ? "FAILED" : "OK", failures);
  return failures;
}
