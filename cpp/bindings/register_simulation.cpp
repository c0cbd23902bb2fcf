// Settings and Simulation: the event API (docs/engine_api.md is generated from these docstrings).
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <memory>
#include <optional>

#include "relsph/error.hpp"
#include "relsph/simulation.hpp"
#include "relsph/units.hpp"

namespace py = pybind11;
using Array = py::array_t<double, py::array::c_style | py::array::forcecast>;

namespace {

struct PySimulation {
  std::unique_ptr<relsph::SimulationBase> impl;
};

Array check_matrix(const Array& a, const char* name, py::ssize_t rows, int cols) {
  const bool ok = (cols == 1 && a.ndim() == 1 && a.shape(0) == rows) ||
                  (a.ndim() == 2 && a.shape(0) == rows && a.shape(1) == cols) ||
                  (cols == 1 && a.ndim() == 2 && a.shape(0) == rows && a.shape(1) == 1);
  if (!ok)
    throw relsph::Error(std::string("initialise: ") + name + " must have shape (" + std::to_string(rows) +
                        (cols == 1 ? "" : ", " + std::to_string(cols)) + ")");
  return a;
}

py::dict fields_to_dict(const std::vector<relsph::NamedField>& fields) {
  py::dict out;
  for (const auto& f : fields) {
    const auto n = static_cast<py::ssize_t>(f.columns > 0 ? f.data.size() / f.columns : 0);
    py::array_t<double> a = (f.columns == 1 && !f.per_axis) ? py::array_t<double>(n)
                                                            : py::array_t<double>({n, static_cast<py::ssize_t>(f.columns)});
    std::copy(f.data.begin(), f.data.end(), a.mutable_data());
    out[py::str(f.name)] = a;
  }
  return out;
}

template <class T>
T get(const py::dict& d, const char* key, T fallback) {
  return d.contains(key) ? d[key].cast<T>() : fallback;
}

template <std::size_t N>
void get_array(const py::dict& d, const char* key, double (&out)[N]) {
  if (!d.contains(key)) return;
  const auto v = d[key].cast<std::vector<double>>();
  if (v.size() != N)
    throw relsph::Error(std::string("sources: '") + key + "' must have " + std::to_string(N) + " values, got " +
                        std::to_string(v.size()));
  for (std::size_t i = 0; i < N; ++i) out[i] = v[i];
}

/// A JetSource from a dict of its fields (config units; keys as in sources.hpp).
relsph::JetSource jet_from_dict(const py::dict& d) {
  relsph::JetSource j;
  j.key = get<std::string>(d, "key", j.key);
  j.tau_form = get<double>(d, "tau_form", j.tau_form);
  get_array(d, "origin", j.origin);
  get_array(d, "direction", j.direction);
  j.energy = get<double>(d, "energy", j.energy);
  j.dEdl0 = get<double>(d, "dEdl0", j.dEdl0);
  j.s0 = get<double>(d, "s0", j.s0);
  j.h_jet = get<double>(d, "h_jet", j.h_jet);
  j.T_cut = get<double>(d, "T_cut", j.T_cut);
  j.slab_width = get<double>(d, "slab_width", j.slab_width);
  j.flow_factor = get<bool>(d, "flow_factor", j.flow_factor);
  if (d.contains("deposition")) j.deposition = relsph::parse_deposition(d["deposition"].cast<std::string>(), j.key + ".deposition");
  if (d.contains("medium_entropy"))
    j.medium = relsph::parse_medium_entropy(d["medium_entropy"].cast<std::string>(), j.key);
  return j;
}

relsph::FileDeposit deposit_from_dict(const py::dict& d) {
  relsph::FileDeposit f;
  f.key = get<std::string>(d, "key", f.key);
  f.tau = get<double>(d, "tau", f.tau);
  get_array(d, "position", f.position);
  f.dE = get<double>(d, "dE", f.dE);
  get_array(d, "dp", f.dp);
  get_array(d, "dn", f.dn);
  f.duration = get<double>(d, "duration", f.duration);
  f.h = get<double>(d, "h", f.h);
  f.slab_width = get<double>(d, "slab_width", f.slab_width);
  return f;
}

py::dict deposit_to_dict(const relsph::FileDeposit& f) {
  py::dict d;
  d["key"] = f.key;
  d["tau"] = f.tau;
  d["position"] = std::vector<double>(f.position, f.position + 3);
  d["dE"] = f.dE;
  d["dp"] = std::vector<double>(f.dp, f.dp + 3);
  d["dn"] = std::vector<double>(f.dn, f.dn + 3);
  d["duration"] = f.duration;
  d["h"] = f.h;
  d["slab_width"] = f.slab_width;
  return d;
}

}  // namespace

void register_simulation(py::module_& m) {
  m.def(
      "read_deposit_file",
      [](const std::string& path, int dimension, const std::string& coordinates, const std::vector<std::string>& charges,
         double duration, double h, double slab_width, const std::string& key) {
        relsph::SourceGeometry g;
        g.dimension = dimension;
        g.milne = coordinates == "milne";
        for (const auto& c : charges)
          for (int X = 0; X < 3; ++X)
            if (c == std::string(1, "BSQ"[X])) g.charge_evolved[X] = true;
        py::list out;
        for (const auto& f : relsph::read_deposit_file(path, g, duration, h, slab_width, key)) out.append(deposit_to_dict(f));
        return out;
      },
      py::arg("path"), py::arg("dimension"), py::arg("coordinates"), py::arg("charges"), py::arg("duration"), py::arg("h"),
      py::arg("slab_width"), py::arg("key"),
      "Deposits of a source file (docs/sources.md): a list of dicts for Simulation.set_sources.");
  m.def("sample_transverse_angles", &relsph::sample_transverse_angles, py::arg("seed"), py::arg("count"),
        "Uniform angles in [0, 2 pi) from std::mt19937_64(seed), platform independent.");
  // Settings: nested like the YAML sections. The meaning, unit and configuration key of every
  // field are in python/relsph/schema.py (docs/engine_api.md's settings table is generated from it).
  using namespace relsph;
  py::class_<ShockCapturingSettings>(m, "ShockCapturingSettings", "Engine settings of sph.shock_capturing.")
      .def(py::init<>())
      .def_readwrite("enabled", &ShockCapturingSettings::enabled)
      .def_readwrite("alpha", &ShockCapturingSettings::alpha)
      .def_readwrite("beta", &ShockCapturingSettings::beta)
      .def_readwrite("switch_threshold", &ShockCapturingSettings::switch_threshold)
      .def_readwrite("conductivity", &ShockCapturingSettings::conductivity);
  py::class_<AdaptiveHSettings>(m, "AdaptiveHSettings", "Engine settings of sph.adaptive_h.")
      .def(py::init<>())
      .def_readwrite("enabled", &AdaptiveHSettings::enabled)
      .def_readwrite("h_min", &AdaptiveHSettings::h_min)
      .def_readwrite("h_max", &AdaptiveHSettings::h_max)
      .def_readwrite("growth_start", &AdaptiveHSettings::growth_start);
  py::class_<SPHSettings>(m, "SPHSettings", "Engine settings of the sph section.")
      .def(py::init<>())
      .def_readwrite("h", &SPHSettings::h)
      .def_readwrite("h_eta", &SPHSettings::h_eta)
      .def_readwrite("skin", &SPHSettings::skin)
      .def_readwrite("gradient_correction", &SPHSettings::gradient_correction)
      .def_readwrite("gradient_deconvolution", &SPHSettings::gradient_deconvolution)
      .def_readwrite("sort_particles", &SPHSettings::sort_particles)
      .def_readwrite("shock_capturing", &SPHSettings::shock_capturing)
      .def_readwrite("adaptive_h", &SPHSettings::adaptive_h);
  py::class_<TimeSettings>(m, "TimeSettings", "Engine settings of the time section.")
      .def(py::init<>())
      .def_readwrite("dt", &TimeSettings::dt)
      .def_readwrite("cfl", &TimeSettings::cfl)
      .def_readwrite("dt_max", &TimeSettings::dt_max)
      .def_readwrite("integrator", &TimeSettings::integrator)
      .def_readwrite("relaxation_factor", &TimeSettings::relaxation_factor)
      .def_readwrite("deformation_factor", &TimeSettings::deformation_factor);
  py::class_<EoSSettings>(m, "EoSSettings", "Engine settings of the eos section (closed-form uncharged families).")
      .def(py::init<>())
      .def_readwrite("type", &EoSSettings::type)
      .def_readwrite("c", &EoSSettings::c)
      .def_readwrite("cs2", &EoSSettings::cs2)
      .def_readwrite("T_ref", &EoSSettings::T_ref);
  py::class_<ShearCoefficientSettings>(m, "ShearCoefficientSettings", "Engine settings of hydro.shear.coefficients.")
      .def(py::init<>())
      .def_readwrite("delta_pipi", &ShearCoefficientSettings::delta_pipi)
      .def_readwrite("tau_pipi", &ShearCoefficientSettings::tau_pipi)
      .def_readwrite("lambda_piPi", &ShearCoefficientSettings::lambda_piPi)
      .def_readwrite("phi6", &ShearCoefficientSettings::phi6)
      .def_readwrite("phi7", &ShearCoefficientSettings::phi7)
      .def_readwrite("vorticity", &ShearCoefficientSettings::vorticity);
  py::class_<ShearSettings>(m, "ShearSettings", "Engine settings of hydro.shear.")
      .def(py::init<>())
      .def_readwrite("model", &ShearSettings::model)
      .def_readwrite("eta_over_s", &ShearSettings::eta_over_s)
      .def_readwrite("T_kink", &ShearSettings::T_kink)
      .def_readwrite("slope_low", &ShearSettings::slope_low)
      .def_readwrite("slope_high", &ShearSettings::slope_high)
      .def_readwrite("eta_definition", &ShearSettings::eta_definition)
      .def_readwrite("tau_pi_coefficient", &ShearSettings::tau_pi_coefficient)
      .def_readwrite("coefficients", &ShearSettings::coefficients);
  py::class_<BulkCoefficientSettings>(m, "BulkCoefficientSettings", "Engine settings of hydro.bulk.coefficients.")
      .def(py::init<>())
      .def_readwrite("delta_PiPi", &BulkCoefficientSettings::delta_PiPi)
      .def_readwrite("lambda_Pipi", &BulkCoefficientSettings::lambda_Pipi)
      .def_readwrite("phi1", &BulkCoefficientSettings::phi1)
      .def_readwrite("phi3", &BulkCoefficientSettings::phi3);
  py::class_<BulkSettings>(m, "BulkSettings", "Engine settings of hydro.bulk.")
      .def(py::init<>())
      .def_readwrite("model", &BulkSettings::model)
      .def_readwrite("zeta_over_s", &BulkSettings::zeta_over_s)
      .def_readwrite("power", &BulkSettings::power)
      .def_readwrite("T_peak", &BulkSettings::T_peak)
      .def_readwrite("width", &BulkSettings::width)
      .def_readwrite("skew", &BulkSettings::skew)
      .def_readwrite("tau_Pi_coefficient", &BulkSettings::tau_Pi_coefficient)
      .def_readwrite("tau_Pi_min", &BulkSettings::tau_Pi_min)
      .def_readwrite("coefficients", &BulkSettings::coefficients);
  py::class_<DiffusionSettings>(m, "DiffusionSettings", "Engine settings of hydro.diffusion.")
      .def(py::init<>())
      .def_readwrite("model", &DiffusionSettings::model)
      .def_readwrite("kappa_over_T2", &DiffusionSettings::kappa_over_T2)
      .def_readwrite("kinetic_coefficient", &DiffusionSettings::kinetic_coefficient)
      .def_readwrite("tau_coefficient", &DiffusionSettings::tau_coefficient);
  py::class_<RegulatorSettings>(m, "RegulatorSettings", "Engine settings of hydro.regulator.")
      .def(py::init<>())
      .def_readwrite("max_inverse_reynolds", &RegulatorSettings::max_inverse_reynolds)
      .def_readwrite("max_bulk_inverse_reynolds", &RegulatorSettings::max_bulk_inverse_reynolds);
  py::class_<HydroSettings>(m, "HydroSettings", "Engine settings of the hydro section.")
      .def(py::init<>())
      .def_readwrite("charges", &HydroSettings::charges)
      .def_readwrite("diffusion", &HydroSettings::diffusion)
      .def_readwrite("shear", &HydroSettings::shear)
      .def_readwrite("bulk", &HydroSettings::bulk)
      .def_readwrite("regulator", &HydroSettings::regulator)
      .def_readwrite("navier_stokes_bound", &HydroSettings::navier_stokes_bound)
      .def_readwrite("max_knudsen", &HydroSettings::max_knudsen);
  py::class_<FreezeoutSettings>(m, "FreezeoutSettings", "Engine settings of the freezeout section.")
      .def(py::init<>())
      .def_readwrite("criterion", &FreezeoutSettings::criterion)
      .def_readwrite("value", &FreezeoutSettings::value)
      .def_readwrite("skip_dead", &FreezeoutSettings::skip_dead)
      .def_readwrite("stop_when_frozen", &FreezeoutSettings::stop_when_frozen)
      .def_readwrite("isolation", &FreezeoutSettings::isolation);
  py::class_<Settings>(m, "Settings",
                       "Engine settings, nested like the configuration's sections (fm, fm/c, GeV); the table of fields, "
                       "units and configuration keys is python/relsph/schema.py.")
      .def(py::init<>())
      .def_readwrite("dimension", &Settings::dimension)
      .def_readwrite("coordinates", &Settings::coordinates)
      .def_readwrite("threads", &Settings::threads)
      .def_readwrite("tau0", &Settings::tau0)
      .def_readwrite("sph", &Settings::sph)
      .def_readwrite("time", &Settings::time)
      .def_readwrite("eos", &Settings::eos)
      .def_readwrite("hydro", &Settings::hydro)
      .def_readwrite("freezeout", &Settings::freezeout);

  m.def(
      "eta_over_s",
      [](const Settings& s, py::array_t<double> T) {
        const relsph::TransportSettings t = relsph::make_transport(s);
        return py::vectorize([t](double T_gev) { return t.shear.eta_over_s(relsph::units::gev_to_inverse_fm(T_gev)); })(T);
      },
      py::arg("settings"), py::arg("T"),
      "(eta/s)(T) of the settings' shear model at temperatures T [GeV] (0 with shear off).");
  m.def(
      "zeta_over_s",
      [](const Settings& s, py::array_t<double> T, py::array_t<double> cs2) {
        const relsph::TransportSettings t = relsph::make_transport(s);
        return py::vectorize([t](double T_gev, double c) {
          return t.bulk.zeta_over_s(relsph::units::gev_to_inverse_fm(T_gev), c);
        })(T, cs2);
      },
      py::arg("settings"), py::arg("T"), py::arg("cs2"),
      "(zeta/s)(T, c_s^2) of the settings' bulk model at temperatures T [GeV] and sound speeds squared "
      "cs2 (0 with bulk off).");
  py::class_<PySimulation>(m, "Simulation", "One event of the SPH engine.")
      .def(py::init([](const Settings& s, const std::optional<relsph::ChargedEquationOfState>& eos) {
             return PySimulation{eos ? relsph::make_simulation(s, *eos) : relsph::make_simulation(s)};
           }),
           py::arg("settings"), py::arg("eos") = py::none(),
           "eos: a charged EoS object (ChargedConformalEoS, ConformalDiagonalEoS, TanhConformalEoS, LatticeEoS, "
           "EoSLadder); None: the closed-form uncharged EoS named by settings.eos.type.")
      .def(
          "initialise",
          [](PySimulation& self, const Array& position, const Array& u, const Array& cell_volume,
             const std::string& field, const Array& values, const std::optional<Array>& shear_stress,
             const std::optional<Array>& bulk_pressure, bool navier_stokes, const std::string& charge_field,
             const std::optional<Array>& charges) {
            const int D = self.impl->dimension();
            if (position.ndim() < 1) throw relsph::Error("initialise: position must be an (N, D) array");
            const py::ssize_t n = position.shape(0);
            check_matrix(position, "position", n, D);
            check_matrix(u, "u", n, D);
            check_matrix(cell_volume, "cell_volume", n, 1);
            check_matrix(values, "values", n, 1);
            if (shear_stress) check_matrix(*shear_stress, "shear_stress", n, 10);
            if (bulk_pressure) check_matrix(*bulk_pressure, "bulk_pressure", n, 1);
            if (charges) check_matrix(*charges, charge_field.c_str(), n, 3);
            self.impl->initialise(n, position.data(), u.data(), cell_volume.data(), field, values.data(),
                                  shear_stress ? shear_stress->data() : nullptr,
                                  bulk_pressure ? bulk_pressure->data() : nullptr, navier_stokes, charge_field,
                                  charges ? charges->data() : nullptr);
          },
          py::arg("position"), py::arg("u"), py::arg("cell_volume"), py::arg("field"), py::arg("values"),
          py::arg("shear_stress") = py::none(), py::arg("bulk_pressure") = py::none(),
          py::arg("navier_stokes") = false, py::arg("charge_field") = "chemical_potential",
          py::arg("charges") = py::none(),
          "Set the initial state. position, u: (N, D); cell_volume, values: (N,); field: temperature [GeV], "
          "energy_density [GeV/fm^3] or entropy_density [1/fm^3]. Viscous runs: shear_stress (N, 10) and "
          "bulk_pressure (N,) in GeV/fm^3 (output layout), or navier_stokes=True for pi = 2 eta sigma, "
          "Pi = -zeta theta. Charges: charges (N, 3), columns B, S, Q, holding charge_field chemical_potential [GeV] "
          "(with field temperature) or charge_density [1/fm^3, rest frame] (with energy_density or entropy_density).")
      .def(
          "set_sources",
          [](PySimulation& self, const py::list& jets, const py::list& deposits) {
            std::vector<relsph::JetSource> js;
            std::vector<relsph::FileDeposit> ds;
            for (const auto& j : jets) js.push_back(jet_from_dict(j.cast<py::dict>()));
            for (const auto& d : deposits) ds.push_back(deposit_from_dict(d.cast<py::dict>()));
            self.impl->set_sources(js, ds);
          },
          py::arg("jets"), py::arg("deposits") = py::list(),
          "Source terms before initialise(): jets (dicts: key, tau_form [fm/c], origin (3), direction (2), energy "
          "[GeV], dEdl0 [GeV/fm], s0 [1/fm^3], h_jet [fm], T_cut [GeV], slab_width, deposition "
          "jet_velocity|fluid_velocity, flow_factor, medium_entropy local|undisturbed) and deposits (dicts: key, tau, position (3), dE [GeV], dp (3) [GeV], dn (3), "
          "duration [fm/c], h [fm], slab_width). Empty lists: no source work at all.")
      .def(
          "source_history",
          [](const PySimulation& self) {
            const auto h = self.impl->source_history();
            const auto m = static_cast<py::ssize_t>(h.size());
            py::array_t<double> tau(m), energy(m), s(m), T(m), rate(m), active(m), jet(m);
            py::array_t<double> pos({m, static_cast<py::ssize_t>(3)}), dmom({m, static_cast<py::ssize_t>(3)});
            py::array_t<double> denergy(m);
            const double hb = relsph::units::hbarc;
            for (py::ssize_t i = 0; i < m; ++i) {
              const auto& r = h[static_cast<std::size_t>(i)];
              jet.mutable_at(i) = r.jet;
              tau.mutable_at(i) = r.tau;
              for (int k = 0; k < 3; ++k) pos.mutable_at(i, k) = r.position[k];
              energy.mutable_at(i) = r.energy * hb;
              s.mutable_at(i) = r.entropy_density;
              T.mutable_at(i) = r.temperature * hb;
              rate.mutable_at(i) = r.rate * hb;
              active.mutable_at(i) = r.active ? 1.0 : 0.0;
              denergy.mutable_at(i) = r.deposited_energy * hb;
              for (int k = 0; k < 3; ++k) dmom.mutable_at(i, k) = r.deposited_momentum[k] * hb;
            }
            py::dict d;
            d["jet"] = jet;
            d["tau"] = tau;
            d["position"] = pos;
            d["energy"] = energy;
            d["entropy_density"] = s;
            d["temperature"] = T;
            d["energy_loss_rate"] = rate;
            d["active"] = active;
            d["deposited_energy"] = denergy;
            d["deposited_momentum"] = dmom;
            return d;
          },
          "Jet records (one per jet at the start of every step): jet index, tau [fm/c], position (x, y [fm], eta "
          "or z), energy [GeV], entropy_density [1/fm^3] and temperature [GeV] at the jet, energy_loss_rate dE/dl "
          "[GeV/fm], active (0/1).")
      .def(
          "advance", [](PySimulation& self, double tau_target, long max_steps) { return self.impl->advance(tau_target, max_steps); },
          py::arg("tau_target"), py::arg("max_steps") = 1L << 40, py::call_guard<py::gil_scoped_release>(),
          "Step until tau == tau_target (exactly) or max_steps steps; returns the steps taken.")
      .def_property_readonly("tau", [](const PySimulation& s) { return s.impl->tau(); }, "Current time [fm/c].")
      .def_property_readonly("steps", [](const PySimulation& s) { return s.impl->steps(); }, "Time steps taken so far.")
      .def_property_readonly("n_particles", [](const PySimulation& s) { return s.impl->size(); }, "Number of particles.")
      .def_property_readonly("last_dt", [](const PySimulation& s) { return s.impl->last_dt(); }, "Length of the last step [fm/c].")
      .def_property_readonly("neighbour_rebuilds", [](const PySimulation& s) { return s.impl->neighbour_builds(); },
                             "Neighbour-list builds so far (the Verlet skin decides when).")
      .def_property_readonly("regulated", [](const PySimulation& s) { return s.impl->regulated(); },
                             "Regulator actions so far (particles whose pi or Pi was scaled back).")
      .def_property_readonly("knudsen_cuts", [](const PySimulation& s) { return s.impl->knudsen_cuts(); },
                             "Times a particle was made ideal fluid so far (hydro.max_knudsen: Knudsen number above it).")
      .def_property_readonly("threads", [](const PySimulation& s) { return s.impl->threads(); }, "OpenMP threads the loops use.")
      .def_property_readonly("dead", [](const PySimulation& s) { return s.impl->dead(); },
                             "Particles not evolved in the last step (frozen out, no live particle within reach).")
      .def_property_readonly("frozen", [](const PySimulation& s) { return s.impl->frozen(); },
                             "Particles frozen out so far (crossed, started below, or isolated above the threshold).")
      .def_property_readonly("revivals", [](const PySimulation& s) { return s.impl->revivals(); },
                             "Times so far a dead particle (skip_dead) came back to life.")
      .def_property_readonly("isolated", [](const PySimulation& s) { return s.impl->isolated(); },
                             "Particles frozen out above the threshold because isolated from the live fluid (the other "
                             "unfrozen particles weighed less in their kernel than they do).")
      .def_property_readonly("finished", [](const PySimulation& s) { return s.impl->finished(); },
                             "True once the run ended because every particle froze out (stop_when_frozen).")
      .def_property_readonly("dimension", [](const PySimulation& s) { return s.impl->dimension(); })
      .def_property_readonly("coordinates", [](const PySimulation& s) { return s.impl->coordinates(); })
      .def(
          "save_state", [](const PySimulation& self) { return PySimulation{self.impl->clone()}; },
          "A copy of the whole event state (a Simulation of its own, holding as much memory as this one): "
          "restore_state(copy) continues bit for bit from that point. The copy may also be advanced itself.")
      .def(
          "restore_state", [](PySimulation& self, const PySimulation& saved) { self.impl->restore(*saved.impl); },
          py::arg("saved"), "Back to the state of saved, a save_state() of this simulation (EngineError otherwise).")
      .def(
          "state_bytes", [](const PySimulation& self) { return py::bytes(self.impl->save_state()); },
          "The whole event state as bytes, for a checkpoint file (native: for this build and machine type).")
      .def(
          "load_state_bytes",
          [](PySimulation& self, const py::bytes& data) { self.impl->load_state(std::string(data)); },
          py::arg("data"),
          "Continue from state_bytes() of a run with the same settings, EoS and sources (call set_sources first, "
          "not initialise); bit for bit as that run would have continued. EngineError for another kind of run.")
      .def("step_limits",
           [](const PySimulation& self) {
             const relsph::StepLimits l = self.impl->step_limits();
             py::dict d;
             d["length"] = l.length;
             d["signal_speed"] = l.signal_speed;
             d["signal_particle"] = l.signal_particle;
             d["relaxation_time"] = l.relaxation_time;
             d["relaxation_particle"] = l.relaxation_particle;
             d["deformation_rate"] = l.deformation_rate;
             d["deformation_particle"] = l.deformation_particle;
             d["adaptive_dt"] = l.adaptive_dt;
             d["limiter"] = l.limiter;
             return d;
           },
           "What bounds the step now: length [fm] = min(h, tau h_eta); the fastest signal_speed [c], the "
           "shortest relaxation_time [fm/c] and the largest deformation_rate max(|theta|, sqrt(sigma:sigma), sqrt(f |du/dtau|/l)) "
           "[1/fm] with the particle (input index, -1: none) of each; adaptive_dt [fm/c] and its limiter "
           "(cfl, relaxation, deformation, dt_max).")
      .def("snapshot", [](PySimulation& self) { return fields_to_dict(self.impl->snapshot()); },
           "Copies of the per-particle output fields in output units (GeV, GeV/fm^3, 1/fm^3, fm).")
      .def("freezeout_surface", [](PySimulation& self) { return fields_to_dict(self.impl->freezeout_surface()); },
           "The freeze-out surface elements found so far (docs/formats.md, group freezeout); runs with charge "
           "diffusion add diffusion_current (N, 12): V_B, V_S, V_Q, tetrad components as u [1/fm^3].")
      .def("conservation",
           [](PySimulation& self) {
             const relsph::Conservation c = self.impl->conservation();
             py::dict d;
             d["tau"] = c.tau;
             d["energy"] = c.energy;
             d["longitudinal_work"] = c.longitudinal_work;
             d["regulator_energy"] = c.regulator_energy;
             d["revival_energy"] = c.revival_energy;
             py::array_t<double> mom(static_cast<py::ssize_t>(c.momentum.size()));
             std::copy(c.momentum.begin(), c.momentum.end(), mom.mutable_data());
             d["momentum"] = mom;
             d["entropy"] = c.entropy;
             py::array_t<double> q(3);
             std::copy(c.charges, c.charges + 3, q.mutable_data());
             d["charges"] = q;
             if (c.sources) {
               d["deposited_energy"] = c.deposited_energy;
               py::array_t<double> dp(static_cast<py::ssize_t>(c.deposited_momentum.size()));
               std::copy(c.deposited_momentum.begin(), c.deposited_momentum.end(), dp.mutable_data());
               d["deposited_momentum"] = dp;
               py::array_t<double> dn(3);
               std::copy(c.deposited_charges, c.deposited_charges + 3, dn.mutable_data());
               d["deposited_charges"] = dn;
               py::array_t<double> je(static_cast<py::ssize_t>(c.jet_energy.size()));
               std::copy(c.jet_energy.begin(), c.jet_energy.end(), je.mutable_data());
               d["jet_energy"] = je;
             }
             return d;
           },
           "Conserved totals (GeV; per unit eta in (2+1)D Milne).")
      .def("conservation_steps",
           [](const PySimulation& self) {
             const std::vector<relsph::Conservation> rows = self.impl->conservation_steps();
             const auto m = static_cast<py::ssize_t>(rows.size());
             const auto D = static_cast<py::ssize_t>(self.impl->dimension());
             py::dict d;
             if (m == 0) return d;
             const auto jets = static_cast<py::ssize_t>(rows[0].jet_energy.size());
             py::array_t<double> tau(m), energy(m), work(m), dep(m), reg(m), rev(m);
             py::array_t<double> mom({m, D}), dmom({m, D}), je({m, jets});
             for (py::ssize_t i = 0; i < m; ++i) {
               const auto& c = rows[static_cast<std::size_t>(i)];
               tau.mutable_at(i) = c.tau;
               energy.mutable_at(i) = c.energy;
               work.mutable_at(i) = c.longitudinal_work;
               dep.mutable_at(i) = c.deposited_energy;
               reg.mutable_at(i) = c.regulator_energy;
               rev.mutable_at(i) = c.revival_energy;
               for (py::ssize_t k = 0; k < D; ++k) {
                 mom.mutable_at(i, k) = c.momentum[static_cast<std::size_t>(k)];
                 dmom.mutable_at(i, k) = c.deposited_momentum[static_cast<std::size_t>(k)];
               }
               for (py::ssize_t j = 0; j < jets; ++j) je.mutable_at(i, j) = c.jet_energy[static_cast<std::size_t>(j)];
             }
             d["tau"] = tau;
             d["energy"] = energy;
             d["longitudinal_work"] = work;
             d["momentum"] = mom;
             d["deposited_energy"] = dep;
             d["deposited_momentum"] = dmom;
             d["regulator_energy"] = reg;
             d["revival_energy"] = rev;
             if (jets > 0) d["jet_energy"] = je;
             return d;
           },
           "Runs with sources: the totals at every step start and conservation() call, one row per time "
           "(columns as in conservation(), cumulative, GeV); an empty dict without sources.")
      .def("timings", [](const PySimulation& s) { return s.impl->timings(); },
           "Accumulated wall seconds per phase of the equations of motion: (name, seconds) pairs.")
      .def("memory", [](const PySimulation& s) { return s.impl->memory(); },
           "Bytes held by the engine per array: (\"group.array\", bytes) pairs (benchmarks/memory.py).")
      .def("particle_id",
           [](const PySimulation& s) {
             const std::vector<relsph::Index> id = s.impl->particle_id();
             py::array_t<std::int64_t> out(static_cast<py::ssize_t>(id.size()));
             std::copy(id.begin(), id.end(), out.mutable_data());
             return out;
           },
           "The input index of each particle in engine storage order (the order of Simulation.view); "
           "the identity unless sph.sort_particles is on. Snapshots are always in input order.")
      .def("memory_pairs", [](const PySimulation& s) { return s.impl->pairs(); },
           "Pairs stored in the half neighbour list.")
      .def("view_names", [](const PySimulation& s) { return s.impl->view_names(); }, "Names that view() accepts.")
      .def(
          "view",
          [](py::object self_obj, const std::string& name) {
            auto& self = self_obj.cast<PySimulation&>();
            const relsph::FieldView v = self.impl->view(name);
            const auto n = static_cast<py::ssize_t>(v.n);
            const auto item = static_cast<py::ssize_t>(sizeof(double));
            if (v.components == 1) return py::array_t<double>({n}, {item}, v.data, self_obj);
            return py::array_t<double>({n, static_cast<py::ssize_t>(v.components)},
                                       {item, item * static_cast<py::ssize_t>(v.stride)}, v.data, self_obj);
          },
          py::arg("name"),
          "Zero-copy (N,) or (N, D) view of an internal SoA field, in internal units (fm powers); valid "
          "while the simulation lives and is not re-initialised.");
}
