"""``relsph convert-ccake``: CCAKE YAML input -> relsph configuration (docs/ccake.md).

The CCAKE files below are written here from the keys CCAKE's parser (src/input.cpp) documents:
one like CCAKE's shipped viscous Gubser example (with its diagnostic outputs switched on), one
ideal (2+1)D run that translates completely, and (3+1)D with bulk and diffusion."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from relsph.config import load_config
from relsph.convert_ccake import CcakeTranslationError, translate_ccake
from test_ic_external import ccake_rows, write_ccake

VISCOUS_GUBSER = """
initial_conditions:
  type: "ccake"
  file: "ic.dat"
  t0: 0.6
  dimension: 2
  input_as_entropy: false
parameters:
  dt: 0.001
  max_tau: 1.5
  h_T: 0.5
  h_eta: 0.1
  rk_order: 2
  kernel_type: "cubic_spline"
  energy_cutoff: 0.0
  buffer_particles:
    enabled: true
    circular: true
    padding_thickness: .1
eos:
  online_inverter_enabled: true
  preinverted_eos_path: /nowhere/tables
  type: "conformal"
  path: "EoS/Houston"
particlization:
  enabled: true
  type: "fixed_T"
  T: 153.334025
hydro:
  baryon_charge_enabled: true
  electric_charge_enabled: true
  strange_charge_enabled: true
  viscous_parameters:
    diffusion:
      input_initial_diffusion: false
      mode: constant_over_T2
      constant_kappa_over_T2:
      - [0., -0., 0.0]
      - [-0., 0., 0.]
      - [0.0, 0., 0.0]
      relaxation_mode: constant_over_T
    bulk:
      bulk_from_trace: false
      constant_zeta_over_s: 0.00
      cs2_dependent_zeta_A: 1.67552
      cs2_dependent_zeta_p: 2.0
      mode: constant
      modulate_with_tanh: false
      relaxation_mode: default
      delta_PiPi_mode: israel-stewart
      lambda_Pipi_mode: default
      phi1_mode: disabled
      phi3_mode: disabled
    shear:
      input_initial_shear: true
      constant_eta_over_s: 0.2
      mode: constant
      relaxation_mode: Gubser
      use_vorticity: false
      delta_pipi_mode: israel-stewart
      tau_pipi_mode: disabled
      lambda_piPi_mode: disabled
      phi6_mode: disabled
      phi7_mode: default
output:
  calculate_observables: false
  hdf_evolution: false
  print_conservation_state: true
  txt_evolution: true
  check_causality: true
"""

IDEAL = """
initial_conditions: {type: iccing, file: ic.dat, t0: 0.6, dimension: 2, input_as_entropy: true}
parameters: {dt: 0.01, max_tau: 2.0, h_T: 0.6, rk_order: 4, kernel_type: cubic_spline,
             buffer_particles: {enabled: false, circular: true}}
eos: {type: tanh_conformal, online_inverter_enabled: true}
particlization: {enabled: false, T: 150}
hydro:
  baryon_charge_enabled: false
  strange_charge_enabled: false
  electric_charge_enabled: false
  viscous_parameters:
    shear: {mode: disabled, constant_eta_over_s: 0.1}
    diffusion: {mode: disabled}
output: {print_conservation_state: true, txt_evolution: false}
"""


@pytest.fixture()
def ic_file(tmp_path: Path) -> Path:
    return write_ccake(tmp_path / "ic.dat", ccake_rows(2, np.random.default_rng(5)))


def _cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "relsph", *args], capture_output=True, text=True, encoding="utf-8")


def test_viscous_gubser_example_lists_unmapped_keys_and_fails(tmp_path: Path, ic_file: Path) -> None:
    src = tmp_path / "ccake.yaml"
    src.write_text(VISCOUS_GUBSER, encoding="utf-8")
    out = tmp_path / "relsph.yaml"
    proc = _cli("convert-ccake", str(src), str(out))
    assert proc.returncode == 2
    assert not out.exists()
    lines = proc.stderr.strip().splitlines()
    unmapped = sorted(line.split()[3].rstrip(":") for line in lines if " unmapped " in line)
    assert unmapped == [
        "output.check_causality",
        "output.txt_evolution",
        "parameters.buffer_particles.circular",
        "parameters.buffer_particles.padding_thickness",
    ]
    assert "traceback" not in proc.stderr.lower()
    assert lines[-1].startswith("relsph: convert-ccake: 4 CCAKE keys cannot be translated")
    # every key of the file is accounted for, one line each or mapped
    dropped = [line for line in lines if " dropped " in line]
    assert any("eos.preinverted_eos_path" in line for line in dropped)
    assert any("particlization.type" in line for line in dropped)


def test_viscous_gubser_example_translation(tmp_path: Path, ic_file: Path) -> None:
    src = tmp_path / "ccake.yaml"
    src.write_text(VISCOUS_GUBSER, encoding="utf-8")
    out = tmp_path / "sub" / "relsph.yaml"
    out.parent.mkdir()
    proc = _cli("convert-ccake", str(src), str(out), "--allow-unmapped")
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == str(out)
    cfg = load_config(out)
    ic = cfg.initial_conditions
    assert ic.type == "ccake" and Path(ic.file) == ic_file.resolve() and ic.field == "energy_density"
    assert ic.tau0 == 0.6 and ic.energy_cutoff == 0.0 and ic.buffer.enabled
    assert (cfg.dimension, cfg.coordinates) == (2, "milne")
    assert cfg.time.dt == 0.001 and cfg.time.tau_end == 1.5 and cfg.time.integrator == "rk2"
    assert cfg.sph.h == 0.5
    assert cfg.eos.type == "conformal"
    assert cfg.freezeout.temperature == pytest.approx(0.153334025, abs=1e-12)
    assert cfg.hydro.charges == ["B", "S", "Q"]
    shear = cfg.hydro.shear
    assert (shear.model, shear.eta_over_s, shear.eta_definition) == ("constant", 0.2, "enthalpy")
    assert shear.tau_pi_coefficient == 5.0
    c = shear.coefficients
    # CCAKE delta_pipi_IS = tau_pi (not 4/3), tau_pipi/lambda/phi6 disabled, phi7 default 9/(70 P)
    assert (c.delta_pipi, c.tau_pipi, c.lambda_piPi, c.phi6) == (1.0, 0.0, 0.0, 0.0)
    assert c.phi7 == pytest.approx(9 / 70) and c.vorticity is False
    assert cfg.hydro.bulk.model == "off" and cfg.hydro.diffusion.model == "off"
    assert cfg.hydro.initial == "auto"
    assert "unmapped output.txt_evolution" in out.read_text(encoding="utf-8")


def test_ideal_iccing_translates_completely(tmp_path: Path, ic_file: Path) -> None:
    src = tmp_path / "ccake.yaml"
    src.write_text(IDEAL, encoding="utf-8")
    out = tmp_path / "relsph.yaml"
    proc = _cli("convert-ccake", str(src), str(out))
    assert proc.returncode == 0, proc.stderr
    assert " unmapped " not in proc.stderr
    cfg = load_config(out)
    assert cfg.initial_conditions.field == "entropy_density"
    assert cfg.time.integrator == "rk4" and cfg.time.dt == 0.01 and cfg.sph.h == 0.6
    assert cfg.eos.type == "tanh_conformal" and cfg.freezeout.criterion == "off"
    assert cfg.hydro.charges == [] and not cfg.hydro.viscous
    assert not cfg.initial_conditions.buffer.enabled


def test_bulk_diffusion_3d(tmp_path: Path) -> None:
    data = yaml.safe_load(IDEAL)
    data["initial_conditions"].update(dimension=3)
    data["parameters"].update(h_eta=0.3, factorized_kernel=True)
    data["eos"]["type"] = "tanh_conformal"
    data["hydro"].update(baryon_charge_enabled=True)
    data["hydro"]["viscous_parameters"] = {
        "bulk": {"mode": "cs2_dependent", "cs2_dependent_zeta_A": 1.67552, "cs2_dependent_zeta_p": 2.0,
                 "modulate_with_tanh": False, "delta_PiPi_mode": "disabled"},
        "diffusion": {"mode": "constant_over_T2", "constant_kappa_over_T2": [[0.3, 0, 0], [0, 0, 0], [0, 0, 0]]},
    }  # fmt: skip
    t = translate_ccake(data, tmp_path)
    assert t.unmapped == []
    c = t.config
    assert c["sph"]["h_eta"] == 0.3 and c["dimension"] == 3
    bulk = c["hydro"]["bulk"]
    assert (bulk["model"], bulk["zeta_over_s"], bulk["power"]) == ("cs2_dependent", 1.67552, 2.0)
    assert (bulk["tau_Pi_coefficient"], bulk["tau_Pi_min"]) == (5.0, 0.1)
    assert bulk["coefficients"] == {"delta_PiPi": 0.0, "lambda_Pipi": 1.6, "phi1": 0.0, "phi3": 0.0}
    d = c["hydro"]["diffusion"]
    assert d["model"] == "constant" and d["kappa_over_T2"][0][0] == 0.3 and d["tau_coefficient"] == 0.2
    assert c["hydro"]["charges"] == ["B"]
    # a tanh modulation, a non-factorised 3D kernel and an unknown key are each listed
    data["hydro"]["viscous_parameters"]["bulk"]["modulate_with_tanh"] = True
    data["parameters"]["factorized_kernel"] = False
    data["parameters"]["h_tt"] = 1.0
    keys = [k for k, _ in translate_ccake(data, tmp_path).unmapped]
    assert keys == [
        "parameters.factorized_kernel",
        "hydro.viscous_parameters.bulk.modulate_with_tanh",
        "parameters.h_tt",
    ]


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        ({"type": "hdf5"}, r"initial_conditions\.type 'hdf5' has no relsph equivalent"),
        ({"t0": None}, r"initial_conditions\.t0"),
        ({"dimension": 1}, r"initial_conditions\.dimension must be 2 or 3"),
    ],
)
def test_untranslatable_initial_conditions(tmp_path: Path, edit: dict, message: str) -> None:
    data = yaml.safe_load(IDEAL)
    data["initial_conditions"].update(edit)
    data["initial_conditions"] = {k: v for k, v in data["initial_conditions"].items() if v is not None}
    with pytest.raises(CcakeTranslationError, match=message):
        translate_ccake(data, tmp_path)
    src = tmp_path / "c.yaml"
    src.write_text(yaml.safe_dump(data), encoding="utf-8")
    proc = _cli("convert-ccake", str(src), str(tmp_path / "o.yaml"), "--allow-unmapped")
    assert proc.returncode == 2 and len(proc.stderr.strip().splitlines()) == 1
    assert proc.stderr.startswith("relsph: convert-ccake: ")
