// External sources: see include/relsph/sources.hpp and docs/sources.md.
#include "relsph/sources.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <random>
#include <sstream>

#include "relsph/coordinates.hpp"
#include "relsph/kernel.hpp"
#include "relsph/units.hpp"

namespace relsph {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr Index kBlock = 1024;  // fixed reduction blocks: sums independent of the thread count

/// Shortest round-trip text of a number for messages ("-3", "0.1").
std::string num(double v) {
  char buf[40];
  for (int p = 1; p <= 17; ++p) {
    std::snprintf(buf, sizeof buf, "%.*g", p, v);
    if (std::strtod(buf, nullptr) == v) break;
  }
  return buf;
}

void require(bool ok, const std::string& key, const std::string& field, const std::string& condition,
             double value) {
  if (!ok) throw Error(key + "." + field + " must be " + condition + ", got " + num(value));
}

const char* eta_name(const SourceGeometry& g) { return g.milne ? "eta" : "z"; }

}  // namespace

Deposition parse_deposition(const std::string& name, const std::string& key) {
  if (name == "jet_velocity") return Deposition::JetVelocity;
  if (name == "fluid_velocity") return Deposition::FluidVelocity;
  throw Error(key + ".deposition must be jet_velocity or fluid_velocity, got '" + name + "'");
}

const char* deposition_name(Deposition d) {
  return d == Deposition::JetVelocity ? "jet_velocity" : "fluid_velocity";
}

MediumEntropy parse_medium_entropy(const std::string& name, const std::string& key) {
  if (name == "local") return MediumEntropy::Local;
  if (name == "undisturbed") return MediumEntropy::Undisturbed;
  throw Error(key + ".medium_entropy must be local or undisturbed, got '" + name + "'");
}

const char* medium_entropy_name(MediumEntropy m) { return m == MediumEntropy::Local ? "local" : "undisturbed"; }

// ------------------------------------------------------------------------------------------
// Sampling

double sample_transverse_angle(std::uint64_t seed) { return sample_transverse_angles(seed, 1)[0]; }

std::vector<double> sample_transverse_angles(std::uint64_t seed, int count) {
  if (count < 0) throw Error("sample_transverse_angles: count must be >= 0, got " + std::to_string(count));
  std::mt19937_64 gen(seed);
  std::vector<double> phi(static_cast<std::size_t>(count));
  for (double& p : phi) {
    // top 53 bits -> [0, 1) exactly representable; independent of the library's distributions
    const double u = static_cast<double>(gen() >> 11) * 0x1.0p-53;
    p = 2.0 * units::pi * u;
    if (p >= 2.0 * units::pi) p = 0.0;
  }
  return phi;
}

std::array<double, 2> back_to_back(double phi) {
  const double two_pi = 2.0 * units::pi;
  double a = std::fmod(phi, two_pi);
  if (a < 0.0) a += two_pi;
  if (a >= two_pi) a = 0.0;
  double b = a + units::pi;
  if (b >= two_pi) b -= two_pi;
  return {a, b};
}

std::array<JetSource, 2> make_dijet(const JetSource& prototype, double phi) {
  const auto angles = back_to_back(phi);
  std::array<JetSource, 2> jets{prototype, prototype};
  for (int k = 0; k < 2; ++k) {
    jets[k].direction[0] = std::cos(angles[k]);
    jets[k].direction[1] = std::sin(angles[k]);
  }
  // exactly opposite (cos/sin of phi + pi differ from -cos/-sin phi by round-off)
  jets[1].direction[0] = -jets[0].direction[0];
  jets[1].direction[1] = -jets[0].direction[1];
  return jets;
}

// ------------------------------------------------------------------------------------------
// Deposit files

std::vector<FileDeposit> read_deposit_file(const std::string& path, const SourceGeometry& geometry,
                                           double duration, double h, double slab_width,
                                           const std::string& key) {
  std::ifstream in(path);
  if (!in) throw Error(key + ".path: cannot open deposit file '" + path + "'");
  const std::string where = key + ".path: " + path;
  std::vector<FileDeposit> out;
  std::string line;
  long lineno = 0;
  bool header = false;
  while (std::getline(in, line)) {
    ++lineno;
    const auto hash = line.find('#');
    if (hash != std::string::npos) line.erase(hash);
    for (char& c : line)
      if (c == ',' || c == '\t' || c == '\r') c = ' ';
    std::istringstream ss(line);
    std::vector<std::string> tok;
    for (std::string t; ss >> t;) tok.push_back(t);
    if (tok.empty()) continue;
    if (!header) {
      const std::string e = eta_name(geometry);
      const bool ok = tok.size() == 11 && (tok[0] == "tau" || (!geometry.milne && tok[0] == "t")) && tok[1] == "x" &&
                      tok[2] == "y" && tok[3] == e && tok[4] == "dE" && tok[5] == "dpx" && tok[6] == "dpy" &&
                      tok[7] == "dp" + e && tok[8] == "dnB" && tok[9] == "dnS" && tok[10] == "dnQ";
      if (!ok)
        throw Error(where + " line " + std::to_string(lineno) + ": expected the header 'tau x y " + e +
                    " dE dpx dpy dp" + e + " dnB dnS dnQ', got '" + line + "'");
      header = true;
      continue;
    }
    if (tok.size() != 11)
      throw Error(where + " line " + std::to_string(lineno) + ": expected 11 numbers, got " +
                  std::to_string(tok.size()));
    double v[11];
    for (int k = 0; k < 11; ++k) {
      char* end = nullptr;
      v[k] = std::strtod(tok[k].c_str(), &end);
      if (end == tok[k].c_str() || *end != '\0' || !std::isfinite(v[k]))
        throw Error(where + " line " + std::to_string(lineno) + ": column " + std::to_string(k + 1) +
                    " is not a finite number: '" + tok[k] + "'");
    }
    FileDeposit d;
    d.key = key + " (" + path + " line " + std::to_string(lineno) + ")";
    d.tau = v[0];
    for (int k = 0; k < 3; ++k) {
      d.position[k] = v[1 + k];
      d.dp[k] = v[5 + k];
      d.dn[k] = v[8 + k];
    }
    d.dE = v[4];
    d.duration = duration;
    d.h = h;
    d.slab_width = slab_width;
    out.push_back(d);
  }
  if (!header) throw Error(where + ": empty deposit file (no header line)");
  return out;
}

// ------------------------------------------------------------------------------------------
// SourceSet

SourceSet::SourceSet(const SourceGeometry& geometry, std::vector<JetSource> jets, std::vector<FileDeposit> deposits)
    : geometry_(geometry), jets_(std::move(jets)), deposits_(std::move(deposits)) {
  validate();
  const int D = geometry_.dimension;
  for (const JetSource& j : jets_) {
    Internal s;
    for (int k = 0; k < 3; ++k) s.x0[k] = (k < D) ? j.origin[k] : 0.0;
    const double norm = std::hypot(j.direction[0], j.direction[1]);
    s.n[0] = j.direction[0] / norm;
    s.n[1] = j.direction[1] / norm;
    s.n[2] = 0.0;
    s.t_on = j.tau_form;
    s.t_off = kInf;
    s.h = j.h_jet;
    s.slab = D == 2 ? j.slab_width : 1.0;
    s.E0 = units::gev_to_inverse_fm(j.energy);
    s.dEdl0 = units::gev_to_inverse_fm(j.dEdl0);  // GeV/fm -> 1/fm^2
    s.inv_s0 = 1.0 / j.s0;
    s.T_cut = units::gev_to_inverse_fm(j.T_cut);
    s.mode = j.deposition;
    s.flow_factor = j.flow_factor;
    s.medium = j.medium;
    jet_int_.push_back(s);
  }
  for (const FileDeposit& d : deposits_) {
    Internal s;
    for (int k = 0; k < 3; ++k) {
      s.x0[k] = (k < D) ? d.position[k] : 0.0;
      s.n[k] = 0.0;
    }
    s.t_on = d.tau;
    s.t_off = d.tau + d.duration;
    s.h = d.h;
    s.slab = D == 2 ? d.slab_width : 1.0;
    s.rE = units::gev_to_inverse_fm(d.dE) / d.duration;
    for (int k = 0; k < 3; ++k) {
      s.rp[k] = units::gev_to_inverse_fm(d.dp[k]) / d.duration;
      s.rn[k] = d.dn[k] / d.duration;
    }
    dep_int_.push_back(s);
  }
}

void SourceSet::validate() const {
  const SourceGeometry& g = geometry_;
  if (g.dimension != 2 && g.dimension != 3)
    throw Error("sources need a (2+1)D or (3+1)D run, got dimension " + std::to_string(g.dimension));
  const std::string slab = g.milne ? "delta_eta" : "delta_z";
  auto finite = [](double v) { return std::isfinite(v); };
  for (const JetSource& j : jets_) {
    const std::string& k = j.key;
    require(finite(j.tau_form) && (g.milne ? j.tau_form > 0.0 : true), k, "tau_form",
            g.milne ? "finite and > 0" : "finite", j.tau_form);
    require(finite(j.origin[0]), k, "x", "finite", j.origin[0]);
    require(finite(j.origin[1]), k, "y", "finite", j.origin[1]);
    if (g.dimension == 3) require(finite(j.origin[2]), k, eta_name(g), "finite", j.origin[2]);
    const double norm = std::hypot(j.direction[0], j.direction[1]);
    require(finite(norm) && std::abs(norm - 1.0) <= 1e-12, k, "direction", "a unit vector (norm 1)", norm);
    require(finite(j.energy) && j.energy > 0.0, k, "energy", "> 0", j.energy);
    require(finite(j.dEdl0) && j.dEdl0 >= 0.0, k, "dEdl0", ">= 0", j.dEdl0);
    require(finite(j.s0) && j.s0 > 0.0, k, "s0", "> 0", j.s0);
    require(finite(j.h_jet) && j.h_jet > 0.0, k, "h_jet", "> 0", j.h_jet);
    require(finite(j.T_cut) && j.T_cut >= 0.0, k, "T_cut", ">= 0", j.T_cut);
    if (g.dimension == 2) require(finite(j.slab_width) && j.slab_width > 0.0, k, slab, "> 0", j.slab_width);
  }
  for (const FileDeposit& d : deposits_) {
    const std::string& k = d.key;
    require(finite(d.tau) && (g.milne ? d.tau > 0.0 : true), k, "tau", g.milne ? "finite and > 0" : "finite", d.tau);
    require(finite(d.position[0]), k, "x", "finite", d.position[0]);
    require(finite(d.position[1]), k, "y", "finite", d.position[1]);
    if (g.dimension == 3) require(finite(d.position[2]), k, eta_name(g), "finite", d.position[2]);
    require(finite(d.dE), k, "dE", "finite", d.dE);
    require(finite(d.dp[0]), k, "dpx", "finite", d.dp[0]);
    require(finite(d.dp[1]), k, "dpy", "finite", d.dp[1]);
    const std::string dp3 = std::string("dp") + eta_name(g);
    if (g.dimension == 3)
      require(finite(d.dp[2]), k, dp3, "finite", d.dp[2]);
    else
      require(d.dp[2] == 0.0, k, dp3, "0 in (2+1)D (no longitudinal axis)", d.dp[2]);
    static const char* charge[3] = {"dnB", "dnS", "dnQ"};
    for (int X = 0; X < 3; ++X) {
      require(finite(d.dn[X]), k, charge[X], "finite", d.dn[X]);
      if (!g.charge_evolved[X])
        require(d.dn[X] == 0.0, k, charge[X], std::string("0: charge ") + "BSQ"[X] + " is not evolved in this run",
                d.dn[X]);
    }
    require(finite(d.duration) && d.duration > 0.0, k, "duration", "> 0", d.duration);
    require(finite(d.h) && d.h > 0.0, k, "h", "> 0", d.h);
    if (g.dimension == 2) require(finite(d.slab_width) && d.slab_width > 0.0, k, slab, "> 0", d.slab_width);
  }
}

void SourceSet::initial_globals(double* globals) const {
  if (empty()) return;
  for (int j = 0; j < jet_count(); ++j) globals[jet_energy_slot(j)] = jet_int_[j].E0;
  for (int q = jet_count(); q < global_count(); ++q) globals[q] = 0.0;
}

double SourceSet::next_event_time(double tau) const {
  double t = kInf;
  for (const Internal& s : jet_int_)
    if (s.t_on > tau) t = std::min(t, s.t_on);
  for (const Internal& s : dep_int_) {
    if (s.t_on > tau) t = std::min(t, s.t_on);
    if (s.t_off > tau) t = std::min(t, s.t_off);
  }
  return t;
}

void SourceSet::jet_position(int j, double tau, double* x) const {
  const Internal& s = jet_int_.at(static_cast<std::size_t>(j));
  const double l = tau - s.t_on;
  x[0] = s.x0[0] + s.n[0] * l;
  x[1] = s.x0[1] + s.n[1] * l;
  x[2] = s.x0[2];
}

void SourceSet::ensure_scratch(Index n) {
  if (static_cast<Index>(kernel_.size()) < n) kernel_.assign(static_cast<std::size_t>(n), 0.0);
  const Index blocks = (n + kBlock - 1) / kBlock;
  if (static_cast<Index>(partial_.size()) < 3 * blocks) partial_.assign(static_cast<std::size_t>(3 * blocks), 0.0);
}

template <int D, class Coords>
std::array<double, 3> SourceSet::probe_impl(double tau, const double* xs, double h_src, const SourceInput& in,
                                            bool interp) {
  const Index n = in.n;
  ensure_scratch(n);
  const Index blocks = (n + kBlock - 1) / kBlock;
  // Deposition kernel: isotropic cubic spline in D dimensions, lengths in fm.
  const double inv_h = 1.0 / h_src;
  const double norm = CubicSpline::norm<D>() * std::pow(inv_h, D);
  const double eta_scale = (D == 3 && Coords::is_milne) ? tau : 1.0;
  const double R2 = CubicSpline::support * CubicSpline::support;
  // Fluid kernel for the interpolation.
  const KernelEvaluator<D, Coords> fluid(in.h, in.h_eta > 0.0 ? in.h_eta : 1.0);
  double* kb = kernel_.data();
  double* part = partial_.data();
  const double* const* x = in.position;
  const std::uint8_t* frozen = in.frozen;
#pragma omp parallel for schedule(static) if (n >= kParallelMin)
  for (Index blk = 0; blk < blocks; ++blk) {
    const Index a0 = blk * kBlock, a1 = std::min(n, a0 + kBlock);
    double z = 0.0, ss = 0.0, tt = 0.0;
    for (Index a = a0; a < a1; ++a) {
      if (frozen != nullptr && frozen[a]) {
        kb[a] = 0.0;  // not medium any more: no weight, no share in s and T
        continue;
      }
      double d[3];
      for (int k = 0; k < D; ++k) d[k] = x[k][a] - xs[k];
      const double V = in.weight[a] / in.sigma_star[a];
      double r2 = 0.0;
      for (int k = 0; k < D; ++k) {
        const double dk = (k == 2) ? d[k] * eta_scale : d[k];
        r2 += dk * dk;
      }
      const double q2 = r2 * inv_h * inv_h;
      double w = 0.0;
      if (q2 < R2) w = V * norm * CubicSpline::f(std::sqrt(q2));
      kb[a] = w;
      z += w;
      if (interp) {
        double W, gfac[2];
        bool inside;
        if (in.smoothing) {  // the particle's own kernel W(x_s - x_a; h_a)
          double db[D][1], Wb[1], gb[KernelEvaluator<D, Coords>::gradient_factors][1];
          for (int k = 0; k < D; ++k) db[k][0] = d[k];
          fluid.template factors_block_scaled<1>(1, db, in.smoothing + a, Wb, gb);
          W = Wb[0];
          inside = W > 0.0;
        } else {
          inside = fluid.factors(d, W, gfac);
        }
        if (inside) {
          ss += V * in.entropy_density[a] * W;
          tt += V * in.temperature[a] * W;
        }
      }
    }
    part[3 * blk] = z;
    part[3 * blk + 1] = ss;
    part[3 * blk + 2] = tt;
  }
  std::array<double, 3> r{0.0, 0.0, 0.0};
  for (Index blk = 0; blk < blocks; ++blk)
    for (int c = 0; c < 3; ++c) r[c] += part[3 * blk + c];
  return r;
}

std::array<double, 3> SourceSet::probe(double tau, const double* xs, double h_src, const SourceInput& in, bool interp) {
  const int D = geometry_.dimension;
  if (D == 2) {
    if (geometry_.milne) return probe_impl<2, Milne>(tau, xs, h_src, in, interp);
    return probe_impl<2, Cartesian>(tau, xs, h_src, in, interp);
  }
  if (geometry_.milne) return probe_impl<3, Milne>(tau, xs, h_src, in, interp);
  return probe_impl<3, Cartesian>(tau, xs, h_src, in, interp);
}

std::array<double, 3> SourceSet::deposit(const SourceInput& in, double Z, double R, const double* rate_p, bool fluid,
                                         const double* rate_n, double* const* dP, double* const* dN) {
  const Index n = in.n;
  const int D = geometry_.dimension;
  const Index blocks = (n + kBlock - 1) / kBlock;
  const double inv_Z = 1.0 / Z;
  const double* kb = kernel_.data();
  double* part = partial_.data();
  const bool charges = rate_n != nullptr && dN != nullptr;
#pragma omp parallel for schedule(static) if (n >= kParallelMin)
  for (Index blk = 0; blk < blocks; ++blk) {
    const Index a0 = blk * kBlock, a1 = std::min(n, a0 + kBlock);
    double p[3] = {0.0, 0.0, 0.0};
    for (Index a = a0; a < a1; ++a) {
      if (kb[a] == 0.0) continue;
      const double w = kb[a] * inv_Z;
      dP[0][a] += w * R;
      if (fluid) {
        const double f = w * R / in.gamma[a];
        for (int k = 0; k < D; ++k) {
          const double v = f * in.u_hat[k][a];
          dP[1 + k][a] += v;
          p[k] += v;
        }
      } else {
        for (int k = 0; k < D; ++k) dP[1 + k][a] += w * rate_p[k];
      }
      if (charges)
        for (int X = 0; X < 3; ++X)
          if (dN[X] != nullptr) dN[X][a] += w * rate_n[X];
    }
    for (int k = 0; k < 3; ++k) part[3 * blk + k] = p[k];
  }
  std::array<double, 3> total{0.0, 0.0, 0.0};
  if (fluid)
    for (Index blk = 0; blk < blocks; ++blk)
      for (int k = 0; k < 3; ++k) total[k] += part[3 * blk + k];
  return total;
}

std::array<double, 2> SourceSet::interpolate(const double* x, const SourceInput& in) {
  const auto r = probe(0.0, x, 1.0, in, true);  // deposition kernel part unused here
  return {r[1], r[2]};
}

double SourceSet::deposition_weights(double tau, const double* x_src, double h_src, const SourceInput& in, double* w) {
  const auto r = probe(tau, x_src, h_src, in, false);
  const double Z = r[0];
  for (Index a = 0; a < in.n; ++a) w[a] = Z > 0.0 ? kernel_[a] / Z : 0.0;
  return Z;
}

double SourceSet::flow_factor(const Internal& s, double Z, const SourceInput& in) const {
  // u_mu n^mu with n = (1, n_hat): gamma - u_hat . n_hat, averaged over the deposition kernel
  // (weights kernel_ of the last probe), never negative
  const Index n = in.n;
  const int D = geometry_.dimension;
  const double* kb = kernel_.data();
  double g = 0.0, un = 0.0;
  for (Index a = 0; a < n; ++a) {
    if (kb[a] == 0.0) continue;
    g += kb[a] * in.gamma[a];
    double dot = 0.0;
    for (int k = 0; k < D; ++k) dot += in.u_hat[k][a] * s.n[k];
    un += kb[a] * dot;
  }
  return Z > 0.0 ? std::max(0.0, (g - un) / Z) : 0.0;
}

JetRecord SourceSet::evaluate_jet(int j, double tau, double tau_switch, const SourceInput& in, const double* globals) {
  const Internal& s = jet_int_.at(static_cast<std::size_t>(j));
  JetRecord r;
  r.jet = j;
  r.tau = tau;
  jet_position(j, tau, r.position);
  r.energy = globals[jet_energy_slot(j)];
  if (!(tau_switch >= s.t_on)) return r;  // not formed yet: nothing evaluated
  const auto p = jet_medium(j, tau, r.position, in);
  r.entropy_density = p[1];
  r.temperature = p[2];
  r.active = has_energy(j, r.energy) && r.temperature > s.T_cut && p[0] > 0.0;
  if (r.active)
    r.rate = capped_loss(j, r.entropy_density * s.inv_s0 * s.dEdl0 * (s.flow_factor ? flow_factor(s, p[0], in) : 1.0));
  return r;
}

std::array<double, 3> SourceSet::jet_medium(int j, double tau, const double* x_jet, const SourceInput& in) {
  const Internal& s = jet_int_[static_cast<std::size_t>(j)];
  if (s.medium == MediumEntropy::Local) return probe(tau, x_jet, s.h, in, true);
  const double d = 2.0 * (s.h + in.h);
  double ahead[3] = {x_jet[0], x_jet[1], x_jet[2]};
  for (int k = 0; k < 2; ++k) ahead[k] += d * s.n[k];
  const auto medium = probe(tau, ahead, s.h, in, true);
  const auto here = probe(tau, x_jet, s.h, in, false);  // the deposition weights at x_jet
  return {here[0], medium[1], medium[2]};
}

void SourceSet::begin_step(const double* globals, double first_stage_length) {
  const std::size_t J = jet_int_.size();
  step_energy_.resize(J);
  first_stage_loss_.assign(J, 0.0);
  for (std::size_t j = 0; j < J; ++j) step_energy_[j] = globals[jet_energy_slot(static_cast<int>(j))];
  step_length_ = first_stage_length;
  in_step_ = true;
}

bool SourceSet::has_energy(int j, double E) const {
  return in_step_ ? step_energy_[static_cast<std::size_t>(j)] > 0.0 : E > 0.0;
}

double SourceSet::capped_loss(int j, double loss) const {
  if (!in_step_ || !(step_length_ > 0.0)) return loss;
  return std::min(loss, step_energy_[static_cast<std::size_t>(j)] / step_length_);
}

double SourceSet::jet_step_limit() const {
  double limit = kInf;
  if (!in_step_) return limit;
  for (std::size_t j = 0; j < first_stage_loss_.size(); ++j)
    if (first_stage_loss_[j] > 0.0) limit = std::min(limit, step_energy_[j] / first_stage_loss_[j]);
  return limit;
}

void SourceSet::rates(double tau, double step_start, const SourceInput& in, const double* globals, double* dglobals,
                      double* const* dP, double* const* dN) {
  if (empty()) return;
  const Index n = in.n;
  const int D = geometry_.dimension;
  for (int X = 0; X < 3; ++X)
    if (geometry_.charge_evolved[X] && (dN == nullptr || dN[X] == nullptr))
      throw Error(std::string("SourceSet::rates: no dN array for the evolved charge ") + "BSQ"[X]);
  ensure_scratch(n);
  // overwrite the outputs
#pragma omp parallel for schedule(static) if (n >= kParallelMin)
  for (Index a = 0; a < n; ++a) {
    for (int m = 0; m <= D; ++m) dP[m][a] = 0.0;
    if (dN != nullptr)
      for (int X = 0; X < 3; ++X)
        if (dN[X] != nullptr) dN[X][a] = 0.0;
  }
  for (int q = 0; q < global_count(); ++q) dglobals[q] = 0.0;
  const double tw = tau > step_start ? 0.5 * (tau + step_start) : tau;
  double* dep_E = dglobals + deposited_energy_slot();
  double* dep_p = dglobals + deposited_momentum_slot(0);
  double* dep_n = dglobals + deposited_charge_slot(0);

  for (int j = 0; j < jet_count(); ++j) {
    const Internal& s = jet_int_[j];
    if (!(tw >= s.t_on) || !has_energy(j, globals[jet_energy_slot(j)])) continue;
    double xs[3];
    jet_position(j, tau, xs);
    const auto p = jet_medium(j, tau, xs, in);
    const double Z = p[0], sj = p[1], Tj = p[2];
    if (!(Tj > s.T_cut) || !(Z > 0.0)) continue;
    // dE/dl = dE/dtau lost by the jet (times u.n of the fluid there with flow_factor), capped
    // at what the jet has left for the step (JET EXHAUSTION)
    const double loss = capped_loss(j, sj * s.inv_s0 * s.dEdl0 * (s.flow_factor ? flow_factor(s, Z, in) : 1.0));
    if (in_step_ && tau == step_start) first_stage_loss_[static_cast<std::size_t>(j)] = loss;
    const double R = loss / s.slab;               // what the fluid (per unit eta in 2D) receives
    const bool fluid = s.mode == Deposition::FluidVelocity;
    const double rp[3] = {R * s.n[0], R * s.n[1], R * s.n[2]};
    const auto ptot = deposit(in, Z, R, rp, fluid, nullptr, dP, dN);
    dglobals[jet_energy_slot(j)] = -loss;
    *dep_E += R;
    for (int k = 0; k < D; ++k) dep_p[k] += fluid ? ptot[k] : rp[k];
  }
  SourceInput all = in;  // file deposits go wherever they are placed, frozen fluid included
  all.frozen = nullptr;
  for (const Internal& s : dep_int_) {
    if (!(tw >= s.t_on && tw < s.t_off)) continue;
    const auto p = probe(tau, s.x0, s.h, all, false);
    const double Z = p[0];
    if (!(Z > 0.0)) continue;
    const double inv = 1.0 / s.slab;
    const double R = s.rE * inv;
    const double rp[3] = {s.rp[0] * inv, s.rp[1] * inv, s.rp[2] * inv};
    const double rn[3] = {s.rn[0] * inv, s.rn[1] * inv, s.rn[2] * inv};
    const bool has_n = rn[0] != 0.0 || rn[1] != 0.0 || rn[2] != 0.0;
    deposit(all, Z, R, rp, false, has_n ? rn : nullptr, dP, dN);
    *dep_E += R;
    for (int k = 0; k < D; ++k) dep_p[k] += rp[k];
    for (int X = 0; X < 3; ++X) dep_n[X] += rn[X];
  }
}

void SourceSet::record(double tau, const SourceInput& in, const double* globals) {
  for (int j = 0; j < jet_count(); ++j) {
    JetRecord r = evaluate_jet(j, tau, tau, in, globals);
    r.deposited_energy = globals[deposited_energy_slot()];
    for (int k = 0; k < 3; ++k) r.deposited_momentum[k] = globals[deposited_momentum_slot(k)];
    history_.push_back(r);
  }
}

}  // namespace relsph
