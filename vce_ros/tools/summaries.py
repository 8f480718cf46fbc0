"""Human summaries of ``vce_sim``'s subcommands: what each prints without ``--json``."""


def _table(rec):
    keys = ("nl_rpm", "nh_rpm", "thrust_n", "sfc_kg_per_n_h", "w2_kg_s", "fuel_flow_kg_s")
    return "\n".join(f"{k:>18}: {rec[k]:.6g}" for k in keys)


def _inputs_text(inputs):
    reheat = inputs.get("afterburner_fuel_flow_kg_s", 0.0) > 0.0 or inputs.get(
        "nozzle_exit_ratio", 1.0) != 1.0
    return (f"fuel flow {inputs['fuel_flow_kg_s']:g} kg/s, A8 {inputs['nozzle_area_m2']:.6g} "
            f"m^2, ALT {inputs['lpt_guide_area_m2']:.6g} m^2, {inputs['mode']}, altitude "
            f"{inputs['altitude_m']:g} m, Mach {inputs['mach']:g}, ISA "
            f"{inputs['isa_deviation_k']:+g} K" + (
                f", afterburner fuel {inputs['afterburner_fuel_flow_kg_s']:g} kg/s, A9/A8 "
                f"{inputs['nozzle_exit_ratio']:g}" if reheat else ""))


def show_steady(out):
    """Human summary of ``steady``."""
    if not out["converged"]:
        last = out["last_iterate"]
        print(f"NOT CONVERGED: {out['reason'] or 'no steady state'} "
              f"(residual {out['residual']:.2e})")
        print(f"asked for: {_inputs_text(out['inputs'])}")
        print(f"no operating point; the solver stopped at fuel flow "
              f"{last['fuel_flow_kg_s']:.6g} kg/s (--json: last_iterate)")
        return
    print(f"converged (residual {out['residual']:.2e}) at {_inputs_text(out['inputs'])}")
    print(_table(out))
    print(f"{'Tt4_k':>18}: {out['stations']['4']['tt_k']:.6g}")


def show_run(out):
    """Human summary of ``run``."""
    print(f"{out['scenario']}: {out['steps']} steps of {out['step_s']} s with "
          f"{out['solver']}, {out['wall_s']:.3f} s wall, {out['failed_steps']} failed")
    if out["first_failure"]:
        print(f"first failure: {out['first_failure']}")
    print(_table(out["final"]))
    m = out["mixer_ps_deviation_max_pct"]
    print(f"mixer Ps ratio change: front {m['front']:.4g} %, rear {m['rear']:.4g} %")
    if out["devices"] != "none":
        print(f"devices {out['devices']}, faults: " + ("; ".join(out["faults"]) or "none"))
    if "out" in out:
        print(f"run file {out['out']['path']}: {out['out']['messages']} messages, "
              f"{out['out']['bytes'] / 1e6:.2f} MB")


def show_bench(out):
    """Human summary of ``bench``."""
    print(f"median time of one model step on {out['scenario']}:")
    for solver in ("nr", "conventional", "improved"):
        r = out[solver]
        print(f"{solver:>14}: {r['step_us']:.1f} us (step {r['step_s'] * 1e3:g} ms)")


def show_tune(out):
    """Human summary of ``tune``."""
    vols = ", ".join(f"{k} {v:.4g}" for k, v in out["volumes_m3"].items())
    print(f"step {out['step_s'] * 1e3:g} ms on {out['scenario']}: J {out['J_untuned']:.6f} "
          f"untuned -> {out['J_tuned']:.6f} tuned ({out['evaluations']} runs, "
          f"{out['wall_s']:.1f} s)")
    print(f"tuned volumes (m^3): {vols}")
    for tag in ("untuned", "tuned"):
        if f"lag_nl_ms_{tag}" in out:
            print(f"speed lag against the benchmark, {tag}: nL {out[f'lag_nl_ms_{tag}']:+.2f} "
                  f"ms, nH {out[f'lag_nh_ms_{tag}']:+.2f} ms")
        if f"nr_rmse_pct_{tag}" in out:
            print(f"nL + nH RMSE against NR at 1 ms, {tag}: {out[f'nr_rmse_pct_{tag}']:.4g} %")


def show_compare(out):
    """Human summary of ``compare``."""
    from vce_ros.tools.compare import format_text
    print(format_text(out))


def show_recover(out):
    """Human summary of ``recover``."""
    print(f"recovered {out['path']} -> {out['out']}: {out['messages']} messages on "
          f"{out['channels']} channels, {out['duration_s']:.3f} s of log time, "
          f"{out['damaged_chunks']} damaged chunks skipped")
    for text in out["damage"]:
        print(f"  {text}")
    for count, what, names in (
            (out["unknown_type_messages"], "of types not installed here", out["unknown_types"]),
            (out["undecodable_messages"], "whose payload does not decode as its type",
             out["undecodable_topics"])):
        if count:
            print(f"kept {count} messages {what}: "
                  + ", ".join(f"{k} ({n})" for k, n in names.items()))


def show_paper(out):
    """Human summary of ``paper``."""
    for text, c in out["checks"].items():
        print(f"{'PASS' if c['ok'] else 'FAIL'}: {text} (got {c['value']:.3g})")
    print(f"report: {out['report']} ({out['wall_s']:.1f} s)")


def show_warmup(out):
    """Human summary of ``warmup``."""
    print("warmup: " + ", ".join(
        f"{solver} compiled ({r['wall_s']:.0f} s)" if r["compiled"] else f"{solver} cached"
        for solver, r in out["solvers"].items()))
