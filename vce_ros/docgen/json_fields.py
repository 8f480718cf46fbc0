"""The key tables of ``vce_sim COMMAND --json`` and of a run file's metadata record.

Kinds ``json`` and ``metadata``. ``FIELDS`` gives every key its meaning; a key that a real call
returns and ``FIELDS`` lacks stops the generator.
"""
import json
import tempfile

from vce_ros.docgen.common import captured, offline_file, paper_report, table, vce_sim_json
from vce_ros.tools import cli


JSON_CALLS = {
    "steady": (("steady", "--solver", "nr", "--fuel-flow", "1.588"),),
    "run": (("run", "config/scenarios/e3_fuel_ramp.yaml", "--solver", "nr"),),
    "bench": (("bench", "--repeats", "1"),),
    "tune": (("tune", "--step", "0.005", "--particles", "2", "--iterations", "0",
              "--polish-rounds", "1", "--workers", "1", "--no-progress"),),
    "compare": (("compare", "bags/e2_improved.mcap", "bags/e2_nr.mcap"),),
    "linearize": (("linearize", "--thrust", "50000"),),
}
RECOVER_SOURCE = "bags/e2_nr.mcap"  # recover: into a scratch folder
RUN_FILE_OPTIONS = ("--out", "--csv")  # run: keys that appear with these options
_OPERATING_POINT = "the steady fields (keys as in `steady`)"
FIELDS = {  # meaning of every key; an automatic list of sub-keys follows unless it says "keys"
    "steady": {
        "solver": "`improved`, `conventional` or `nr`",
        "converged": "true when the solver reached a steady state inside the maps, not past a "
                     "surge line, not overspeed (exit code 1 if not)",
        "residual": "NR: largest normalised residual; volumetric: relative state change over "
                    "the last 0.5 s",
        "reason": "why it did not converge ('' when it did)",
        "surge": "compressors past their surge line (then not converged: not a stable point)",
        "lean_limit": "true when the combustor fuel-air ratio is below its lean limit",
        "rich_limit": "true when the combustor fuel-air ratio is above its rich limit",
        "settle_time_s": "volumetric: model time run until settled, s",
        "nl_rpm": "low-shaft speed, rpm (null if not converged)",
        "nh_rpm": "high-shaft speed, rpm",
        "thrust_n": "net thrust, N",
        "gross_thrust_n": "gross thrust, N",
        "sfc_kg_per_n_h": "specific fuel consumption, kg/(N h)",
        "w2_kg_s": "engine inlet air flow W2, kg/s",
        "fuel_flow_kg_s": "main fuel flow, kg/s: the one asked for (also when not converged)",
        "nozzle_flow_kg_s": "nozzle flow W8, kg/s",
        "msv_opening": "mode selection valve opening, 1 open (double-bypass) .. 0 shut",
        "pressure_ratios": "total pressure ratio of each turbomachine (turbines: expansion)",
        "surge_margins": "surge margin of each compressor, fraction",
        "off_map": "components whose map look-up was clamped at the map edge (then not "
                   "converged)",
        "overspeed": "rotors above 105 % of design speed, with their % of design (then not "
                     "converged)",
        "nozzle_choked": "true when the nozzle throat is choked",
        "afterburner_fuel_flow_kg_s": "kg/s, afterburner fuel flow (0: dry)",
        "reheat_lit": "true when the afterburner flame burns (flame factor above 0)",
        "flame_factor": "0 ... 1, afterburner efficiency over its stable value (blow-out 0, "
                        "light-off 1)",
        "tt7_k": "K, afterburner exit (nozzle inlet) total temperature",
        "tt7_limit": "true when Tt7 is above the afterburner limit (2050 K)",
        "nozzle_throat_m2": "m^2, nozzle throat in use (the A8 command, opened with reheat)",
        "gross_thrust_coefficient": "Cfg, gross thrust over nozzle flow x the velocity of full "
                                    "expansion to p0",
        "bleeds_kg_s": "kg/s, the flows taken from the HPC exit (MODEL.md section 3.6): the "
                       "overboard customer bleed and the HPT NGV, HPT rotor and LPT cooling",
        "geometry": "the variable geometry in use (commanded or on its default schedule): "
                    "`cdfs_igv_angle_rad` CDFS guide vane angle (rad, positive closing), "
                    "`fvabi_area_m2` first-bypass inlet of the front mixer, `rvabi_area_m2` "
                    "bypass inlet of the rear mixer (m^2)",
        "components": "operating point of each rotating component: corrected flow kg/s, "
                      "pressure ratio, corrected speed rpm",
        "stations": "station states (labels: docs/MODEL.md), `ps_pa` where computed (mixer "
                    "inlets 13, 224, 6, 163)",
        "health": "health deltas in use, relative to the new engine (0 = new): "
                  "`<component>.efficiency` and `<component>.flow` of fan, cdfs, hpc, hpt, lpt",
        "inputs": "the inputs asked for, defaults filled in (A8, ALT: the engine's design)",
        "last_iterate": "only when not converged: the solver's last state, not an operating "
                        "point (keys as the top level)",
    },
    "run": {
        "solver": "solver of the run", "scenario": "scenario name", "step_s": "model step, s",
        "steps": "model steps run", "wall_s": "wall time of the run, s",
        "step_us_median": "median wall time of one model step, us",
        "failed_steps": "model steps that failed (each keeps the last good state and the run "
                        "goes on; at two in a row it re-trims there, `final.retrims`)",
        "ok": "true when no step failed (exit code 1 if not)",
        "first_failure": "what the first failed step reported ('' if none)",
        "final": "the operating point at the end: " + _OPERATING_POINT,
        "mixer_ps_deviation_max_pct": "largest change of Ps13/Ps224 (`front`) and Ps163/Ps6 "
                                      "(`rear`) from the start, % (paper Fig. 12)",
        "csv": "with --csv: the CSV file written",
        "out": "with --out: the run file written, messages and bytes",
        "devices": "`none`, `ideal` or `modelled` (--devices; modelled by default when there "
                   "are faults)",
        "faults": "the fault lines injected: the scenario's fault table, then --fault",
        "sensed": "with devices and without --out: the sensed nL and Tt4 and their residuals "
                  "(the batch table's sensed columns)",
    },
    "bench": {
        "scenario": "scenario timed (E2 by default)",
        "nr": "`step_us`: median wall time of one model step, us, at `step_s`: its step, s",
        "conventional": "as `nr`", "improved": "as `nr`",
    },
    "tune": {
        "step_s": "model step tuned for, s",
        "volumes_m3": "tuned virtual volumes, m^3, by label",
        "J_untuned": "J (Eq. 20) of the reference volumes at this step",
        "J_tuned": "J of the tuned volumes",
        "cos_untuned": "cosine of each co-operating line (Eq. 19), reference volumes",
        "cos_tuned": "cosine of each co-operating line, tuned volumes",
        "wall_s": "tuning wall time, s", "run_wall_s": "wall time of one 10 s run, s",
        "evaluations": "model runs of the swarm and of the compass search after it",
        "polish_rounds": "most rounds the compass search was given (--polish-rounds)",
        "polish_evaluations": "model runs of the compass search (``pattern.polish``)",
        "polish_moves": "rounds of the compass search that moved the best point",
        "setting": "`project` or `paper` (--setting)",
        "volume_update": "`linearly implicit Euler` or `explicit Euler` (the setting's)",
        "particles": "swarm size",
        "iterations": "PSO iterations", "lag_weight_per_ms": "objective: J less this per ms "
        "of nL + nH lag", "seed": "random seed", "scenario": "scenario tuned on (E4)",
        "history": "best objective after each iteration",
        "lag_nl_ms_untuned": "nL lag at 50 % of the change against the benchmark, ms",
        "lag_nh_ms_untuned": "nH lag, ms", "lag_nl_ms_tuned": "nL lag, tuned, ms",
        "lag_nh_ms_tuned": "nH lag, tuned, ms",
        "nr_weight_per_pct": "objective: J less this per % of nL + nH RMSE against NR at 1 ms",
        "nr_rmse_pct_untuned": "nL + nH RMSE against NR at 1 ms, %, reference volumes",
        "nr_rmse_pct_tuned": "the same, tuned volumes",
        "objective_untuned": "PSO objective (J less the lag and NR weights), reference volumes",
        "objective_tuned": "PSO objective, tuned volumes",
    },
    "batch": {
        "study": "study name", "cases": "cases run (rows of the table)",
        "failed": "cases with a failed step or that could not start",
        "ok": "true when no case failed (exit code 1 if not)",
        "table": "the table written", "run_files": "run files kept",
        "runs_dir": "their folder ('' if none kept)",
        "workers": "worker processes (of the Dask cluster with --scheduler)",
        "scheduler": "the Dask scheduler address ('' for the local pool)",
        "wall_s": "wall time of the whole batch, s",
    },
    "compare": {
        "a": "file A: `path`, `solver`, `step_s`, `origin` (what its t = 0 is)",
        "b": "file B: as `a`",
        "time_origin": "what t = 0 is in each file",
        "common_times": "how the common model times are chosen",
        "common_interval_s": "[first, last] common model time, s",
        "settled_window_s": "length of the final window of `settled_max_rel_pct`, s",
        "state_time": "true with --state-time",
        "signals": "per signal: `rmse_pct`, `max_rel_pct`, `settled_max_rel_pct` of B against "
                   "A, `samples` compared, `times` (`shared`, `A` or `B`: which keys)",
        "mixer_ps_change_pct": "per file: largest change of the mixer Ps ratios, % (keys "
                               "`A`, `B`; each `front`, `rear`)",
        "J": "cosine of each co-operating line by component (Eq. 19), `total`: J (Eq. 20), "
             "`available`: the components both files have (null cosines and `reason` else)",
    },
    "recover": {
        "path": "the file read", "out": "the file written",
        "messages": "messages copied (each as it was)", "channels": "channels copied",
        "damaged_chunks": "damaged chunks skipped",
        "damage": "what was skipped, one text each (damaged chunks, a torn record, messages "
                  "on channels never defined)",
        "unknown_type_messages": "messages copied of a type not installed here (or without "
                                 "a ROS 2 schema)",
        "unknown_types": "those messages by type name",
        "undecodable_messages": "messages copied whose payload does not decode as its type",
        "undecodable_topics": "those messages by topic",
        "ok": "true when every message copied decodes as its type (exit code 1 if not)",
        "start_ns": "first log time copied, ns", "end_ns": "last log time copied, ns",
        "duration_s": "log time spanned, s", "bytes": "size of the file written",
    },
    "paper": {
        "quick": "true with --quick", "engine": "engine name",
        "engine_sha256": "sha256 of the engine file",
        "made_with": "sha256 fingerprints of what made the report: engine, model code, the "
                     "report's code, both tuned tables (`tools/paper_made_with.py`)",
        "paper": "the paper's own numbers (keyed by experiment)",
        "E1": "steady sweep against NR (paper Table 1)",
        "E2": "E2 run files, plots, signals and J (Fig. 10/11)",
        "E3": "mixer Ps ratio change per solver, % (Fig. 12)",
        "E3_step_change": "steepest step-to-step change of a mixer inlet static pressure per "
                          "solver, front and rear, % (the other reading of Fig. 12)",
        "E4": "adaptive-volume tables (Table 3) keyed by setting (`project`, `paper`): "
              "available, update, reference, the objective's weights, rows (step_s, "
              "volumes_m3, J and objective untuned and tuned, lags; J_rerun unless --quick)",
        "E4_plots": "the E4 figures (Figs. 5a, 13/14 of each setting)",
        "E5": "SFC against A8 and ALT at constant thrust, and against thrust",
        "E6": "time per model step per solver (Table 2)",
        "ImV": "CLM_ImV against NR: `table` (fidelity per scenario), `loop_gain` (direct "
               "form of the collaborative update), `robustness` (grid counts per solver)",
        "checks": "the report's self-checks (keyed by text): value, ok",
        "ok": "true when every check passed (exit code 1 if not)",
        "wall_s": "wall time of the whole report, s",
    },
    "linearize": {
        "solver": "model linearised: `nr` (states nL, nH) or `improved` (also Pt and Tt of "
                  "the volumes II, III, V)",
        "thrust_target_n": "net thrust asked for with --thrust, N (null otherwise)",
        "trim": "the trim point: `mode`, `ambient` (p0_pa, t0_k, pt0_pa, tt0_k, v0_m_s), "
                "`solver`, `x0` states, `u0` inputs, `y0` outputs (keyed by name), "
                "`geometry` (the variable geometry in effect: `cdfs_igv_angle_rad`, "
                "`fvabi_area_m2`, `rvabi_area_m2`; an FVABI command above what the open "
                "second bypass leaves is held there, and `vce_sim linearize` says so in one "
                "stderr line), "
                "`trim_rates` (state rates there, about 0, in the states' units per s), "
                "`rel_step` (the central-difference step, relative)",
        "states": "`name` and `unit` of each state (rows of A and B, columns of A and C)",
        "inputs": "`name` and `unit` of each input (columns of B and D)",
        "outputs": "`name` and `unit` of each output (rows of C and D; surge margins as "
                   "fractions)",
        "a": "A, d(dx/dt)/dx, 1/s (list of rows)", "b": "B, d(dx/dt)/du",
        "c": "C, dy/dx", "d": "D, dy/du",
        "eigenvalues": "eigenvalues of A, [real, imaginary] 1/s",
        "stable": "true when every eigenvalue has a negative real part",
        "dc_gain": "steady gain -C A^-1 B + D (rows outputs, columns inputs)",
        "models": "with --sweep (instead of the keys above but `solver`): one object per fuel "
                  "flow with `trim`, `states` ... `dc_gain`",
        "npz": "the .npz written with --npz: arrays a, b, c, d, x0, u0, y0 (stacked on a "
               "first axis for a sweep), names and units",
    },
    "metadata": {
        "source": "`vce_sim run` (the live plant writes `node` instead)",
        "package_version": "vce_ros version", "solver": "solver", "step_s": "model step, s",
        "volumes_m3": "virtual volumes used, m^3 (JSON list)",
        "engine_path": "engine YAML", "engine_sha256": "its sha256",
        "engine_name": "its name", "scenario": "scenario name",
        "scenario_path": "scenario file", "scenario_sha256": "its sha256",
        "publish_rate_hz": "messages per second per topic",
        "published_stations": "station labels published (JSON list)",
        "devices": "`none`, `ideal` or `modelled`: the plant's actuators and sensors around "
                   "the model", "faults": "the fault lines injected (JSON list)",
        "clock": "`offline` (live plant: `wall` or `sim`)",
        "time_origin": "what log time 0 is", "started_utc": "when the run started (ISO 8601)",
    },
}


def _describe(value):
    if isinstance(value, dict) and value and all(isinstance(v, dict) for v in value.values()):
        inner = sorted({k for v in value.values() for k in v})
        return f"keyed by {', '.join(map(str, value))}; each: {', '.join(inner)}"
    if isinstance(value, dict):
        return "keys: " + ", ".join(map(str, value))
    return ""


def _meaning(note, value):
    """A key's note, with its sub-keys listed unless the note names them all or says "as"."""
    named = isinstance(value, dict) and all(f"`{k}`" in note for k in value)
    whole = named or "keys" in note or "keyed" in note or note.startswith("as `")
    auto = "" if whole else _describe(value)
    return f"{note}; {auto}" if auto else note


def _json_objects(command):
    objects = [vce_sim_json(*args) for args in JSON_CALLS.get(command, ())]
    if command == "run":
        with tempfile.TemporaryDirectory() as tmp:
            extra = (RUN_FILE_OPTIONS[0], f"{tmp}/run.mcap", RUN_FILE_OPTIONS[1], f"{tmp}/r.csv")
            objects.append(json.loads(captured(cli.main, ["vce_sim", *JSON_CALLS["run"][0],
                                                          *extra, "--json"])))
    if command == "steady":  # the shape of a result that did not converge
        objects.append(cli.not_converged(objects[0]))
    if command == "linearize":  # a sweep with its .npz: the keys only it gives
        with tempfile.TemporaryDirectory() as tmp:
            objects.append(json.loads(captured(cli.main, [
                "vce_sim", "linearize", "--sweep", "0.8,1.588", "--npz", f"{tmp}/m.npz",
                "--json"])))
    if command == "paper":
        objects.append(paper_report())
    if command == "batch":  # the table into a scratch folder
        with tempfile.TemporaryDirectory() as tmp:
            objects.append(json.loads(captured(cli.main, [
                "vce_sim", "batch", "config/studies/fan_wear.yaml", "--out", f"{tmp}/t.csv",
                "--workers", "2", "--json"])))
    if command == "recover":
        with tempfile.TemporaryDirectory() as tmp:
            objects.append(json.loads(captured(cli.main, ["vce_sim", "recover", RECOVER_SOURCE,
                                                          f"{tmp}/r.mcap", "--json"])))
    return objects


def json_fields(command):
    """Keys of ``vce_sim COMMAND --json`` (from real calls) with their meaning."""
    merged = {}
    for obj in _json_objects(command):
        for k, v in obj.items():
            merged.setdefault(k, v)
    notes = FIELDS[command]
    missing = [k for k in merged if k not in notes]
    if missing:
        raise KeyError(f"vce_sim {command} --json keys {missing} need a meaning in FIELDS "
                       f"of {__name__}")
    return table(("key", "meaning"), [(f"`{k}`", _meaning(notes[k], v))
                                      for k, v in merged.items()])


def metadata(_):
    """Keys of the metadata record of an offline run file, with their meaning."""
    meta, notes = offline_file()[0], FIELDS["metadata"]
    missing = [k for k in meta if k not in notes]
    if missing:
        raise KeyError(f"run-file metadata keys {missing} need a meaning in FIELDS of "
                       f"{__name__}")
    return table(("key", "meaning"), [(f"`{k}`", notes[k]) for k in meta])
