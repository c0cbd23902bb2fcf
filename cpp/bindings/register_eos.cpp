// Equations of state, vectorised over NumPy arrays, in physical units (GeV, GeV/fm^3, 1/fm^3).
//
// Charged families (docs/eos.md): ChargedConformalEoS, ConformalDiagonalEoS, TanhConformalEoS,
// LatticeEoS (with LatticeTable), EoSLadder. Each has
//   from_temperature_mu(T, muB=0, muS=0, muQ=0)        T, mu [GeV]
//   from_densities(e, nB=0, nS=0, nQ=0, guess=None)    e [GeV/fm^3], n [1/fm^3], guess (..., 4) [GeV]
//   from_entropy_densities(s, nB=0, nS=0, nQ=0, guess=None)
//   in_domain(T, muB=0, muS=0, muQ=0), derivatives(T, muB=0, muS=0, muQ=0)
// Arguments are scalars or arrays of one common size (read flattened, C order; scalars are
// broadcast); results are dicts of arrays shaped like the first non-scalar argument. Loops run
// in parallel (OpenMP) without the GIL: every EoS call is a pure const function.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <array>
#include <memory>
#include <string>
#include <vector>

#include "relsph/eos.hpp"
#include "relsph/eos_ladder.hpp"
#include "relsph/error.hpp"
#include "relsph/units.hpp"

namespace py = pybind11;
using Array = py::array_t<double, py::array::c_style | py::array::forcecast>;
using IntArray = py::array_t<int, py::array::c_style | py::array::forcecast>;

namespace {

template <class F>
py::dict tabulate(const Array& x, F&& thermo_of) {
  const auto n = x.size();
  py::array_t<double> T(n), e(n), p(n), s(n), cs2(n);
  const double* in = x.data();
  for (py::ssize_t i = 0; i < n; ++i) {
    const relsph::Thermo th = thermo_of(in[i]);
    T.mutable_data()[i] = relsph::units::inverse_fm_to_gev(th.temperature);
    e.mutable_data()[i] = relsph::units::internal_to_gev_per_fm3(th.energy_density);
    p.mutable_data()[i] = relsph::units::internal_to_gev_per_fm3(th.pressure);
    s.mutable_data()[i] = th.entropy_density;
    cs2.mutable_data()[i] = th.sound_speed_squared;
  }
  py::dict d;
  d["temperature"] = T.reshape(x.request().shape);
  d["energy_density"] = e.reshape(x.request().shape);
  d["pressure"] = p.reshape(x.request().shape);
  d["entropy_density"] = s.reshape(x.request().shape);
  d["sound_speed_squared"] = cs2.reshape(x.request().shape);
  return d;
}

// ---------------------------------------------------------------------------------------------
// Charged families

constexpr double hbarc = relsph::units::hbarc;

/// Four broadcast inputs of one common size.
struct Inputs4 {
  Array a[4];
  py::ssize_t n = 1;
  std::vector<py::ssize_t> shape;  // empty: all scalar
  double at(int k, py::ssize_t i) const { return a[k].data()[a[k].size() == 1 ? 0 : i]; }
};

Inputs4 gather4(const char* what, const char* const names[4], const py::object (&args)[4]) {
  Inputs4 r;
  bool scalar = true;
  for (int k = 0; k < 4; ++k) {
    r.a[k] = Array::ensure(args[k]);
    if (!r.a[k]) throw relsph::Error(std::string("eos: ") + what + ": '" + names[k] + "' is not convertible to a float array");
    if (r.a[k].size() != 1) {
      if (scalar) {
        scalar = false;
        r.n = r.a[k].size();
        r.shape.assign(r.a[k].shape(), r.a[k].shape() + r.a[k].ndim());
      } else if (r.a[k].size() != r.n) {
        throw relsph::Error(std::string("eos: ") + what + ": '" + names[k] + "' has " + std::to_string(r.a[k].size()) +
                            " values, expected 1 or " + std::to_string(r.n));
      }
    }
  }
  return r;
}

/// Output columns of a thermodynamic state.
struct ThermoColumns {
  static constexpr int n_double = 15;
  static constexpr const char* names[n_double] = {"temperature", "mu_B",   "mu_S",  "mu_Q",   "pressure",
                                                  "energy_density", "entropy_density", "n_B", "n_S", "n_Q",
                                                  "cs2",         "dp_de",  "dp_dn_B", "dp_dn_S", "dp_dn_Q"};
  std::vector<py::array_t<double>> cols;
  py::array_t<int> status, iterations, rung;
  std::vector<double*> ptr;
  int *st = nullptr, *it = nullptr, *rg = nullptr;

  explicit ThermoColumns(py::ssize_t n, bool inversion) {
    for (int k = 0; k < n_double; ++k) {
      cols.emplace_back(n);
      ptr.push_back(cols.back().mutable_data());
    }
    if (inversion) {
      status = py::array_t<int>(n);
      iterations = py::array_t<int>(n);
      rung = py::array_t<int>(n);
      st = status.mutable_data();
      it = iterations.mutable_data();
      rg = rung.mutable_data();
    }
  }
  void set(py::ssize_t i, const relsph::ChargedThermo& t) {
    const double v[n_double] = {t.T * hbarc,        t.mu[0] * hbarc,    t.mu[1] * hbarc,    t.mu[2] * hbarc,
                                t.p * hbarc,        t.e * hbarc,        t.s,                t.n[0],
                                t.n[1],             t.n[2],             t.cs2,              t.dp_de,
                                t.dp_dn[0] * hbarc, t.dp_dn[1] * hbarc, t.dp_dn[2] * hbarc};
    for (int k = 0; k < n_double; ++k) ptr[k][i] = v[k];
  }
  void set(py::ssize_t i, const relsph::InversionResult& r) {
    set(i, r.thermo);
    st[i] = static_cast<int>(r.status);
    it[i] = r.iterations;
    rg[i] = r.rung;
  }
  py::dict dict(const std::vector<py::ssize_t>& shape) {
    py::dict d;
    for (int k = 0; k < n_double; ++k) d[names[k]] = cols[k].reshape(shape);
    if (st != nullptr) {
      d["status"] = status.reshape(shape);
      d["iterations"] = iterations.reshape(shape);
      d["rung"] = rung.reshape(shape);
    }
    return d;
  }
};

template <class Eos>
py::dict forward(const Eos& eos, py::object T, py::object muB, py::object muS, py::object muQ) {
  static const char* const names[4] = {"T", "muB", "muS", "muQ"};
  const py::object args[4] = {T, muB, muS, muQ};
  const Inputs4 in = gather4("from_temperature_mu", names, args);
  ThermoColumns out(in.n, false);
  {
    py::gil_scoped_release release;
#pragma omp parallel for schedule(static) if (in.n > 256)
    for (py::ssize_t i = 0; i < in.n; ++i) {
      const double mu[3] = {in.at(1, i) / hbarc, in.at(2, i) / hbarc, in.at(3, i) / hbarc};
      out.set(i, eos.from_temperature_mu(in.at(0, i) / hbarc, mu));
    }
  }
  return out.dict(in.shape);
}

template <class Eos>
py::dict invert(const Eos& eos, bool energy, py::object x, py::object nB, py::object nS, py::object nQ,
                py::object guess) {
  static const char* const names_e[4] = {"e", "nB", "nS", "nQ"};
  static const char* const names_s[4] = {"s", "nB", "nS", "nQ"};
  const py::object args[4] = {x, nB, nS, nQ};
  const Inputs4 in = gather4(energy ? "from_densities" : "from_entropy_densities", energy ? names_e : names_s, args);
  Array g;
  bool have_guess = !guess.is_none();
  if (have_guess) {
    g = Array::ensure(guess);
    if (!g || g.ndim() < 1 || g.shape(g.ndim() - 1) != 4 || (g.size() != 4 && g.size() != 4 * in.n))
      throw relsph::Error("eos: guess must have shape (4,) or (..., 4) with one row per point: T, muB, muS, muQ [GeV]");
  }
  ThermoColumns out(in.n, true);
  {
    py::gil_scoped_release release;
#pragma omp parallel for schedule(dynamic, 64) if (in.n > 64)
    for (py::ssize_t i = 0; i < in.n; ++i) {
      const double n[3] = {in.at(1, i), in.at(2, i), in.at(3, i)};
      double gv[4];
      const double* gp = nullptr;
      if (have_guess) {
        const double* row = g.data() + (g.size() == 4 ? 0 : 4 * i);
        for (int k = 0; k < 4; ++k) gv[k] = row[k] / hbarc;
        gp = gv;
      }
      const double v = energy ? in.at(0, i) / hbarc : in.at(0, i);
      out.set(i, energy ? eos.from_densities(v, n, gp) : eos.from_entropy_densities(v, n, gp));
    }
  }
  return out.dict(in.shape);
}

template <class Eos>
py::array_t<bool> domain(const Eos& eos, py::object T, py::object muB, py::object muS, py::object muQ) {
  static const char* const names[4] = {"T", "muB", "muS", "muQ"};
  const py::object args[4] = {T, muB, muS, muQ};
  const Inputs4 in = gather4("in_domain", names, args);
  py::array_t<bool> out(in.n);
  bool* o = out.mutable_data();
  {
    py::gil_scoped_release release;
#pragma omp parallel for schedule(static) if (in.n > 256)
    for (py::ssize_t i = 0; i < in.n; ++i) {
      const double mu[3] = {in.at(1, i) / hbarc, in.at(2, i) / hbarc, in.at(3, i) / hbarc};
      o[i] = eos.in_domain(in.at(0, i) / hbarc, mu);
    }
  }
  return out.reshape(in.shape);
}

/// p [GeV/fm^3], gradient (s, nB, nS, nQ) [1/fm^3], Hessian [1/(fm^3 GeV)] in (T, muB, muS, muQ).
template <class F>
py::dict derivative_dict(py::object T, py::object muB, py::object muS, py::object muQ, F&& deriv) {
  static const char* const names[4] = {"T", "muB", "muS", "muQ"};
  const py::object args[4] = {T, muB, muS, muQ};
  const Inputs4 in = gather4("derivatives", names, args);
  py::array_t<double> p(in.n), g(std::vector<py::ssize_t>{in.n, 4}), h(std::vector<py::ssize_t>{in.n, 4, 4});
  double *pp = p.mutable_data(), *gp = g.mutable_data(), *hp = h.mutable_data();
  {
    py::gil_scoped_release release;
#pragma omp parallel for schedule(static) if (in.n > 256)
    for (py::ssize_t i = 0; i < in.n; ++i) {
      const double mu[3] = {in.at(1, i) / hbarc, in.at(2, i) / hbarc, in.at(3, i) / hbarc};
      const relsph::PressureDerivatives d = deriv(in.at(0, i) / hbarc, mu);
      pp[i] = d.p * hbarc;
      for (int a = 0; a < 4; ++a) {
        gp[4 * i + a] = d.g[a];
        for (int b = 0; b < 4; ++b) hp[16 * i + 4 * a + b] = d.h[a][b] / hbarc;
      }
    }
  }
  std::vector<py::ssize_t> gs = in.shape, hs = in.shape;
  gs.push_back(4);
  hs.push_back(4);
  hs.push_back(4);
  py::dict d;
  d["pressure"] = p.reshape(in.shape);
  d["gradient"] = g.reshape(gs);
  d["hessian"] = h.reshape(hs);
  return d;
}

template <class Eos, class Cls>
void bind_common(Cls& cls) {
  const py::object zero = py::float_(0.0);
  cls.def(
         "from_temperature_mu",
         [](const Eos& eos, py::object T, py::object muB, py::object muS, py::object muQ) {
           return forward(eos, T, muB, muS, muQ);
         },
         py::arg("T"), py::arg("muB") = zero, py::arg("muS") = zero, py::arg("muQ") = zero,
         "Thermodynamics at T, mu_B, mu_S, mu_Q [GeV]: dict of arrays (GeV, GeV/fm^3, 1/fm^3).")
      .def(
          "from_densities",
          [](const Eos& eos, py::object e, py::object nB, py::object nS, py::object nQ, py::object guess) {
            return invert(eos, true, e, nB, nS, nQ, guess);
          },
          py::arg("e"), py::arg("nB") = zero, py::arg("nS") = zero, py::arg("nQ") = zero, py::arg("guess") = py::none(),
          "Invert e [GeV/fm^3], n_B, n_S, n_Q [1/fm^3] -> T, mu; adds status, iterations, rung.")
      .def(
          "from_entropy_densities",
          [](const Eos& eos, py::object s, py::object nB, py::object nS, py::object nQ, py::object guess) {
            return invert(eos, false, s, nB, nS, nQ, guess);
          },
          py::arg("s"), py::arg("nB") = zero, py::arg("nS") = zero, py::arg("nQ") = zero, py::arg("guess") = py::none(),
          "Invert s, n_B, n_S, n_Q [1/fm^3] -> T, mu; adds status, iterations, rung.")
      .def(
          "in_domain",
          [](const Eos& eos, py::object T, py::object muB, py::object muS, py::object muQ) {
            return domain(eos, T, muB, muS, muQ);
          },
          py::arg("T"), py::arg("muB") = zero, py::arg("muS") = zero, py::arg("muQ") = zero)
      .def(
          "derivatives",
          [](const Eos& eos, py::object T, py::object muB, py::object muS, py::object muQ) {
            return derivative_dict(T, muB, muS, muQ, [&](double t, const double(&mu)[3]) { return eos.derivatives(t, mu); });
          },
          py::arg("T"), py::arg("muB") = zero, py::arg("muS") = zero, py::arg("muQ") = zero,
          "p [GeV/fm^3], gradient (s, nB, nS, nQ) [1/fm^3], hessian d2p/dv2 [1/(fm^3 GeV)], v = (T, muB, muS, muQ).");
}

std::array<double, 3> to_gev3(const double (&v)[3]) { return {v[0] * hbarc, v[1] * hbarc, v[2] * hbarc}; }

template <class Eos, class Cls>
void bind_conformal_params(Cls& cls) {
  cls.def_property_readonly("c", [](const Eos& e) { return e.c; })
      .def_property_readonly("T0", [](const Eos& e) { return e.T0 * hbarc; }, "[GeV]")
      .def_property_readonly("mu0", [](const Eos& e) { return to_gev3(e.mu0); }, "(mu_B0, mu_S0, mu_Q0) [GeV]");
}

std::array<double, 3> mu0_of(const std::array<double, 3>& mu0_gev) {
  for (double v : mu0_gev)
    if (!(v > 0.0)) throw relsph::Error("eos: mu0 must be > 0");
  return mu0_gev;
}

std::shared_ptr<relsph::LatticeTable> make_table(double x0, double dx, const IntArray& orders, const Array& weights,
                                                       const Array& chi, const IntArray& charges, const Array& hrg,
                                                       const IntArray& threshold_charges, const Array& threshold_mass) {
  auto t = std::make_shared<relsph::LatticeTable>();
  t->x0 = x0;
  t->dx = dx;
  if (chi.ndim() != 3 || chi.shape(2) != 3) throw relsph::Error("eos: lattice table: chi must be (nodes, terms, 3)");
  if (hrg.ndim() != 3 || hrg.shape(2) != 3) throw relsph::Error("eos: lattice table: hrg must be (nodes, classes, 3)");
  t->n_nodes = static_cast<int>(chi.shape(0));
  if (orders.ndim() != 2 || orders.shape(1) != 3 || orders.shape(0) != chi.shape(1))
    throw relsph::Error("eos: lattice table: orders must be (terms, 3)");
  if (charges.ndim() != 2 || charges.shape(1) != 3 || charges.shape(0) != hrg.shape(1))
    throw relsph::Error("eos: lattice table: charges must be (classes, 3)");
  if (threshold_charges.ndim() != 2 || threshold_charges.shape(1) != 3)
    throw relsph::Error("eos: lattice table: threshold_charges must be (n, 3)");
  for (py::ssize_t i = 0; i < orders.shape(0); ++i)
    t->orders.push_back({orders.at(i, 0), orders.at(i, 1), orders.at(i, 2)});
  t->weights.assign(weights.data(), weights.data() + weights.size());
  t->chi.assign(chi.data(), chi.data() + chi.size());
  t->hrg_nodes = static_cast<int>(hrg.shape(0));
  for (py::ssize_t i = 0; i < charges.shape(0); ++i)
    t->charges.push_back({charges.at(i, 0), charges.at(i, 1), charges.at(i, 2)});
  t->hrg.assign(hrg.data(), hrg.data() + hrg.size());
  for (py::ssize_t i = 0; i < threshold_charges.shape(0); ++i)
    t->threshold_charges.push_back({threshold_charges.at(i, 0), threshold_charges.at(i, 1), threshold_charges.at(i, 2)});
  for (py::ssize_t i = 0; i < threshold_mass.size(); ++i) t->threshold_mass.push_back(threshold_mass.data()[i] / hbarc);
  t->validate();
  return t;
}

}  // namespace

void register_eos(py::module_& m) {
  using relsph::ConformalEoS;
  py::class_<ConformalEoS>(m, "ConformalEoS", "Conformal EoS P = c T^4 = e/3 (docs/physics.md §6.1).")
      .def(py::init([](double c) { return ConformalEoS{c}; }), py::arg("c") = 4.6332309550)
      .def_readonly("c", &ConformalEoS::c)
      .def(
          "from_temperature",
          [](const ConformalEoS& eos, const Array& T) {
            return tabulate(T, [&](double t) { return eos.from_temperature(relsph::units::gev_to_inverse_fm(t)); });
          },
          py::arg("temperature"), "Thermodynamics from T [GeV].")
      .def(
          "from_energy_density",
          [](const ConformalEoS& eos, const Array& e) {
            return tabulate(e, [&](double v) { return eos.from_energy_density(relsph::units::gev_per_fm3_to_internal(v)); });
          },
          py::arg("energy_density"), "Thermodynamics from e [GeV/fm^3].")
      .def(
          "from_entropy_density",
          [](const ConformalEoS& eos, const Array& s) {
            return tabulate(s, [&](double v) { return eos.from_entropy_density(v); });
          },
          py::arg("entropy_density"), "Thermodynamics from s [1/fm^3].");

  // ---- charged families ----------------------------------------------------------------------
  py::enum_<relsph::InversionStatus>(m, "InversionStatus")
      .value("Ok", relsph::InversionStatus::Ok)
      .value("NotConverged", relsph::InversionStatus::NotConverged)
      .value("OutsideDomain", relsph::InversionStatus::OutsideDomain)
      .value("Invalid", relsph::InversionStatus::Invalid);

  using relsph::ChargedConformalEoS;
  using relsph::ConformalDiagonalEoS;
  using relsph::EoSLadder;
  using relsph::LatticeEoS;
  using relsph::LatticeTable;
  using relsph::TanhConformalEoS;
  using V3 = std::array<double, 3>;
  const V3 one{1.0, 1.0, 1.0};

  auto conf = py::class_<ChargedConformalEoS>(
      m, "ChargedConformalEoS", "p = c T0^4 X^2, X = (T/T0)^2 + sum (mu_X/mu_X0)^2 (docs/physics.md §6.1); closed-form inversion.");
  conf.def(py::init([](double c, double T0, const V3& mu0) {
             const V3 m0 = mu0_of(mu0);
             if (!(c > 0.0) || !(T0 > 0.0)) throw relsph::Error("eos: conformal: c and T0 must be > 0");
             const double mu[3] = {m0[0] / hbarc, m0[1] / hbarc, m0[2] / hbarc};
             return ChargedConformalEoS(c, T0 / hbarc, mu);
           }),
           py::arg("c") = 4.6332309550, py::arg("T0") = 1.0, py::arg("mu0") = one, "T0, mu0 in GeV.");
  bind_conformal_params<ChargedConformalEoS>(conf);
  bind_common<ChargedConformalEoS>(conf);

  auto diag = py::class_<ConformalDiagonalEoS>(
      m, "ConformalDiagonalEoS", "p = c T0^4 [(T/T0)^4 + sum (mu_X/mu_X0)^4] (docs/physics.md §6.2); closed-form inversion.");
  diag.def(py::init([](double c, double T0, const V3& mu0) {
             const V3 m0 = mu0_of(mu0);
             if (!(c > 0.0) || !(T0 > 0.0)) throw relsph::Error("eos: conformal_diagonal: c and T0 must be > 0");
             const double mu[3] = {m0[0] / hbarc, m0[1] / hbarc, m0[2] / hbarc};
             return ConformalDiagonalEoS(c, T0 / hbarc, mu);
           }),
           py::arg("c") = 4.6332309550, py::arg("T0") = 1.0, py::arg("mu0") = one, "T0, mu0 in GeV.");
  bind_conformal_params<ConformalDiagonalEoS>(diag);
  bind_common<ConformalDiagonalEoS>(diag);

  auto tanh = py::class_<TanhConformalEoS>(
      m, "TanhConformalEoS", "p = f(T) p_conformal, f = (1 + tanh((T - Tc)/Ts))/2 (docs/physics.md §6.3); numerical inversion.");
  tanh.def(py::init([](double c, double T0, const V3& mu0, double Tc, double Ts) {
             const V3 m0 = mu0_of(mu0);
             if (!(c > 0.0) || !(T0 > 0.0) || !(Ts > 0.0)) throw relsph::Error("eos: tanh_conformal: c, T0, Ts must be > 0");
             const double mu[3] = {m0[0] / hbarc, m0[1] / hbarc, m0[2] / hbarc};
             return TanhConformalEoS(ChargedConformalEoS(c, T0 / hbarc, mu), Tc / hbarc, Ts / hbarc);
           }),
           py::arg("c") = 4.6332309550, py::arg("T0") = 1.0, py::arg("mu0") = one, py::arg("Tc") = 0.220,
           py::arg("Ts") = 0.120, "T0, mu0, Tc, Ts in GeV.");
  tanh.def_property_readonly("c", [](const TanhConformalEoS& e) { return e.conformal.c; })
      .def_property_readonly("T0", [](const TanhConformalEoS& e) { return e.conformal.T0 * hbarc; })
      .def_property_readonly("mu0", [](const TanhConformalEoS& e) { return to_gev3(e.conformal.mu0); })
      .def_property_readonly("Tc", [](const TanhConformalEoS& e) { return e.Tc * hbarc; })
      .def_property_readonly("Ts", [](const TanhConformalEoS& e) { return e.Ts * hbarc; });
  bind_common<TanhConformalEoS>(tanh);

  using TablePtr = std::shared_ptr<LatticeTable>;
  py::class_<LatticeTable, TablePtr>(m, "LatticeTable",
                                     "Tabulated chi_ijk(T) and HRG classes a_c(T) on a grid in x = ln(T/GeV) "
                                     "(built by relsph.eos.lattice_table).")
      .def(py::init(&make_table), py::arg("x0"), py::arg("dx"), py::arg("orders"), py::arg("weights"), py::arg("chi"),
           py::arg("charges"), py::arg("hrg"), py::arg("threshold_charges"), py::arg("threshold_mass"),
           "chi (nodes, terms, 3), hrg (hrg_nodes, classes, 3): value, d/dx, d2/dx2; threshold_mass [GeV].")
      .def_property_readonly("T_min", [](const LatticeTable& t) { return t.T_min() * hbarc; })
      .def_property_readonly("T_max", [](const LatticeTable& t) { return t.T_max() * hbarc; })
      .def_property_readonly("T_hrg_max", [](const LatticeTable& t) { return t.T_hrg_max() * hbarc; })
      .def_property_readonly("n_terms", &LatticeTable::n_terms)
      .def_property_readonly("n_classes", &LatticeTable::n_classes);

  auto lat = py::class_<LatticeEoS>(m, "LatticeEoS",
                                    "BQS Taylor lattice EoS (arXiv:1902.06723) joined to an HRG below T_switch (docs/eos.md).");
  lat.def(py::init([](TablePtr table, double T_switch, double dT_switch, double mu_over_T_max, double tolerance,
                       const std::string& solver) {
            relsph::LatticeEoSParameters p;
            static const char* const solvers[4] = {"newton", "gsl", "newton_only", "gsl_only"};
            int k = 0;
            while (k < 4 && solver != solvers[k]) ++k;
            if (k == 4)
              throw relsph::Error("eos: solver must be newton, gsl, newton_only or gsl_only, got '" + solver + "'");
            p.options.method = static_cast<relsph::InversionMethod>(k);
            p.T_switch = T_switch / hbarc;
            p.dT_switch = dT_switch / hbarc;
            p.mu_over_T_max = mu_over_T_max;
            p.search_mu_over_T = std::max(p.search_mu_over_T, mu_over_T_max);
            p.options.tolerance = tolerance;
            return LatticeEoS(std::move(table), p);
          }),
          py::arg("table"), py::arg("T_switch") = 0.145, py::arg("dT_switch") = 0.020, py::arg("mu_over_T_max") = 2.5,
          py::arg("tolerance") = 1e-12, py::arg("solver") = "newton",
          "T_switch (centre), dT_switch (half-width of the switching window) in GeV. solver: the order of the "
          "iterative solvers (newton: Newton, then GSL hybridsj, then the bracket; gsl: GSL first; newton_only, "
          "gsl_only: that solver alone; docs/eos.md).")
      .def_property_readonly("T_switch", [](const LatticeEoS& e) { return e.parameters().T_switch * hbarc; })
      .def_property_readonly("dT_switch", [](const LatticeEoS& e) { return e.parameters().dT_switch * hbarc; })
      .def_property_readonly("mu_over_T_max", [](const LatticeEoS& e) { return e.parameters().mu_over_T_max; })
      .def_property_readonly("solver",
                             [](const LatticeEoS& e) {
                               static const char* const solvers[4] = {"newton", "gsl", "newton_only", "gsl_only"};
                               return std::string(solvers[static_cast<int>(e.parameters().options.method)]);
                             })
      .def_property_readonly("T_min", [](const LatticeEoS& e) { return e.T_min() * hbarc; })
      .def_property_readonly("T_max", [](const LatticeEoS& e) { return e.T_max() * hbarc; })
      .def(
          "switch_weight",
          [](const LatticeEoS& e, const Array& T) {
            py::array_t<double> out(T.size());
            for (py::ssize_t i = 0; i < T.size(); ++i) out.mutable_data()[i] = e.switch_weight(T.data()[i] / hbarc);
            return out.reshape(T.request().shape);
          },
          py::arg("T"), "f(T): weight of the lattice side (T in GeV).")
      .def(
          "lattice_derivatives",
          [](const LatticeEoS& eos, py::object T, py::object muB, py::object muS, py::object muQ) {
            return derivative_dict(T, muB, muS, muQ,
                                   [&](double t, const double(&mu)[3]) { return eos.lattice_derivatives(t, mu); });
          },
          py::arg("T"), py::arg("muB") = 0.0, py::arg("muS") = 0.0, py::arg("muQ") = 0.0, "The Taylor side alone.")
      .def(
          "hrg_derivatives",
          [](const LatticeEoS& eos, py::object T, py::object muB, py::object muS, py::object muQ) {
            return derivative_dict(T, muB, muS, muQ,
                                   [&](double t, const double(&mu)[3]) { return eos.hrg_derivatives(t, mu); });
          },
          py::arg("T"), py::arg("muB") = 0.0, py::arg("muS") = 0.0, py::arg("muQ") = 0.0, "The HRG side alone.");
  bind_common<LatticeEoS>(lat);

  auto lad = py::class_<EoSLadder>(m, "EoSLadder",
                                   "lattice -> tanh_conformal -> conformal -> conformal_diagonal, matched at (T_match, "
                                   "mu_over_T_match); 'rung' in the results says which served each point.");
  lad.def(py::init([](const LatticeEoS& lattice, double T_match, double mu_over_T_match, double Tc, double Ts) {
            relsph::LadderMatching mm;
            mm.T_match = T_match / hbarc;
            mm.mu_over_T_match = mu_over_T_match;
            mm.Tc = Tc / hbarc;
            mm.Ts = Ts / hbarc;
            return EoSLadder(lattice, mm);
          }),
          py::arg("lattice"), py::arg("T_match") = 0.200, py::arg("mu_over_T_match") = -1.0, py::arg("Tc") = 0.220,
          py::arg("Ts") = 0.120, "T_match, Tc, Ts in GeV; mu_over_T_match <= 0: the lattice's mu_over_T_max.")
      .def_property_readonly("lattice", &EoSLadder::lattice)
      .def_property_readonly("tanh_conformal", &EoSLadder::tanh_conformal)
      .def_property_readonly("conformal", &EoSLadder::conformal)
      .def_property_readonly("conformal_diagonal", &EoSLadder::conformal_diagonal)
      .def_property_readonly("T_match", [](const EoSLadder& e) { return e.matching().T_match * hbarc; })
      .def_property_readonly_static("rung_names", [](py::object) {
        return std::vector<std::string>{"lattice", "tanh_conformal", "conformal", "conformal_diagonal"};
      });
  bind_common<EoSLadder>(lad);
}
