"""The benchmark's report, ``results.md``: one function per section.

Each section function takes what its stage returned and gives its lines; the
cells follow the rules of :mod:`.cells`, and the figures the sections link
to are drawn by :mod:`.figures`.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Sequence

from .cells import BOLD_RULE, COLUMNS, LARGER_IS_BETTER, digits_for, fmt_value, metric


def _fell_cell(m: dict) -> str:
    return f"at {m['fall_time_s']:.2f} s" if m["fell"] else "no"


def _mpc_cell(m: dict) -> str:
    mp = m.get("mpc")
    if not mp:
        return "-"
    return f"{mp.get('fallback_steps', 0)} / {mp.get('slack_steps', 0)}"


def best_values(records: Sequence[dict]) -> list[float | None]:
    """Per column, the best value among the records that did not fall, or None.

    None when fewer than two records that did not fall have a value: with
    nothing to compare against, nothing is marked best.
    """
    best: list[float | None] = []
    for head, fn, _ in COLUMNS:
        ok = [v for r in records if not r["metrics"]["fell"]
              for v in [metric(fn, r["metrics"])] if v is not None and math.isfinite(v)]
        if len(ok) < 2:
            best.append(None)
        else:
            best.append(max(ok) if head in LARGER_IS_BETTER else min(ok))
    return best


def scenario_table(records: Sequence[dict]) -> list[str]:
    """Markdown table of one scenario: controllers as rows, best value per column in bold."""
    heads = [c[0] for c in COLUMNS]
    best = best_values(records)
    for j, (_, fn, kind) in enumerate(COLUMNS):
        # a column in which every run that stood reads the same (all 0 mm outside) has no best
        texts = {fmt_value(metric(fn, r["metrics"]), kind) for r in records if not r["metrics"]["fell"]}
        if len(texts) == 1:
            best[j] = None
    lines = ["| controller | " + " | ".join(heads) + " | fell | MPC fallback / slack steps |"]
    lines.append("|---" * (len(heads) + 3) + "|")
    for r in records:
        m = r["metrics"]
        cells = []
        for (_, fn, kind), b in zip(COLUMNS, best):
            v = metric(fn, m)
            s = fmt_value(v, kind)
            # the same rounded text as the best: equal as far as the table can tell
            if b is not None and v is not None and not m["fell"] and s == fmt_value(b, kind) and s not in ("-", "diverged"):
                s = f"**{s}**"
            cells.append(s)
        lines.append(f"| {r['controller']} | " + " | ".join(cells) + f" | {_fell_cell(m)} | {_mpc_cell(m)} |")
    return lines


def summary_table(records: Sequence[dict], scenarios: Sequence[str], controllers: Sequence[str]) -> list[str]:
    """Controllers x scenarios: the worse axis's FRI RMS error in mm, or the fall time."""
    by = {(r["scenario"], r["controller"]): r["metrics"] for r in records}
    lines = ["| controller | " + " | ".join(scenarios) + " |", "|---" * (len(scenarios) + 1) + "|"]
    for c in controllers:
        cells = []
        for s in scenarios:
            m = by.get((s, c))
            if m is None:
                cells.append("not run")
            elif m["fell"]:
                cells.append(f"fell at {m['fall_time_s']:.2f} s")
            else:
                fri = 1e3 * max(m["axes"]["x"]["fri_error_rms_m"], m["axes"]["y"]["fri_error_rms_m"])
                out = 1e3 * m["support"]["cop_outside_max_m"]
                cells.append(fmt_value(fri, "mm") + (f" (CoP out {fmt_value(out, 'mm')})" if out >= 1e-3 else ""))
        lines.append(f"| {c} | " + " | ".join(cells) + " |")
    return lines


def dominance_lines(dominance: dict) -> list[str]:
    """One line per scenario: whether mpc_ude dominated, and the exceptions."""
    out = []
    for scenario, d in dominance.items():
        if d["dominates"] is None:
            out.append(f"- {scenario}: mpc_ude did not run")
        elif d["dominates"]:
            out.append(f"- {scenario}: yes")
        else:
            out.append(f"- {scenario}: **no**, survived flat-footed by " + ", ".join(d["exceptions"]) + " but not mpc_ude")
    exceptions = [s for s, d in dominance.items() if d["dominates"] is False]
    out.append(f"- exceptions: {', '.join(exceptions) if exceptions else 'none'}")
    return out


def header_section(header: dict) -> list[str]:
    """The title, the machine and the versions; a word when the run was interrupted."""
    out = ["# fri-mpc benchmark", ""]
    out.append(f"Run {header['date']} on {header['machine']}; fri-mpc {header['versions'].get('fri-mpc', '?')}"
               f"{' (quick)' if header.get('quick') else ''}.")
    out.append("Versions: " + ", ".join(f"{k} {v}" for k, v in header["versions"].items()) + ".")
    if header.get("interrupted"):
        out.append("")
        out.append("**Interrupted: only the records that were complete are shown.**")
    if header.get("stages"):
        out += ["", "Time per stage (CPU: this process and its workers; the load: the machine's 1-minute load "
                "average at the stage's start and end):", "", "```", stage_time_lines(header["stages"]), "```"]
    return out


def stage_time_lines(stages: Sequence[dict]) -> str:
    """The stages' wall and CPU times as an aligned text table, with a total line."""
    rows = [(s["stage"], s["wall_s"], s["cpu_s"], s.get("load_start"), s.get("load_end")) for s in stages]
    rows.append(("total", sum(r[1] for r in rows), sum(r[2] for r in rows),
                 rows[0][3] if rows else None, rows[-1][4] if rows else None))
    width = max(len(r[0]) for r in rows)
    load = lambda a, b: "" if a is None or b is None else f"   load {a:4.1f} -> {b:4.1f}"  # noqa: E731
    lines = [f"{'stage':<{width}}  {'wall [s]':>9}  {'CPU [s]':>9}"]
    lines += [f"{n:<{width}}  {w:9.1f}  {c:9.1f}{load(a, b)}" for n, w, c, a, b in rows]
    return "\n".join(lines)


def summary_section(records: Sequence[dict], names: Sequence[str], controllers: Sequence[str],
                    dominance: dict | None) -> list[str]:
    """``## Summary``: controllers x scenarios, then the dominance lines."""
    out = ["", "## Summary", "",
           "FRI tracking error (RMS of the worse axis, mm, after the transient); CoP out: the largest distance "
           "of the demanded CoP outside the support polygon in mm (the foot would rotate).", ""]
    out += summary_table(records, names, controllers)
    if dominance:
        out += ["", "Dominance: in each scenario, does `mpc_ude` survive with the foot flat (no fall, demanded CoP on "
                "the sole) everything another non-oracle controller survives flat-footed?", ""]
        out += dominance_lines(dominance)
    return out


def scenario_sections(records: Sequence[dict], scenarios: Sequence[Any]) -> list[str]:
    """One ``## <scenario>`` per scenario that ran: its table and its figures."""
    out = ["", "In the tables per scenario below: " + BOLD_RULE]
    for s in scenarios:
        recs = [r for r in records if r["scenario"] == s.name]
        if not recs:
            continue
        out += ["", f"## {s.name}", "", s.title, ""]
        out += scenario_table(recs)
        out += ["", f"![FRI tracking]({s.name}_fri.png) ![CoP]({s.name}_cop.png)"]
        if any(r["metrics"]["axes"]["x"]["ude_error_rms_mps2"] is not None for r in recs):
            out += [f"![estimate]({s.name}_ude.png)"]
    return out


def capability_section(capability: dict) -> list[str]:
    """``## Disturbance capability``: the paper's shape, every shape per robot, and the paper's shape on MuJoCo."""
    out = ["", "## Disturbance capability", "",
           capability["description"], "", "The paper's shape on the NAO left sole:", "",
           "| controller | largest amplitude survived flat-footed [m/s^2] | first failing [m/s^2] | runs |",
           "|---|---|---|---|"]
    # enough decimals to tell apart two amplitudes one bisection tolerance apart
    nd = digits_for(capability.get("tolerance_mps2", 0.01))
    amp = lambda v: "-" if v is None else f"{v:.{nd}f}"  # noqa: E731
    for row in capability["controllers"]:
        up = "none up to the range" if row["saturated"] else amp(row["upper_mps2"])
        out.append(f"| {row['controller']} | {amp(row['amplitude_mps2'])} | {up} | {row['runs']} |")
    out.append(f"| closed-form bound | {capability['bound_mps2']:.{nd + 1}f} | | |")
    out += ["", "![capability](capability.png)"]
    if capability.get("sweeps"):
        robots = {rb["robot"]: rb for rb in capability.get("robots", [])}
        out += ["", "### Every disturbance shape", "",
                "Largest amplitude survived flat-footed, against the closed-form bound of that shape and against "
                "`oracle_dcm` (which knows d(t) for the whole run: the physical limit), on each robot's single "
                "sole (ankle at the origin):", ""]
        for rb in robots.values():
            (x0, x1), (y0, y1) = rb["sole_x_m"], rb["sole_y_m"]
            out.append(f"- **{rb['label']}** (`capability/{rb['file']}`): m = {rb['mass_kg']:g} kg, "
                       f"z_c = {rb['com_height_m']:g} m (w2 = {rb['omega2_per_s2']:.2f} 1/s^2), sole x in "
                       f"[{x0:g}, {x1:g}] m, y in [{y0:g}, {y1:g}] m; {rb['source']}.")
        out += ["", "| robot | shape | controller | largest A [m/s^2] | bound [m/s^2] | A / bound | A / oracle |",
                "|---|---|---|---|---|---|---|"]
        for r in capability["sweeps"]:
            ratio_o = "-" if r["ratio_to_oracle"] != r["ratio_to_oracle"] else f"{r['ratio_to_oracle']:.3f}"
            robot = robots.get(r.get("robot"), {}).get("label", r.get("robot", "-"))
            out.append(f"| {robot} | {r['sweep']} | {r['controller']} | {amp(r['amplitude_mps2'])} | "
                       f"{r['bound_mps2']:.3f} | {r['ratio_to_bound']:.3f} | {ratio_o} |")
    if capability.get("mujoco"):
        mj = capability["mujoco"]
        out += ["", "### The paper's shape on MuJoCo", "", mj["description"], "",
                "| controller | largest A, LIPM [m/s^2] | largest A, MuJoCo [m/s^2] |", "|---|---|---|"]
        lipm = {row["controller"]: row["amplitude_mps2"] for row in capability["controllers"]}
        for row in mj["controllers"]:
            out.append(f"| {row['controller']} | {amp(lipm.get(row['controller']))} | {amp(row['amplitude_mps2'])} |")
    return out


def ude_sweep_section(ude_sweep: dict) -> list[str]:
    """``## UDE estimation error against frequency``: closed form and simulation, then the filter table."""
    out = ["", "## UDE estimation error against frequency", "",
           "Relative amplitude of `d - dhat` for `A sin(om t)`: closed form `|1 - Gf(j om)|` and closed-loop "
           f"simulation (sfc_ude), filters at corner {ude_sweep['corner_radps']:g} rad/s.", ""]
    filters = list(ude_sweep["analytic_relative_error"])
    out.append("| om [rad/s] | " + " | ".join(f"{f} closed form | {f} simulated" for f in filters) + " |")
    out.append("|---" * (2 * len(filters) + 1) + "|")
    for i, w in enumerate(ude_sweep["omegas_radps"]):
        cells = []
        for f in filters:
            cells += [fmt_value(ude_sweep["analytic_relative_error"][f][i]),
                      fmt_value(ude_sweep["simulated_relative_error"][f][i])]
        out.append(f"| {fmt_value(w)} | " + " | ".join(cells) + " |")
    if ude_sweep.get("filter_table"):
        out += ["", "Filters at the same corner frequency: estimation error at the paper's 1 rad/s and at "
                "10 rad/s (A = 2 m/s^2), and the estimate's noise in the sensor_noise scenario.", "",
                "| filter | error at 1 rad/s [m/s^2] | error at 10 rad/s [m/s^2] | estimate noise RMS [m/s^2] |",
                "|---|---|---|---|"]
        for row in ude_sweep["filter_table"]:
            out.append(f"| {row['filter']} | {fmt_value(row['error_1'])} | {fmt_value(row['error_10'])} | "
                       f"{fmt_value(row['noise'])} |")
    out += ["", "![UDE sweep](ude_sweep.png)"]
    return out


def _num(value, fmt: str) -> str:
    return "-" if value is None or not math.isfinite(value) else format(value, fmt)


def humanoid_section(humanoid: dict) -> list[str]:
    """``## Humanoid (Unitree G1)``: push capability beside the hull's bound, residual and UDE error, payload, clips."""
    cap = humanoid["capability"]
    dirs = list(cap["bounds_N"])
    ctrls = list(dict.fromkeys(r["controller"] for r in cap["records"]))
    by = {(r["controller"], r["direction"]): r for r in cap["records"]}
    out = ["", "## Humanoid (Unitree G1)", "",
           f"Largest {cap['push_duration_s']:g} s pelvis push survived with both feet flat (no fall, no foot tilted "
           f"beyond {math.degrees(cap['flat_tilt_rad']):g} deg), from standing, by bisection on the force to "
           f"{cap['tolerance_N']:g} N on [0, 1.5 x bound] with {cap['run_s']:g} s runs. Bound: the LIPM of the "
           f"G1 (m = {cap['mass_kg']:.2f} kg, z_c = {cap['com_height_m']:.4f} m) with the CoP at the hull's edge, "
           "a distance e from the CoM along the push: F_max = m w2 e / (1 - e^(-w T)) "
           "(fri_mpc/bench/humanoid.py). Each cell: force [N] (force / bound). Survival is not monotone in the "
           "force near the edge on the G1 (a stronger push can end in a foot tilt a weaker one escapes, or the "
           "reverse): a cell is one crossing, a force survived with one a tolerance above it that was not, not a "
           "proof that no larger push is survived (fri_mpc/bench/bisection.py).", "",
           "| controller | " + " | ".join(f"{d} (bound {cap['bounds_N'][d]:.0f} N)" for d in dirs) + " |",
           "|---" * (len(dirs) + 1) + "|"]
    for c in ctrls:
        cells = []
        for d in dirs:
            r = by.get((c, d))
            if r is None:
                cells.append("not run")
            elif r["saturated"]:
                cells.append(f">= {r['force_N']:.0f} ({r['ratio_to_bound']:.2f})")
            else:
                cells.append(f"{r['force_N']:.0f} ({r['ratio_to_bound']:.2f})")
        out.append(f"| {c} | " + " | ".join(cells) + " |")
    out += ["", "![humanoid capability](humanoid_capability.png)", "",
            "What the LIPM leaves out, and the UDE's error against it: the residual "
            "xdd - w2 (x - p_measured) - d_applied and the UDE's error against the push plus that residual "
            "(RMS and max over the error window, m/s^2, metrics.json's `lipm_residual`); on g1_payload the steady "
            "errors are the norm of the mean CoM and FRI errors over the run's last 2 s."
            + (f" (`--quick`: runs of {humanoid['residual_duration_s']:g} s.)" if humanoid.get("residual_duration_s")
               else ""), "",
            "| config | controller | residual RMS / max | UDE error RMS / max | steady CoM error [mm] | "
            "steady FRI error [mm] | fell |", "|---|---|---|---|---|---|---|"]
    for r in humanoid["residuals"]:
        out.append(f"| {r['config']} | {r['controller']} | {_num(r['residual_rms_mps2'], '.3f')} / "
                   f"{_num(r['residual_max_mps2'], '.3f')} | {_num(r['ude_error_rms_mps2'], '.3f')} / "
                   f"{_num(r['ude_error_max_mps2'], '.3f')} | {_num(1e3 * r['com_error_m'], '.2f')} | "
                   f"{_num(1e3 * r['fri_error_m'], '.2f')} | {'yes' if r['fell'] else 'no'} |")
    pay = humanoid.get("payload")
    if pay:
        out += ["", f"g1_payload: the steady CoM error is {pay['com_ratio']:.1f}x and the FRI error "
                    f"{pay['fri_ratio']:.1f}x smaller with the UDE ({pay['with']}) than without it ({pay['without']})."]
    if humanoid.get("walking"):
        from .walking import walking_lines

        out += ["", "### Walking: the G1 beside the exact LIPM on the same plan", ""] + walking_lines(humanoid["walking"])
    if humanoid.get("clips"):
        out += ["", "Clips of the same forward pelvis push: " + ", ".join(f"[{c}]({c})" for c in humanoid["clips"])
                + "."]
    step = humanoid.get("step_clip")
    if step:
        outcome = f"fell at {step['fall_time_s']:.2f} s" if step["fell"] else "stood"
        out += ["", f"Push recovery by stepping on the G1 (`configs/{step['config']}.toml` as shipped, "
                    f"{step['controller']} with `[stepping] enabled`; {outcome}): [{step['file']}]({step['file']})."]
    return out


def speed_section(engines_md: str | None, speed_md: str | None, peers_md: str | None) -> list[str]:
    """``## Speed``: the closed-loop step times, then the engines, MPC step-time and peers sections when run."""
    out = ["", "## Speed", "", "Controller step wall time in closed loop (median and p95 over every scenario's run) "
           "and real-time factor (simulated seconds per wall second, whole simulation).", "",
           "![step time](step_time.png)"]
    if engines_md:
        out += ["", engines_md.rstrip()]
    if speed_md:
        out += ["", speed_md]
    if peers_md:
        out += ["", "## Peers", "", peers_md]
    return out


def write_markdown(
    path: Path,
    records: Sequence[dict],
    scenarios: Sequence[Any],
    controllers: Sequence[str],
    header: dict,
    capability: dict | None = None,
    ude_sweep: dict | None = None,
    speed_md: str | None = None,
    peers_md: str | None = None,
    engines_md: str | None = None,
    dominance: dict | None = None,
    stepping_md: str | None = None,
    humanoid: dict | None = None,
) -> str:
    """Write results.md, its sections in order; returns its text."""
    from ..io import atomic_write_text

    out = header_section(header)
    out += summary_section(records, [s.name for s in scenarios], controllers, dominance)
    out += scenario_sections(records, scenarios)
    if capability:
        out += capability_section(capability)
    if stepping_md:
        out += ["", stepping_md.rstrip()]
    if humanoid:
        out += humanoid_section(humanoid)
    if ude_sweep:
        out += ude_sweep_section(ude_sweep)
    out += speed_section(engines_md, speed_md, peers_md)
    text = "\n".join(out) + "\n"
    atomic_write_text(path, text)
    return text
