/// The factory: validates the settings (one-line errors naming the key) and builds the
/// Simulation<D, Coords, Viscous, Charged> they ask for from the table of built combinations
/// (instance.hpp; the instantiations are in instantiate_*.cpp).
#include "relsph/parallel.hpp"

#include <cmath>
#include <optional>
#include <string>

#include "instance.hpp"
#include "relsph/error.hpp"
#include "relsph/freezeout.hpp"
#include "relsph/integrator.hpp"
#include "relsph/simulation.hpp"
#include "relsph/units.hpp"

namespace relsph {
namespace {

struct Combination {
  int dimension;
  bool milne, viscous, charged;
  bool operator==(const Combination& o) const {
    return dimension == o.dimension && milne == o.milne && viscous == o.viscous && charged == o.charged;
  }
};

using Maker = std::unique_ptr<SimulationBase> (*)(const Settings&, const EquationOfState&,
                                                  const std::optional<ChargedEquationOfState>&,
                                                  const TransportSettings&);
struct BuiltCombination {
  Combination combination;
  Maker make;
};

using detail::make_instance;
// The combinations the inputs, tests and docs use (docs/architecture.md). Adding one: a line
// here and its explicit instantiation in an instantiate_*.cpp file.
constexpr BuiltCombination kBuilt[] = {
    {{1, true, false, false}, &make_instance<1, Milne, false, false>},
    {{2, true, false, false}, &make_instance<2, Milne, false, false>},
    {{3, true, false, false}, &make_instance<3, Milne, false, false>},
    {{1, false, false, false}, &make_instance<1, Cartesian, false, false>},
    {{2, false, false, false}, &make_instance<2, Cartesian, false, false>},
    {{3, false, false, false}, &make_instance<3, Cartesian, false, false>},
    {{1, true, false, true}, &make_instance<1, Milne, false, true>},
    {{2, true, false, true}, &make_instance<2, Milne, false, true>},
    {{3, true, false, true}, &make_instance<3, Milne, false, true>},
    {{1, false, false, true}, &make_instance<1, Cartesian, false, true>},
    {{2, false, false, true}, &make_instance<2, Cartesian, false, true>},
    {{1, true, true, false}, &make_instance<1, Milne, true, false>},
    {{2, true, true, false}, &make_instance<2, Milne, true, false>},
    {{3, true, true, false}, &make_instance<3, Milne, true, false>},
    {{1, false, true, false}, &make_instance<1, Cartesian, true, false>},
    {{2, false, true, false}, &make_instance<2, Cartesian, true, false>},
    {{3, false, true, false}, &make_instance<3, Cartesian, true, false>},
    {{1, true, true, true}, &make_instance<1, Milne, true, true>},
    {{2, true, true, true}, &make_instance<2, Milne, true, true>},
    {{3, true, true, true}, &make_instance<3, Milne, true, true>},
};

std::string describe(const Combination& c) {
  return "(" + std::to_string(c.dimension) + "+1)D " + (c.milne ? "milne" : "cartesian") +
         (c.viscous ? " viscous" : " ideal") + (c.charged ? " with charges" : " without charges");
}

std::string built_list() {
  std::string out;
  for (const BuiltCombination& c : kBuilt) out += (out.empty() ? "" : ", ") + describe(c.combination);
  return out;
}

void check_positive(const char* key, double value) {
  if (!(value > 0.0) || !std::isfinite(value))
    throw Error(std::string(key) + " must be > 0, got " + format_number(value));
}
void check_nonnegative(const char* key, double value) {
  if (!(value >= 0.0) || !std::isfinite(value))
    throw Error(std::string(key) + " must be >= 0, got " + format_number(value));
}

}  // namespace

TransportSettings make_transport(const Settings& s) {
  TransportSettings t;
  if (s.hydro.shear.on()) {
    check_nonnegative("hydro.shear.eta_over_s", s.hydro.shear.eta_over_s);
    check_positive("hydro.shear.tau_pi_coefficient", s.hydro.shear.tau_pi_coefficient);
    if (s.hydro.shear.model == "constant") t.shear.kind = ShearViscosityModel::Kind::Constant;
    else if (s.hydro.shear.model == "piecewise") t.shear.kind = ShearViscosityModel::Kind::Piecewise;
    else throw Error("hydro.shear.model must be off, constant or piecewise, got '" + s.hydro.shear.model + "'");
    t.shear.value = s.hydro.shear.eta_over_s;
    t.shear.T_kink = units::gev_to_inverse_fm(s.hydro.shear.T_kink);
    t.shear.slope_low = s.hydro.shear.slope_low * units::hbarc;  // 1/GeV -> fm
    t.shear.slope_high = s.hydro.shear.slope_high * units::hbarc;
  }
  if (s.hydro.shear.eta_definition != "entropy" && s.hydro.shear.eta_definition != "enthalpy")
    throw Error("hydro.shear.eta_definition must be entropy or enthalpy, got '" + s.hydro.shear.eta_definition + "'");
  t.eta_from_enthalpy = s.hydro.shear.eta_definition == "enthalpy";
  t.tau_pi_coefficient = s.hydro.shear.tau_pi_coefficient;
  t.delta_pipi_ratio = s.hydro.shear.coefficients.delta_pipi;
  t.tau_pipi_ratio = s.hydro.shear.coefficients.tau_pipi;
  t.lambda_piPi_ratio = s.hydro.shear.coefficients.lambda_piPi;
  t.phi6_ratio = s.hydro.shear.coefficients.phi6;
  t.phi7_ratio = s.hydro.shear.coefficients.phi7;
  t.vorticity = s.hydro.shear.coefficients.vorticity;
  if (s.hydro.bulk.on()) {
    check_nonnegative("hydro.bulk.zeta_over_s", s.hydro.bulk.zeta_over_s);
    if (s.hydro.bulk.model == "constant") t.bulk.kind = BulkViscosityModel::Kind::Constant;
    else if (s.hydro.bulk.model == "cs2_dependent") t.bulk.kind = BulkViscosityModel::Kind::SoundSpeed;
    else if (s.hydro.bulk.model == "peaked") t.bulk.kind = BulkViscosityModel::Kind::Peaked;
    else throw Error("hydro.bulk.model must be off, constant, cs2_dependent or peaked, got '" + s.hydro.bulk.model + "'");
    t.bulk.value = s.hydro.bulk.zeta_over_s;
    t.bulk.power = s.hydro.bulk.power;
    t.bulk.T_peak = units::gev_to_inverse_fm(s.hydro.bulk.T_peak);
    check_positive("hydro.bulk.width", s.hydro.bulk.width);
    t.bulk.width = units::gev_to_inverse_fm(s.hydro.bulk.width);
    if (!(std::abs(s.hydro.bulk.skew) < 1.0)) throw Error("hydro.bulk.skew must lie in (-1, 1), got " + format_number(s.hydro.bulk.skew));
    t.bulk.skew = s.hydro.bulk.skew;
    check_positive("hydro.bulk.tau_Pi_coefficient", s.hydro.bulk.tau_Pi_coefficient);
  }
  t.tau_Pi_coefficient = s.hydro.bulk.tau_Pi_coefficient;
  check_nonnegative("hydro.bulk.tau_Pi_min", s.hydro.bulk.tau_Pi_min);
  t.tau_Pi_min = s.hydro.bulk.tau_Pi_min;
  t.delta_PiPi_ratio = s.hydro.bulk.coefficients.delta_PiPi;
  t.lambda_Pipi_ratio = s.hydro.bulk.coefficients.lambda_Pipi;
  t.phi1_ratio = s.hydro.bulk.coefficients.phi1;
  t.phi3_ratio = s.hydro.bulk.coefficients.phi3;
  return t;
}

namespace {

void check_charges(const Settings& s) {
  for (std::size_t i = 0; i < s.hydro.charges.size(); ++i) {
    const std::string& c = s.hydro.charges[i];
    if (c != "B" && c != "S" && c != "Q")
      throw Error("hydro.charges[" + std::to_string(i) + "] must be B, S or Q, got '" + c + "'");
    for (std::size_t j = 0; j < i; ++j)
      if (s.hydro.charges[j] == c) throw Error("hydro.charges lists " + c + " twice");
  }
}

void check_common(const Settings& s);

std::unique_ptr<SimulationBase> build(const Settings& s, const EquationOfState& eos,
                                      const std::optional<ChargedEquationOfState>& ceos) {
  check_charges(s);
  if (s.charged() && !ceos)
    throw Error("hydro.charges needs an EoS with charges; eos.type " + s.eos.type + " has none");
  if (s.hydro.diffusion.on()) {
    if (!s.charged()) throw Error("hydro.diffusion needs conserved charges (hydro.charges)");
    if (s.hydro.diffusion.kappa_over_T2.size() != 9)
      throw Error("hydro.diffusion.kappa_over_T2 must have 9 values (3 x 3), got " + std::to_string(s.hydro.diffusion.kappa_over_T2.size()));
    for (double k : s.hydro.diffusion.kappa_over_T2)
      if (!std::isfinite(k)) throw Error("hydro.diffusion.kappa_over_T2 must be finite");
    check_positive("hydro.diffusion.tau_coefficient", s.hydro.diffusion.tau_coefficient);
  }
  if (s.dimension < 1 || s.dimension > 3) throw Error("dimension must be 1, 2 or 3, got " + std::to_string(s.dimension));
  const TransportSettings transport = make_transport(s);
  const Combination wanted{s.dimension, s.coordinates == "milne", s.viscous(), s.charged()};
  for (const BuiltCombination& c : kBuilt)
    if (c.combination == wanted) return c.make(s, eos, ceos, transport);
  throw Error(describe(wanted) + " is not built into this engine; built: " + built_list());
}

}  // namespace

std::unique_ptr<SimulationBase> make_simulation(const Settings& s, const ChargedEquationOfState& eos) {
  check_common(s);
  return build(s, ConformalEoS{}, std::optional<ChargedEquationOfState>(eos));
}

std::unique_ptr<SimulationBase> make_simulation(const Settings& s) {
  check_common(s);
  EquationOfState eos;
  if (s.eos.type == "conformal") {
    check_positive("eos.c", s.eos.c);
    eos = ConformalEoS{s.eos.c};
  } else if (s.eos.type == "constant_cs2") {
    check_positive("eos.c", s.eos.c);
    check_positive("eos.T_ref", s.eos.T_ref);
    if (!(s.eos.cs2 > 0.0 && s.eos.cs2 <= 1.0 / 3.0 + 1e-15))
      throw Error("eos.cs2 must lie in (0, 1/3], got " + format_number(s.eos.cs2));
    eos = ConstantSoundSpeedEoS{s.eos.cs2, s.eos.c, units::gev_to_inverse_fm(s.eos.T_ref)};
  } else {
    throw Error("eos.type must be 'conformal' or 'constant_cs2', got '" + s.eos.type + "'");
  }
  return build(s, eos, std::nullopt);
}

namespace {
void check_common(const Settings& s) {
  check_positive("sph.h", s.sph.h);
  check_positive("sph.h_eta", s.sph.h_eta);
  check_positive("time.cfl", s.time.cfl);
  check_positive("time.dt_max", s.time.dt_max);
  check_positive("time.relaxation_factor", s.time.relaxation_factor);
  if (!(s.sph.skin >= 0.0)) throw Error("sph.skin must be >= 0, got " + format_number(s.sph.skin));
  check_positive("sph.shock_capturing.alpha", s.sph.shock_capturing.alpha);
  check_nonnegative("sph.shock_capturing.beta", s.sph.shock_capturing.beta);
  check_nonnegative("sph.shock_capturing.switch_threshold", s.sph.shock_capturing.switch_threshold);
  check_nonnegative("sph.shock_capturing.conductivity", s.sph.shock_capturing.conductivity);
  if (s.sph.adaptive_h.enabled) {
    const AdaptiveHSettings& ah = s.sph.adaptive_h;
    if (!(ah.h_min > 0.0 && ah.h_min <= 1.0))
      throw Error("sph.adaptive_h.h_min must be in (0, 1], got " + format_number(ah.h_min));
    if (!(ah.h_max >= 1.0 && std::isfinite(ah.h_max)))
      throw Error("sph.adaptive_h.h_max must be finite and >= 1, got " + format_number(ah.h_max));
    if (!(ah.growth_start >= 1.0 && std::isfinite(ah.growth_start)))
      throw Error("sph.adaptive_h.growth_start must be finite and >= 1, got " + format_number(ah.growth_start));
  }
  if (!(s.time.dt >= 0.0) || !std::isfinite(s.time.dt)) throw Error("time.dt must be >= 0 (0 = adaptive), got " + format_number(s.time.dt));
  if (s.coordinates == "milne") check_positive("initial_conditions.tau0", s.tau0);
  else if (!std::isfinite(s.tau0)) throw Error("initial_conditions.tau0 must be finite");
  check_nonnegative("hydro.regulator.max_inverse_reynolds", s.hydro.regulator.max_inverse_reynolds);
  FreezeoutCriterion::parse(s.freezeout.criterion, s.freezeout.value);
  if (s.freezeout.isolation != "live" && s.freezeout.isolation != "all")
    throw Error("freezeout.isolation must be live or all, got '" + s.freezeout.isolation + "'");
  check_nonnegative("hydro.regulator.max_bulk_inverse_reynolds", s.hydro.regulator.max_bulk_inverse_reynolds);
  if (!(s.hydro.navier_stokes_bound >= 0.0 && s.hydro.navier_stokes_bound <= 1.0))
    throw Error("hydro.navier_stokes_bound must be in [0, 1] (0 = unbounded), got " +
                format_number(s.hydro.navier_stokes_bound));
  parse_rk_method(s.time.integrator);
  if (s.threads < 0) throw Error("threads must be >= 0, got " + std::to_string(s.threads));
  if (s.threads > 0) omp_set_num_threads(s.threads);
  if (s.coordinates != "milne" && s.coordinates != "cartesian")
    throw Error("coordinates must be 'milne' or 'cartesian', got '" + s.coordinates + "'");
}
}  // namespace

}  // namespace relsph
